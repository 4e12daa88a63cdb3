"""The final evaluation's size, measured on a results folder (`benchsuite evaluation-size`):

    rows = evaluation_size(Path("results/bench"), [("pvp", "hg_dagger")], episodes=50)

Each finished run's saved policy plays the first `episodes` fixed goals once, kept as
RUN/evaluate-N.json and read again next time (as is the start of a longer one). Two labels'
runs are paired by task, human and seed. Per pair of labels and human: the split of their
difference's variance between seeds and goals (benchsuite.verdicts.evaluation_size), pooled
over tasks; the number of final evaluation episodes that buys a verdict the most precision
per CPU second; and the seeds a verdict needs with today's number and with that one.
"""

import itertools
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchsuite.budget import Budget
from benchsuite.errors import BadInput
from benchsuite.files import read_json, write_json
from benchsuite.report.runs import Run, load_runs
from benchsuite.saved import (
    POLICY_FILES,
    evaluate_saved,
    evaluation_record,
    kept_evaluation_file,
)
from benchsuite.verdicts.evaluation_size import (
    VarianceSplit,
    best_episodes,
    cpu_per_precision,
    pooled,
    variance_split,
)
from benchsuite.verdicts.power import seeds_at_spread


def kept_evaluation(run: Run, episodes: int) -> dict | None:
    """The run's kept evaluation of at least `episodes` fixed goals, played as its run's
    evaluations were (until success or not), cut to its first `episodes`: the first N goals
    of a longer evaluation are an N-goal one. None if it has none."""
    lengths = sorted(
        int(file.stem.removeprefix("evaluate-"))
        for file in run.path.glob("evaluate-*.json")
        if file.stem.removeprefix("evaluate-").isdigit()
    )
    until_success = _budget(run).eval_until_success
    for length in (length for length in lengths if length >= episodes):
        record = read_json(kept_evaluation_file(run.path, length))
        if (
            record.get("goals") == "fixed"
            and record.get("until_success", until_success) == until_success
            and len(record["per_episode"]) >= episodes
        ):
            return {
                **record,
                "episodes": episodes,
                "seconds": record["seconds"] * episodes / record["episodes"],
                "per_episode": record["per_episode"][:episodes],
            }
    return None


def played(run: Run, episodes: int, on_play: Callable[[Run], None] | None = None) -> dict | None:
    """The run's saved policy on its first `episodes` fixed goals (`benchsuite evaluate
    --json`'s record): a kept evaluation of as many goals or more, or played now (`on_play`
    is told first) and kept as RUN/evaluate-N.json; None for a run with neither a kept
    evaluation nor a saved policy (a folder copied without its policy, as baselines/ are)."""
    kept = kept_evaluation(run, episodes)
    if kept is not None:
        return kept
    if not any((run.path / name).is_file() for name in POLICY_FILES):
        return None
    if on_play is not None:
        on_play(run)
    episodes_played, seconds = evaluate_saved(run.path, episodes)
    until_success = _budget(run).eval_until_success
    record = evaluation_record(
        run.path, episodes_played, seconds, "fixed", until_success, run.summary.final_success
    )
    write_json(kept_evaluation_file(run.path, episodes), record)
    return record


def _budget(run: Run) -> Budget:
    """The budget of a run of `evaluation_size` (it keeps only the runs with a spec.yaml)."""
    if run.spec is None:
        raise BadInput(f"{run.path}: no spec.yaml, so no budget to evaluate it by")
    return run.spec.budget


