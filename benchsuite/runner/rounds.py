"""A suite that decides comparisons (`decide:`) runs in rounds of seeds.

With `seeds: {min, max, step}` the first round runs seeds 0 .. min-1 of every cell; after each
round the open comparisons are decided on the runs so far (`report.comparisons`, at the alpha
the look spends), and while one is open and fewer than `max` seeds were run, `step` more seeds
go to every cell. Each round is an ordinary plan of the runner (finished runs are skipped, so a
command killed at any point, even by kill -9, and started again goes through the rounds it had
done without training anything and goes on where it stopped: the verdicts are a function of
the finished runs).

With a list of seeds there is one round. Either way `run` writes `rounds.json` into the
suite's results folder: the design, fixed before the first look (`plan`), each round's
verdicts and why it stopped; `report` reads it for its comparisons and their looks. A folder
whose rounds.json holds another plan is refused: its looks were taken under that one.
"""

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from benchsuite.config import Suite
from benchsuite.errors import BadInput
from benchsuite.files import write_json
from benchsuite.plan import plan
from benchsuite.report.comparisons import compare, of_suite, resolved
from benchsuite.report.logs import ROUNDS_FILE, read_rounds
from benchsuite.report.runs import load_runs, planned


def run_rounds(
    suite: Suite,
    results: Path,
    run_round: Callable[[Suite], int],
    on_round: Callable[[dict, list[dict], dict], None] | None = None,
) -> int:
    """Runs the rounds (`run_round` trains one round's plan and returns the runner's exit
    status) and writes rounds.json after each; returns the last round's status. `on_round`
    gets the account, the round's comparisons and their correction."""
    if suite.decide is None:
        raise ValueError(f"suite {suite.name} has no comparisons to decide (decide:)")
    rounds = suite.seed_rounds
    counts = rounds.counts() if rounds else [len(suite.seed_list)]
    design = of_suite(suite)
    check_plan(results, design.plan())
    done: list[dict] = []
    account = {
        "suite": suite.name,
        "plan": design.plan(),
        "seeds": rounds.model_dump() if rounds else suite.seed_list,
        "rounds": done,
        "stopped": None,
    }
    status = 0
    for index, count in enumerate(counts):
        this_round = suite.with_seeds(count) if rounds else suite
        status = run_round(this_round)
        found, missing = planned(load_runs(results), [run.run_id for run in plan(this_round)])
        taken = [*(entry["seeds"] for entry in done), count]
        entries, used = compare([run.summary for run in found], replace(design, taken=taken))
        done.append({"seeds": count, "comparisons": [_brief(e) for e in entries]})
        unresolved = sum(not resolved([entry]) for entry in entries)
        if status != 0 or missing:
            account["stopped"] = (
                f"stopped after the round of {count} seeds: "
                + (f"{missing} of its runs are not finished" if missing else "runs failed")
                + " (run the command again, with --retry-failed for failed runs)"
            )
        elif resolved(entries):
            futile = sum(entry["futile"] for entry in entries)
            account["stopped"] = f"every comparison decided at {count} seeds" + (
                f" ({futile} stopped as futile)" if futile else ""
            )
        elif index == len(counts) - 1:
            account["stopped"] = (
                f"{unresolved} of {len(entries)} comparisons unresolved at {count} seeds, "
                f"the most the design allows"
            )
        write_json(results / ROUNDS_FILE, account)
        if on_round is not None:
            on_round(account, entries, used)
        if account["stopped"] is not None:
            break
    return status


def check_plan(results: Path, plan_: dict) -> None:
    """Refuses a results folder whose rounds.json recorded another plan: its looks at the
    data were taken, and their alpha spent, under that plan."""
    recorded = read_rounds(results)
    if not recorded or "plan" not in recorded or recorded["plan"] == plan_:
        return
    differ = sorted(key for key in plan_ if recorded["plan"].get(key) != plan_[key])
    raise BadInput(
        f"{results / ROUNDS_FILE}: its looks were taken under another design (it differs in "
        f"{', '.join(differ)}); a new design needs fresh seeds: run it with --results DIR "
        f"(or delete {ROUNDS_FILE} to discard the record of those looks)"
    )


def _brief(entry: dict) -> dict:
    keys = (
        "name",
        "human",
        "diff",
        "diff_low",
        "diff_high",
        "p_value",
        "p_adjusted",
        "alpha",
        "look",
        "verdict",
        "futile",
        "seeds",
        "seeds_needed",
    )
    return {key: entry[key] for key in keys}
