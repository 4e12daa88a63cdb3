"""The leaderboard of a results folder: one row per algorithm (and human, where a suite has
several), ranked by the IQM of final success over runs x tasks with a 95% stratified
bootstrap interval, beside the human effort and safety figures; the per-task table (each
seed's value in seed order) and the intervention rate early and late in training."""

import re
from collections import defaultdict

import numpy as np

from benchsuite.records import RunSummary
from benchsuite.report.stats import iqm_with_interval

COLUMNS = {
    "algorithm": "algorithm",
    "human": "human",
    "iqm_success": "success IQM [95% CI]",
    "ci_low": "CI low",
    "ci_high": "CI high",
    "mean_return": "return",
    "train_success": "success with the human (train)",
    "dependence": "dependence",
    "human_steps": "online human steps",
    "dataset_human_steps": "dataset human steps",
    "intervention_rate": "psi",
    "violations_discounted": "S",
    "bound_held": "eq.7 held",
    "bound_discounted_held": "eq.7 held (discounted)",
    "train_cost": "cost (train)",
    "eval_cost": "cost (eval)",
    "runs": "runs",
    "failed": "failed",
    "wall_s": "wall s",
}
"""Row keys and their headers in report.md and the CSV."""

SHORT = {
    "algorithm": ("algorithm", None),
    "human": ("human", None),
    "iqm_success": ("IQM [95% CI]", "IQM of final success over runs x tasks, 95% interval"),
    "human_steps": ("H", "online human steps per run (mean)"),
    "dataset_human_steps": ("D", "a recorded human's dataset steps per run (mean)"),
    "intervention_rate": ("psi", "share of steps in human control"),
    "violations_discounted": ("S", "discounted violations per episode (eq. 2)"),
    "bound_held": ("eq7", "share of runs where S <= the plug-in bound of eq. 7"),
    "bound_discounted_held": ("eq7d", "the same with the discounted shares (must be 1)"),
    "train_cost": ("cost", "the task's safety cost over training"),
    "eval_cost": ("ecost", "the task's safety cost per evaluation episode"),
    "runs": ("n", "finished runs"),
    "failed": ("fail", "failed runs (left out)"),
    "mean_return": ("return", "final evaluation return (mean)"),
    "train_success": ("withH", "training episodes' success, the human in the loop (last interval)"),
    "dependence": ("dep", "withH minus final success: what the agent still owes the human"),
    "wall_s": ("s/run", "wall seconds per run (mean)"),
}
"""The terminal's headers (short, for 80 columns) and the legend printed below the table,
in the order columns are dropped last to first when the console is too narrow."""

SHOWN_WHERE_NONZERO = ("dataset_human_steps", "failed")
SHOWN_WHERE_MEASURED = ("train_cost", "eval_cost", "train_success", "dependence")
"""Columns shown only where some row has a non-zero value, or any measured value (a task
with a safety cost may measure 0)."""

MEANS = (
    "dependence",
    "human_steps",
    "dataset_human_steps",
    "intervention_rate",
    "violations_discounted",
    "train_cost",
    "eval_cost",
    "wall_s",
)


def score_matrix(runs: list[RunSummary]) -> np.ndarray:
    """(seeds, tasks) of final success, over the seeds that every task has (none: no rows)."""
    by_task: dict[str, dict[int, float]] = defaultdict(dict)
    for run in runs:
        by_task[run.task][run.seed] = run.score
    seeds = sorted(set.intersection(*(set(seeds) for seeds in by_task.values())))
    rows = [[by_task[task][seed] for task in sorted(by_task)] for seed in seeds]
    return np.array(rows).reshape(len(seeds), len(by_task))


def several_humans(summaries: list[RunSummary]) -> bool:
    return len({s.human_label for s in summaries if s.human_label is not None}) > 1


def _groups(summaries: list[RunSummary]) -> dict[tuple, list[RunSummary]]:
    """Runs by (algorithm, human); the human only where the results hold several."""
    several = several_humans(summaries)
    groups: dict[tuple, list[RunSummary]] = defaultdict(list)
    for summary in summaries:
        groups[(summary.algorithm_label, summary.human_label if several else None)].append(summary)
    return groups


