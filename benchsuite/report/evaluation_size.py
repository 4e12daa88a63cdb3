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

from benchsuite.errors import BadInput
from benchsuite.files import read_json, write_json
from benchsuite.report.runs import Run, load_runs
from benchsuite.saved import POLICY_FILES, evaluate_saved, evaluation_record
from benchsuite.verdicts.evaluation_size import (
    VarianceSplit,
    best_goals,
    cpu_per_precision,
    pooled,
    variance_split,
)
from benchsuite.verdicts.power import seeds_at_spread


def evaluation_file(run: Run, episodes: int) -> Path:
    return run.path / f"evaluate-{episodes}.json"


def kept_evaluation(run: Run, episodes: int) -> dict | None:
    """The run's kept evaluation of at least `episodes` goals, cut to its first `episodes`
    (the first N goals of a longer evaluation are an N-goal one; `replayed` checks it on the
    final evaluation's), None if it has none."""
    lengths = sorted(
        int(file.stem.removeprefix("evaluate-"))
        for file in run.path.glob("evaluate-*.json")
        if file.stem.removeprefix("evaluate-").isdigit()
    )
    longer = [length for length in lengths if length >= episodes]
    if not longer:
        return None
    record = read_json(evaluation_file(run, longer[0]))
    return {
        **record,
        "episodes": episodes,
        "seconds": record["seconds"] * episodes / record["episodes"],
        "per_episode": record["per_episode"][:episodes],
    }


def played(run: Run, episodes: int) -> dict | None:
    """The run's saved policy on its first `episodes` fixed goals (`benchsuite evaluate
    --json`'s record): a kept evaluation of as many goals or more, or played now and kept as
    RUN/evaluate-N.json; None for a run with neither a kept evaluation nor a saved policy (a
    folder copied without its policy, as baselines/ are)."""
    kept = kept_evaluation(run, episodes)
    if kept is not None:
        return kept
    if not any((run.path / name).is_file() for name in POLICY_FILES):
        return None
    episodes_played, seconds = evaluate_saved(run.path, episodes)
    record = evaluation_record(run.path, episodes_played, seconds, "fixed")
    write_json(evaluation_file(run, episodes), record)
    return record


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
    (for `power` at `level` against `delta`) at each, and the CPU a verdict costs at the best
    number against today's. `on_play` is told of each run it plays (not those read again)."""
    runs = [run for run in load_runs(results) if run.summary.status == "done"]
    by_key = {
        (run.summary.algorithm_label, run.summary.human_label, run.task, run.summary.seed): run
        for run in runs
    }
    rows = []
    for first, second in label_pairs(runs, pairs):
        humans = sorted(
            {human for label, human, _, _ in by_key if label == first}, key=lambda h: h or ""
        )
        for human in humans:
            row = _pair_row(by_key, first, second, human, episodes, on_play)
            if row is not None:
                rows.append(_with_sizes(row, delta, level, power))
    return rows


def _pair_row(by_key, first, second, human, episodes, on_play) -> dict | None:
    """The split and the times of one pair of labels with one human, None without two seeds
    of both labels' evaluations on any task. A run's time apart from its final evaluation
    (`run_s`) and its curve's other evaluations' share of it take the final policy's time per
    episode for the final evaluation's."""
    splits, run_s, episode_s, curve_share, final_episodes = [], [], [], [], set()
    replayed = skipped = 0
    tasks = sorted({task for label, h, task, _ in by_key if label == first and h == human})
    for task in tasks:
        records = {}
        for (label, h, t, seed), run in by_key.items():
            if label in (first, second) and h == human and t == task:
                if on_play is not None and kept_evaluation(run, episodes) is None:
                    on_play(run)
                records[(label, seed)] = (run, played(run, episodes))
        skipped += sum(record is None for _, record in records.values())
        seeds = sorted(
            seed
            for label, seed in records
            if label == first
            and records[(first, seed)][1] is not None
            and records.get((second, seed), (None, None))[1] is not None
        )
        if len(seeds) < 2:
            continue
        successes = {}
        for key in [(label, seed) for seed in seeds for label in (first, second)]:
            run, record = records[key]
            outcomes = np.array([float(episode["success"]) for episode in record["per_episode"]])
            successes[key] = outcomes
            final = run.spec.budget.episodes_at(run.spec.budget.env_steps)
            per_episode = record["seconds"] / record["episodes"]
            final_episodes.add(final)
            episode_s.append(per_episode)
            run_s.append(run.summary.wall_s - final * per_episode)
            evaluation_s = (run.summary.time_s or {}).get("evaluation")
            if evaluation_s is not None:
                curve_share.append(max(0.0, evaluation_s - final * per_episode) / run_s[-1])
            replayed += float(outcomes[:final].mean()) == run.summary.final_success
        differences = np.array([successes[(first, s)] - successes[(second, s)] for s in seeds])
        splits.append(variance_split(differences))
    if not splits:
        return None
    return {
        "pair": f"{first} vs {second}",
        "human": human,
        "tasks": len(splits),
        "seeds": min(split.seeds for split in splits),
        "goals": episodes,
        "split": pooled(splits),
        "final_episodes": max(final_episodes),
        "run_s": float(np.mean(run_s)),
        "episode_s": float(np.mean(episode_s)),
        "curve_evaluation_share": float(np.mean(curve_share)) if curve_share else None,
        "replayed": f"{replayed}/{len(run_s)}",
        "skipped": skipped,
    }


def _with_sizes(row: dict, delta: float, level: float, power: float) -> dict:
    """The row with the best number of episodes and what each number gives a verdict; no best
    number where the pairs never differ (nothing to spend episodes on)."""
    split: VarianceSplit = row.pop("split")
    today, most = row["final_episodes"], row["goals"]
    sizes = {
        "seed_sd": float(np.sqrt(split.seed)),
        "goal_sd": float(np.sqrt(split.goal)),
        "interaction_sd": float(np.sqrt(split.interaction)),
        "spread_today": split.spread(today),
    }
    if split.seed + split.interaction == 0.0:
        none = ("best_episodes", "spread_best", "seeds_today", "seeds_best", "cpu_best_vs_today")
        return {**row, **sizes, **dict.fromkeys(none)}
    best = best_goals(split, row["run_s"], row["episode_s"], most)
    costs = {m: cpu_per_precision(split, m, row["run_s"], row["episode_s"]) for m in (today, best)}
    return {
        **row,
        **sizes,
        "best_episodes": best,
        "spread_best": split.spread(best),
        "seeds_today": seeds_at_spread(split.spread(today), delta, row["tasks"], level, power),
        "seeds_best": seeds_at_spread(split.spread(best), delta, row["tasks"], level, power),
        "cpu_best_vs_today": costs[best] / costs[today],
    }