def label_pairs(runs: list[Run], pairs: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The pairs asked for, each label checked, or every pair of the folder's labels."""
    labels = sorted({run.summary.algorithm_label for run in runs})
    for pair in pairs:
        unknown = [label for label in pair if label not in labels]
        if unknown:
            raise BadInput(
                f"--pair {':'.join(pair)}: no finished runs of {', '.join(unknown)} "
                f"(labels here: {', '.join(labels)})"
            )
    return pairs or list(itertools.combinations(labels, 2))


def evaluation_size(
    results: Path,
    pairs: list[tuple[str, str]],
    episodes: int,
    delta: float = 0.1,
    level: float = 0.05,
    power: float = 0.8,
    on_play: Callable[[Run], None] | None = None,
) -> list[dict]:
    """Per pair of labels and human: the variance split of their paired difference in success,
    today's and the best number of final evaluation episodes, the spread and the seeds per cell
    (for `power` at `level` against `delta`, on the tasks split) at each, and the CPU a verdict
    costs at the best number against today's. A label without a human (td3, expert) pairs
    with every human of the other. `on_play` is told of each run it plays."""
    runs = [
        run
        for run in load_runs(results)
        if run.summary.status == "done" and run.spec is not None and run.summary.wall_s
    ]
    by_key = {
        (run.summary.algorithm_label, run.summary.human_label, run.task, run.summary.seed): run
        for run in runs
    }
    rows = []
    for first, second in label_pairs(runs, pairs):
        humans = {human for label, human, _, _ in by_key if label in (first, second)}
        named: list[str | None] = [*sorted(human for human in humans if human is not None)]
        for human in named or [None]:
            row = _pair_row(by_key, (first, second), human, episodes, on_play)
            if row is not None:
                rows.append(_with_sizes(row, delta, level, power))
    return rows


def _pair_runs(by_key: dict, labels: tuple[str, str], human: str | None) -> dict:
    """{task: {seed: (run of the first label, run of the second)}} for the seeds both have."""

    def run_of(label: str, task: str, seed: int) -> Run | None:
        return by_key.get((label, human, task, seed)) or by_key.get((label, None, task, seed))

    pairs: dict = {}
    for _, _, task, seed in by_key:
        runs = tuple(run_of(label, task, seed) for label in labels)
        if None not in runs:
            pairs.setdefault(task, {})[seed] = runs
    return pairs


def _run_times(run: Run, record: dict) -> tuple[float, float, float | None]:
    """(the run's seconds apart from its final evaluation, a final evaluation episode's
    seconds, the curve's other evaluations' share of the first): the run's own timers where
    its summary has them (the mean episode over its evaluations), else the replay's."""
    budget = _budget(run)
    final = budget.final_episodes
    evaluation_s = (run.summary.time_s or {}).get("evaluation")
    if evaluation_s is None:
        episode_s, curve_s = record["seconds"] / record["episodes"], None
    else:
        played = (budget.evaluation_points() - 1) * budget.eval_episodes + final
        episode_s = evaluation_s / played
        curve_s = evaluation_s - final * episode_s
    run_s = max(run.summary.wall_s - final * episode_s, episode_s)
    return run_s, episode_s, None if curve_s is None else curve_s / run_s


def _pair_row(by_key, labels, human, episodes, on_play) -> dict | None:
    """The split and the times of one pair of labels with one human, None without two seeds
    of both labels' evaluations on any task."""
    splits, times, finals, shares = [], [], set(), []
    replayed = compared = skipped = 0
    for _, seeds in sorted(_pair_runs(by_key, labels, human).items()):
        outcomes = {}
        for seed, runs in seeds.items():
            records = [record for run in runs if (record := played(run, episodes, on_play))]
            if len(records) < len(runs):
                skipped += 1
                continue
            outcomes[seed] = [
                np.array([float(e["success"]) for e in record["per_episode"]]) for record in records
            ]
            for run, record, success in zip(runs, records, outcomes[seed], strict=True):
                run_s, episode_s, share = _run_times(run, record)
                times.append((run_s, episode_s))
                shares += [] if share is None else [share]
                final = _budget(run).final_episodes
                finals.add(final)
                if final <= episodes:
                    compared += 1
                    replayed += float(success[:final].mean()) == run.summary.final_success
        if len(outcomes) >= 2:
            splits.append(variance_split(np.array([a - b for a, b in outcomes.values()])))
    if not splits:
        return None
    run_s, episode_s = np.mean(times, axis=0)
    return {
        "pair": " vs ".join(labels),
        "human": human,
        "tasks": len(splits),
        "seeds": min(split.seeds for split in splits),
        "episodes": episodes,
        "split": pooled(splits),
        "final_episodes": max(finals),
        "run_s": float(run_s),
        "episode_s": float(episode_s),
        "curve_evaluation_share": float(np.mean(shares)) if shares else None,
        "replayed": f"{replayed}/{compared}" if compared else None,
        "skipped_pairs": skipped,
    }


def _with_sizes(row: dict, delta: float, level: float, power: float) -> dict:
    """The row with the best number of episodes and what each number gives a verdict; no best
    number where the pairs never differ (nothing to spend episodes on). `best_capped`: the
    best is the most measured, and more might do better still."""
    split: VarianceSplit = row.pop("split")
    today, most = row["final_episodes"], row["episodes"]
    sizes = {
        "seed_sd": float(np.sqrt(max(split.seed, 0.0))),
        "goal_sd": float(np.sqrt(max(split.goal, 0.0))),
        "interaction_sd": float(np.sqrt(max(split.interaction, 0.0))),
        "spread_today": split.spread(today),
    }
    none = ("best_episodes", "best_capped", "spread_best", "seeds_today", "seeds_best")
    if split.spread(1) == 0.0:
        return {**row, **sizes, **dict.fromkeys((*none, "cpu_best_vs_today"))}
    best = best_episodes(split, row["run_s"], row["episode_s"], most)
    costs = {m: cpu_per_precision(split, m, row["run_s"], row["episode_s"]) for m in (today, best)}
    seeds = {
        m: seeds_at_spread(split.spread(m), delta, row["tasks"], level, power)
        if split.spread(m) > 0.0
        else None
        for m in (today, best)
    }
    return {
        **row,
        **sizes,
        "best_episodes": best,
        "best_capped": best == most,
        "spread_best": split.spread(best),
        "seeds_today": seeds[today],
        "seeds_best": seeds[best],
        "cpu_best_vs_today": costs[best] / costs[today] if costs[today] else None,
    }