def _figures(runs: list[RunSummary], name: str) -> list:
    """The runs' figure `name` (a field of RunSummary), where they have it."""
    return [value for value in (getattr(run, name) for run in runs) if value is not None]


def _mean(runs: list[RunSummary], name: str) -> float | None:
    values = _figures(runs, name)
    return float(np.mean(values)) if values else None


def leaderboard(summaries: list[RunSummary]) -> list[dict]:
    rows = []
    for (algorithm, human), runs in _groups(summaries).items():
        done = [run for run in runs if run.status == "done"]
        row = dict.fromkeys(COLUMNS)
        row.update(
            algorithm=algorithm,
            human=human,
            runs=len(done),
            failed=sum(run.status == "failed" for run in runs),
        )
        if done:
            scores = score_matrix(done)
            if len(scores):  # no seed on every task: no IQM over runs x tasks
                row["iqm_success"], row["ci_low"], row["ci_high"] = iqm_with_interval(scores)
            row.update({key: _mean(done, key) for key in MEANS})
            row["mean_return"] = _mean(done, "final_return")
            with_human = [run for run in done if run.human_label is not None]
            row["train_success"] = _mean(with_human, "train_success")
            row["bound_held"] = _mean(done, "bound_holds")  # the share of runs where it held
            row["bound_discounted_held"] = _mean(done, "bound_discounted_holds")
        rows.append(row)
    unused = [key for key in SHOWN_WHERE_NONZERO if not any(row[key] for row in rows)]
    unused += [key for key in SHOWN_WHERE_MEASURED if all(row[key] is None for row in rows)]
    for row in rows:
        for key in unused:
            del row[key]
    rows.sort(
        key=lambda row: -1.0 if row["iqm_success"] is None else row["iqm_success"], reverse=True
    )
    return rows


def per_task(summaries: list[RunSummary]) -> list[dict]:
    """One entry per (algorithm, human, task): the mean and IQM of final success over its seeds
    with the IQM's 95% bootstrap interval, and each seed's value in seed order."""
    entries = []
    for (algorithm, human), runs in sorted(_groups(summaries).items(), key=_group_order):
        done = [run for run in runs if run.status == "done"]
        for task in sorted({run.task for run in done}):
            on_task = sorted((r for r in done if r.task == task), key=lambda r: r.seed)
            values = [run.score for run in on_task]
            iqm, low, high = iqm_with_interval(np.array(values)[:, None])
            entries.append(
                {
                    "algorithm": algorithm,
                    "human": human,
                    "task": task,
                    "mean": float(np.mean(values)),
                    "iqm": iqm,
                    "iqm_low": low,
                    "iqm_high": high,
                    "seeds": [run.seed for run in on_task],
                    "values": values,
                }
            )
    return entries


def intervention_rate(summaries: list[RunSummary]) -> list[dict]:
    """Per (algorithm, human, task): the intervention rate (the share of steps in human control)
    in the first and the last fifth of training, mean over the seeds and each seed's in seed
    order (runs with a human)."""
    entries = []
    for (algorithm, human), runs in sorted(_groups(summaries).items(), key=_group_order):
        done = [r for r in runs if r.status == "done" and r.intervention_rate_by_fifth]
        for task in sorted({run.task for run in done}):
            on_task = sorted((r for r in done if r.task == task), key=lambda r: r.seed)
            fifths = [run.intervention_rate_by_fifth or [] for run in on_task]  # done: given
            first = [by_fifth[0] for by_fifth in fifths]
            last = [by_fifth[-1] for by_fifth in fifths]
            entries.append(
                {
                    "algorithm": algorithm,
                    "human": human,
                    "task": task,
                    "first_fifth": float(np.mean(first)),
                    "last_fifth": float(np.mean(last)),
                    "seeds": [run.seed for run in on_task],
                    "first_fifth_by_seed": first,
                    "last_fifth_by_seed": last,
                }
            )
    return entries


