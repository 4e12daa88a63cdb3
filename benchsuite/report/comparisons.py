"""Paired comparisons of the algorithms of a results folder, with verdicts whose error rate is
controlled over the whole report.

Each comparison is the difference of IQM of final success, algorithm minus reference, on the
(task, seed) cells both have, with a paired stratified bootstrap interval (`stats`), and its
verdict: `better` or `worse` when the interval excludes 0 and enough pairs differ for a
sign-flip test to decide at its level (`stats.fewest_pairs`), else `unresolved`. The family-wise
error rate `alpha` is split evenly (Bonferroni) over the m comparisons of the report and the
L looks at the data a suite with rounds of seeds may take (each round decides on its data):
every interval is read at level 1 - alpha / (m L), so that the chance of any wrong verdict in
the report, over all its rounds, stays below alpha. Bonferroni keeps each interval and its
verdict one statement (Holm's step-down would decide more but then an interval and its verdict
can disagree). With several humans, each comparison is made once per human.
"""

import math
from collections import defaultdict

import numpy as np

from benchsuite.config import Comparison, Decide
from benchsuite.errors import BadInput
from benchsuite.records import RunSummary
from benchsuite.report.stats import fewest_pairs, paired_difference, seeds_needed, verdict


def design(
    vs: list[str], suite, rounds: dict | None, algorithms: list[str]
) -> tuple[list[Comparison], float, int]:
    """(comparisons, alpha, looks) of a report: every other algorithm against each of `vs`
    (`--vs`), else the suite's `decide:` comparisons (`suite`, else as `run` recorded them in
    rounds.json). The looks are the rounds of seeds the data were gathered in: each round may
    have decided, so each counts in the correction."""
    looks = 1
    if rounds:
        looks = rounds["looks"]
    elif suite is not None and suite.seed_rounds is not None:
        looks = len(suite.seed_rounds.counts())
    if vs:
        unknown = [ref for ref in vs if ref not in algorithms]
        if unknown:
            raise BadInput(
                f"--vs {unknown[0]}: no such algorithm in these results "
                f"(known: {', '.join(algorithms)})"
            )
        comparisons = [c for ref in vs for c in Decide(vs=ref).expanded(algorithms)]
        return comparisons, 0.05, looks
    if suite is not None:
        return suite.comparisons(), suite.decide.alpha if suite.decide else 0.05, looks
    if rounds:
        comparisons = [Comparison.model_validate(c) for c in rounds["comparisons"]]
        return comparisons, rounds["alpha"], looks
    return [], 0.05, looks


def correction(alpha: float, comparisons: int, looks: int) -> dict:
    """How the report controls its error rate, and the level of each interval."""
    return {
        "method": "bonferroni",
        "alpha": alpha,
        "comparisons": comparisons,
        "looks": looks,
        "level": 1.0 - alpha / max(1, comparisons * looks),
    }


def scores_by_cell(summaries: list[RunSummary]) -> dict[tuple, dict[tuple, float]]:
    """{(algorithm, human): {(task, seed): final success}} over the finished runs."""
    cells: dict[tuple, dict[tuple, float]] = defaultdict(dict)
    for summary in summaries:
        if summary.status == "done":
            key = (summary.algorithm, summary.human)
            cells[key][(summary.task, summary.seed)] = summary.score
    return cells


def compare(
    summaries: list[RunSummary],
    comparisons: list[Comparison],
    alpha: float = 0.05,
    looks: int = 1,
) -> tuple[list[dict], dict]:
    """(one entry per comparison and human, the correction used)."""
    cells = scores_by_cell(summaries)
    known = sorted({algorithm for algorithm, _ in cells})
    for comparison in comparisons:
        x_side, y_side = comparison.members()
        for name in [*x_side, *y_side]:
            if name not in known:
                raise BadInput(
                    f"{comparison.label}: no finished runs of {name!r} in these results "
                    f"(known: {', '.join(known)})"
                )
    humans = sorted({human for _, human in cells if human is not None}) or [None]
    pairs = [(comparison, human) for comparison in comparisons for human in humans]
    used = correction(alpha, len(pairs), looks)
    entries = [_entry(comparison, human, cells, used["level"]) for comparison, human in pairs]
    if len(humans) == 1:  # the human names no comparison
        entries = [{**entry, "human": None} for entry in entries]
    return entries, used


def _entry(comparison: Comparison, human: str | None, cells: dict, level: float) -> dict:
    x, y = comparison.members()
    sides = [[_cell(cells, name, human) for name in side] for side in (x, y)]
    tasks, seeds = _common([*sides[0], *sides[1]])
    entry = {
        "name": comparison.label,
        "algorithm": x[0] if len(x) == 1 else x,
        "vs": y[0] if len(y) == 1 else y,
        "human": human,
        "level": level,
        "tasks": tasks,
        "seeds": len(seeds),
    }
    if not seeds:
        return {
            **entry,
            **dict.fromkeys(("diff", "diff_low", "diff_high", "prob_improvement")),
            **dict.fromkeys(("prob_low", "prob_high", "seeds_needed", "p_value")),
            "algorithm_best": None,
            "vs_best": None,
            "verdict": "unresolved",
            "why": "no (task, seed) run that both sides have",
        }
    matrices = [
        [np.array([[cell[(task, seed)] for task in tasks] for seed in seeds]) for cell in side]
        for side in sides
    ]
    stats = paired_difference(matrices[0], matrices[1], level)
    decided = verdict(stats["diff_low"], stats["diff_high"])
    # a tied pair has no sign to flip: only the pairs that differ count (the best members')
    differing = matrices[0][stats["best_x"]] != matrices[1][stats["best_y"]]
    pairs, fewest = int(np.count_nonzero(differing)), fewest_pairs(level)
    why = None
    if pairs < fewest:
        decided, why = "unresolved", f"too few differing pairs: {pairs} < {fewest}"
    needed = None
    if decided == "unresolved":
        needed = seeds_needed(stats["diff"], stats["diff_low"], stats["diff_high"], len(seeds))
        if needed is not None:  # and enough differing pairs, at this share of ties
            needed = max(needed, math.ceil(fewest * len(seeds) / max(pairs, 1)))
    return {
        **entry,
        **{key: stats[key] for key in ("diff", "diff_low", "diff_high", "prob_improvement")},
        **{key: stats[key] for key in ("prob_low", "prob_high", "p_value")},
        "algorithm_best": x[stats["best_x"]],
        "vs_best": y[stats["best_y"]],
        "verdict": decided,
        "seeds_needed": needed,
        "why": why,
    }


def _cell(cells: dict, algorithm: str, human: str | None) -> dict:
    """An algorithm's scores with `human`, else its runs without a human (expert, td3)."""
    return cells.get((algorithm, human)) or cells.get((algorithm, None)) or {}


def _common(cells: list[dict]) -> tuple[list[str], list[int]]:
    """The tasks every cell has, and the seeds every cell has on every one of those tasks."""
    tasks = sorted(set.intersection(*({task for task, _ in cell} for cell in cells)))
    seeds = sorted(
        set.intersection(
            *({seed for task, seed in cell if task in tasks} for cell in cells),
        )
    )
    seeds = [s for s in seeds if all((task, s) in cell for cell in cells for task in tasks)]
    return tasks, seeds


def resolved(entries: list[dict]) -> bool:
    return all(entry["verdict"] != "unresolved" for entry in entries)
