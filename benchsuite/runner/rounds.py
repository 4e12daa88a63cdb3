"""A suite that decides comparisons (`decide:`) runs in rounds of seeds.

With `seeds: {min, max, step}` the first round runs seeds 0 .. min-1 of every cell; after each
round the comparisons are made on that round's runs, and while one is unresolved and fewer
than `max` seeds were run, `step` more seeds go to every cell. Each round is an ordinary plan of
the runner (finished runs are skipped, so a command killed at any point, even by kill -9, and
started again goes through the rounds it had done without training anything and goes on where
it stopped: the verdicts are a function of the finished runs, the bootstrap is seeded). The
error rate is spread over all the rounds the design allows (`report.comparisons`), so that
looking after every round does not inflate it.

With a list of seeds there is one round. Either way `run` writes `rounds.json` into the
suite's results folder: the design, each round's verdicts and why it stopped; `report` reads
it for its comparisons, their correction and its account of the rounds.
"""

from collections.abc import Callable
from pathlib import Path

from benchsuite.config import Suite
from benchsuite.files import write_json
from benchsuite.plan import plan
from benchsuite.report.comparisons import compare, resolved
from benchsuite.report.logs import ROUNDS_FILE
from benchsuite.report.runs import load_runs, planned


def run_rounds(
    suite: Suite,
    results: Path,
    run_round: Callable[[Suite], int],
    on_round: Callable[[dict, list[dict]], None] | None = None,
) -> int:
    """Runs the rounds (`run_round` trains one round's plan and returns the runner's exit
    status) and writes rounds.json after each; returns the last round's status."""
    if suite.decide is None:
        raise ValueError(f"suite {suite.name} has no comparisons to decide (decide:)")
    rounds = suite.seed_rounds
    counts = rounds.counts() if rounds else [len(suite.seed_list)]
    comparisons = suite.comparisons()
    alpha = suite.decide.alpha
    done: list[dict] = []
    account = {
        "suite": suite.name,
        "alpha": alpha,
        "comparisons": [comparison.model_dump() for comparison in comparisons],
        "seeds": rounds.model_dump() if rounds else suite.seed_list,
        "looks": len(counts),
        "rounds": done,
        "stopped": None,
    }
    status = 0
    for index, count in enumerate(counts):
        this_round = suite.with_seeds(count) if rounds else suite
        status = run_round(this_round)
        found, missing = planned(load_runs(results), [run.run_id for run in plan(this_round)])
        entries, _ = compare([run.summary for run in found], comparisons, alpha, len(counts))
        done.append({"seeds": count, "comparisons": [_brief(e) for e in entries]})
        unresolved = sum(entry["verdict"] == "unresolved" for entry in entries)
        if status != 0 or missing:
            account["stopped"] = (
                f"stopped after the round of {count} seeds: "
                + (f"{missing} of its runs are not finished" if missing else "runs failed")
                + " (run the command again, with --retry-failed for failed runs)"
            )
        elif resolved(entries):
            account["stopped"] = f"every comparison decided at {count} seeds"
        elif index == len(counts) - 1:
            account["stopped"] = (
                f"{unresolved} of {len(entries)} comparisons unresolved at {count} seeds, "
                f"the most the design allows"
            )
        write_json(results / ROUNDS_FILE, account)
        if on_round is not None:
            on_round(account, entries)
        if account["stopped"] is not None:
            break
    return status


def _brief(entry: dict) -> dict:
    keys = ("name", "human", "diff", "diff_low", "diff_high", "verdict", "seeds", "seeds_needed")
    return {key: entry[key] for key in keys}