def time_split(summaries: list[RunSummary]) -> list[dict]:
    """Per (algorithm, human): its finished runs' wall time, its share of all of them, and its
    split by part (summary.json's `time_s`; older runs without it are left out)."""
    timed = {
        key: [run.time_s for run in runs if run.status == "done" and run.time_s]
        for key, runs in sorted(_groups(summaries).items(), key=_group_order)
    }
    total = sum(sum(parts.values()) for runs in timed.values() for parts in runs)
    entries = []
    for (algorithm, human), runs in timed.items():
        if not runs:
            continue
        seconds: dict[str, float] = defaultdict(float)
        for parts in runs:
            for part, value in parts.items():
                seconds[part] += value
        wall = sum(seconds.values())
        entries.append(
            {
                "algorithm": algorithm,
                "human": human,
                "runs": len(runs),
                "seconds": wall,
                "share_of_all": wall / total,
                "parts": {part: value / wall for part, value in seconds.items()},
            }
        )
    return entries


def _group_order(item) -> tuple:
    (algorithm, human), _ = item
    return algorithm, human or ""


def compare_to_baseline(rows: list[dict], baseline: list[dict]) -> None:
    """Adds the baseline's IQM interval to each row, and flags a row whose new interval lies
    entirely below the baseline's (`below_baseline`)."""
    before = {(row["algorithm"], row["human"]): row for row in baseline}
    for row in rows:
        old = before.get((row["algorithm"], row["human"]))
        if old is None or old["iqm_success"] is None or row["iqm_success"] is None:
            row["baseline"], row["below_baseline"] = None, None
            continue
        row["baseline"] = f"{old['iqm_success']:.2f} [{old['ci_low']:.2f}, {old['ci_high']:.2f}]"
        row["below_baseline"] = row["ci_high"] < old["ci_low"]


def formatted(row: dict, key: str) -> str:
    value = row.get(key)
    if value is None:
        return "-"
    if key == "iqm_success":
        return f"{value:.2f} [{row['ci_low']:.2f}, {row['ci_high']:.2f}]"
    if key == "below_baseline":
        return "BELOW" if value else "ok"
    if isinstance(value, float):
        return f"{value:.0f}" if abs(value) >= 100 else f"{value:.2f}"
    return str(value)


def shown_columns(rows: list[dict]) -> list[str]:
    """The columns of report.md and the wide table, in order."""
    extra = [key for key in rows[0] if key.endswith("baseline")]
    hidden = {"ci_low", "ci_high"} | (set() if any(r["human"] for r in rows) else {"human"})
    return [key for key in (*COLUMNS, *extra) if key not in hidden and key in rows[0]]


def ranking_by_human(rows: list[dict]) -> tuple[list[str], list[list[str]]] | None:
    """With several humans: one line per human, one column per algorithm, each cell the IQM
    of final success, its rank among the algorithms with that human and S: how the ranking
    moves as the human changes. None with one human."""
    humans = sorted({row["human"] for row in rows if row["human"] is not None}, key=natural)
    if len(humans) < 2:
        return None
    algorithms = sorted({row["algorithm"] for row in rows if row["human"] is not None})
    cells = {(row["human"], row["algorithm"]): row for row in rows}
    lines = []
    for human in humans:
        scored = [cells.get((human, a)) for a in algorithms]
        order = sorted(
            (row["iqm_success"] for row in scored if row and row["iqm_success"] is not None),
            reverse=True,
        )
        line = [human]
        for row in scored:
            if row is None or row["iqm_success"] is None:
                line.append("-")
                continue
            rank = order.index(row["iqm_success"]) + 1  # ties share the better rank
            line.append(
                f"{row['iqm_success']:.2f} (#{rank}), S {formatted(row, 'violations_discounted')}"
            )
        lines.append(line)
    return ["human", *algorithms], lines


def natural(name: str) -> list:
    """Sort key that orders the numbers inside names by value (eps0 < eps0.1 < eps0.2)."""
    return [
        float(part) if part[:1].isdigit() else part for part in re.split(r"(\d+(?:\.\d+)?)", name)
    ]
