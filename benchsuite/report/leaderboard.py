"""The leaderboard of a results folder: one row per algorithm (and human, where a suite has
several), ranked by the IQM of final success over runs x tasks with a 95% stratified
bootstrap interval, beside the human effort and safety figures."""

import csv
import io
import json
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from benchsuite.errors import BadInput
from benchsuite.report.stats import iqm_with_interval, probability_of_improvement
from benchsuite.runner.store import read_json

COLUMNS = {
    "algorithm": "algorithm",
    "human": "human",
    "iqm_success": "success IQM [95% CI]",
    "ci_low": "CI low",
    "ci_high": "CI high",
    "mean_return": "return",
    "human_steps": "human steps",
    "intervention_rate": "psi",
    "violations_discounted": "S",
    "bound_held": "eq.7 held",
    "train_cost": "cost (train)",
    "eval_cost": "cost (eval)",
    "runs": "runs",
    "failed": "failed",
    "wall_s": "wall s",
}

COSTS = ("train_cost", "eval_cost")
"""A task's safety cost (MetaDrive's): over training, and per episode at the final evaluation."""


def load_summaries(results: Path) -> list[dict]:
    if not results.is_dir():
        raise BadInput(f"{results}: no such results folder")
    summaries = [read_json(path) for path in sorted(results.glob("*/summary.json"))]
    summaries = [summary for summary in summaries if summary]
    if not summaries:
        raise BadInput(f"{results}: no run summaries (*/summary.json) in this folder")
    return summaries


def score_matrix(runs: list[dict]) -> np.ndarray:
    """(seeds, tasks) of final success, over the seeds that every task has."""
    by_task: dict[str, dict[int, float]] = defaultdict(dict)
    for run in runs:
        by_task[run["task"]][run["seed"]] = run["final_success"]
    seeds = sorted(set.intersection(*(set(seeds) for seeds in by_task.values())))
    return np.array([[by_task[task][seed] for task in sorted(by_task)] for seed in seeds])


def _mean(runs: list[dict], key: str) -> float | None:
    values = [run[key] for run in runs if run.get(key) is not None]
    return float(np.mean(values)) if values else None


def leaderboard(summaries: list[dict], vs: str | None = None) -> list[dict]:
    several_humans = len({s["human"] for s in summaries if s["human"] is not None}) > 1
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for summary in summaries:
        key = (summary["algorithm"], summary["human"] if several_humans else None)
        groups[key].append(summary)
    if vs is not None and vs not in {algorithm for algorithm, _ in groups}:
        known = ", ".join(sorted({algorithm for algorithm, _ in groups}))
        raise BadInput(f"--vs {vs}: no such algorithm in these results (known: {known})")
    matrices, rows = {}, []
    for (algorithm, human), runs in groups.items():
        done = [run for run in runs if run["status"] == "done"]
        row = dict.fromkeys(COLUMNS)
        row.update(
            algorithm=algorithm,
            human=human,
            runs=len(done),
            failed=sum(run["status"] == "failed" for run in runs),
        )
        if done:
            matrices[(algorithm, human)] = matrix = score_matrix(done)
            row["iqm_success"], row["ci_low"], row["ci_high"] = iqm_with_interval(matrix)
            for key in ("human_steps", "intervention_rate", "violations_discounted", "wall_s"):
                row[key] = _mean(done, key)
            row.update({key: _mean(done, key) for key in COSTS})
            row["mean_return"] = _mean(done, "final_return")
            checked = [run["bound_holds"] for run in done if run["bound_holds"] is not None]
            row["bound_held"] = float(np.mean(checked)) if checked else None
        rows.append(row)
    if vs is not None:
        for row in rows:
            key = (row["algorithm"], row["human"])
            # against vs with the same human, else vs's runs without one
            base = matrices.get((vs, row["human"]), matrices.get((vs, None)))
            comparable = key in matrices and base is not None and key[0] != vs
            if comparable and matrices[key].shape == base.shape:
                row[f"P(> {vs})"] = probability_of_improvement(matrices[key], base)[0]
    for key in COSTS:  # the columns of a task's safety cost only where some run has one
        if all(row[key] is None for row in rows):
            for row in rows:
                del row[key]
    rows.sort(
        key=lambda row: -1.0 if row["iqm_success"] is None else row["iqm_success"], reverse=True
    )
    return rows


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
    extra = [key for key in rows[0] if key.startswith("P(>") or key.endswith("baseline")]
    hidden = {"ci_low", "ci_high"} | (set() if any(r["human"] for r in rows) else {"human"})
    hidden |= {key for key in COSTS if key not in rows[0]}
    return [key for key in (*COLUMNS, *extra) if key not in hidden]


def to_markdown(rows: list[dict], title: str) -> str:
    keys = shown_columns(rows)
    text = f"# {title}\n\n" + _markdown_table(
        [COLUMNS.get(k, k) for k in keys], [[formatted(row, key) for key in keys] for row in rows]
    )
    ranking = ranking_by_human(rows)
    if ranking:
        text += "\n## Ranking by human (IQM of final success, rank, S)\n\n" + _markdown_table(
            *ranking
        )
    return text


def _markdown_table(header: list[str], lines: list[list[str]]) -> str:
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(rows) + "\n"


def ranking_by_human(rows: list[dict]) -> tuple[list[str], list[list[str]]] | None:
    """With several humans: one line per human, one column per algorithm, each cell the IQM
    of final success, its rank among the algorithms with that human and S: how the ranking
    moves as the human changes. None with one human."""
    humans = sorted({row["human"] for row in rows if row["human"] is not None}, key=_natural)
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


def _natural(name: str) -> list:
    """Sort key that orders the numbers inside names by value (eps0 < eps0.1 < eps0.2)."""
    return [
        float(part) if part[:1].isdigit() else part for part in re.split(r"(\d+(?:\.\d+)?)", name)
    ]


def to_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def to_json(rows: list[dict]) -> str:
    return json.dumps(rows, indent=2, allow_nan=False)
