"""Paired comparisons of the algorithms of a results folder and their verdicts, with the
family-wise error rate held over the comparisons and the looks of the design.

A comparison's decision statistic is the task-balanced mean difference of final success,
algorithm minus reference, on the (task, seed) pairs both have; its p value is the exact
task-stratified sign-flip test's (`verdicts.signflip`). At each look (a round of seeds) the
open comparisons are decided by Holm's step-down at the alpha the look spends
(`verdicts.error`): `better` or `worse` where "no difference" is rejected, `equivalent` where
"a difference of at least delta" is, `unresolved` where neither is: the data cannot tell the
two apart at this level. A decided comparison keeps its verdict; with a margin, one that could
not reach it within the design's most seeds stops as futile. Each interval is the test's,
inverted, simultaneous over the look's comparisons (Bonferroni). The IQM difference and the
probability of improvement are described beside it, with 95% bootstrap intervals.

A side of several algorithms stands for its best: max over X minus max over Y is max over x of
min over y of the pairs' differences, so its interval is that max-min of the pairs' intervals,
each at the level divided by the |X| |Y| pairs, and its p values are the pairs' combined the
same way. With several humans, each comparison is made once per human.
"""

from collections import defaultdict
from dataclasses import dataclass, replace

import numpy as np

from benchsuite.config import Comparison, Decide
from benchsuite.errors import BadInput
from benchsuite.records import RunSummary
from benchsuite.report.stats import paired_difference
from benchsuite.verdicts import signflip
from benchsuite.verdicts.error import look_alphas, step_down
from benchsuite.verdicts.power import fewest_pairs, seeds_for_power

DESCRIPTIVE_LEVEL = 0.95
"""The level of the IQM difference's and P(X > Y)'s bootstrap intervals (descriptions)."""


@dataclass(frozen=True)
class Design:
    """What a report decides, and how: its comparisons, the family-wise `alpha`, the
    equivalence margin `delta`, the `power` seeds are planned for, the `spending` over the
    looks, and the seeds per cell of each look the design allows (`looks`; None: one look at
    the seeds there are) and of each look taken so far (`taken`; None: as many as the data
    cover)."""

    comparisons: list[Comparison]
    alpha: float = 0.05
    delta: float | None = None
    power: float = 0.8
    spending: str = "obrien-fleming"
    looks: list[int] | None = None
    taken: list[int] | None = None

    def plan(self) -> dict:
        """The design as rounds.json records it before the first look."""
        return {
            "comparisons": [comparison.model_dump() for comparison in self.comparisons],
            "alpha": self.alpha,
            "delta": self.delta,
            "power": self.power,
            "spending": self.spending,
            "looks": self.looks,
            "look_alphas": self.look_alphas(),
        }

    def look_alphas(self) -> list[float]:
        return look_alphas(self.looks, self.alpha, self.spending) if self.looks else [self.alpha]


def design(vs: list[str], suite, rounds: dict | None, algorithms: list[str]) -> Design:
    """A report's design: every other algorithm against each of `vs` (`--vs`), else the
    suite's `decide:` comparisons, else those `run` recorded in rounds.json; the settings
    from the suite, else rounds.json; the looks taken from rounds.json."""
    if suite is not None and suite.decide is not None:
        found = of_suite(suite)
    elif rounds:
        found = of_rounds(rounds)
    else:
        found = Design([])
    if vs:
        unknown = [ref for ref in vs if ref not in algorithms]
        if unknown:
            raise BadInput(
                f"--vs {unknown[0]}: no such algorithm in these results "
                f"(known: {', '.join(algorithms)})"
            )
        found = replace(
            found, comparisons=[c for ref in vs for c in Decide(vs=ref).expanded(algorithms)]
        )
    taken = [entry["seeds"] for entry in rounds["rounds"]] if rounds else None
    return replace(found, taken=taken)


def of_suite(suite) -> Design:
    """The design of a suite with `decide:`."""
    decide = suite.decide
    looks = suite.seed_rounds.counts() if suite.seed_rounds is not None else None
    return Design(
        suite.comparisons(), decide.alpha, decide.delta, decide.power, decide.spending, looks
    )


def of_rounds(rounds: dict) -> Design:
    """The design rounds.json recorded before its first look."""
    if "plan" not in rounds:  # written before plans were recorded: Bonferroni's one look
        comparisons = [Comparison.model_validate(c) for c in rounds["comparisons"]]
        return Design(comparisons, rounds["alpha"])
    plan = rounds["plan"]
    return Design(
        [Comparison.model_validate(c) for c in plan["comparisons"]],
        plan["alpha"],
        plan["delta"],
        plan["power"],
        plan["spending"],
        plan["looks"],
    )


def scores_by_cell(summaries: list[RunSummary]) -> dict[tuple, dict[tuple, float]]:
    """{(algorithm, human): {(task, seed): final success}} over the finished runs."""
    cells: dict[tuple, dict[tuple, float]] = defaultdict(dict)
    for summary in summaries:
        if summary.status == "done":
            key = (summary.algorithm_label, summary.human_label)
            cells[key][(summary.task, summary.seed)] = summary.score
    return cells


@dataclass(frozen=True)
class _Test:
    """One comparison tested at one look: its pairs and exact p values."""

    tasks: list[str]
    seeds: list[int]
    x: list[np.ndarray]  # one (seeds, tasks) matrix per member of each side
    y: list[np.ndarray]
    estimate: float
    p_better: float  # the two-sided form of each one-sided p, combined over the members
    p_worse: float
    p_above: float | None  # against "at most -delta", "at least delta"
    p_below: float | None
    p_exact: bool
    p_error: float
    best: tuple[int, int]  # the members chosen on the data

    @property
    def groups(self) -> int:
        return len(self.x) * len(self.y)

    @property
    def p_value(self) -> float:
        return min(1.0, self.groups * min(self.p_better, self.p_worse))

    @property
    def equivalence_p(self) -> float | None:
        if self.p_above is None or self.p_below is None:
            return None
        return min(1.0, self.groups * max(self.p_above, self.p_below))

    @property
    def differences(self) -> np.ndarray:
        """The paired differences of the members chosen on the data."""
        return self.x[self.best[0]] - self.y[self.best[1]]


def compare(summaries: list[RunSummary], plan: Design) -> tuple[list[dict], dict]:
    """(one entry per comparison and human, the correction used)."""
    cells = scores_by_cell(summaries)
    known = sorted({algorithm for algorithm, _ in cells})
    for comparison in plan.comparisons:
        for name in [name for side in comparison.members() for name in side]:
            if name not in known:
                raise BadInput(
                    f"{comparison.label}: no finished runs of {name!r} in these results "
                    f"(known: {', '.join(known)})"
                )
    humans = sorted({human for _, human in cells if human is not None}) or [None]
    keys = [(comparison, human) for comparison in plan.comparisons for human in humans]
    decisions = decide(cells, keys, plan)
    entries = [_entry(key, decision, plan) for key, decision in zip(keys, decisions, strict=True)]
    if len(humans) == 1:  # the human names no comparison
        entries = [{**entry, "human": None} for entry in entries]
    return entries, correction(plan, len(keys))


def correction(plan: Design, comparisons: int) -> dict:
    """How the report holds its error rate."""
    return {
        "method": "holm",
        "test": "exact task-stratified sign-flip test of the mean difference",
        "alpha": plan.alpha,
        "comparisons": comparisons,
        "looks": len(plan.looks) if plan.looks else 1,
        "spending": plan.spending,
        "look_alphas": plan.look_alphas(),
        "delta": plan.delta,
        "power": plan.power,
    }


def decide(cells: dict, keys: list[tuple], plan: Design) -> list[dict]:
    """Each (comparison, human)'s decision: the look that decided it (or the last taken),
    its test there, its verdict, the adjusted p values and the look's alpha."""
    alphas = plan.look_alphas()
    counts: list[int | None] = list(plan.taken or plan.looks or []) or [None]
    decisions: list[dict | None] = [None] * len(keys)
    last: dict[int, dict] = {}
    for look, count in enumerate(counts[: len(alphas)]):
        open_ = [i for i in range(len(keys)) if decisions[i] is None]
        if not open_:
            break
        found_tests = {i: _test(cells, keys[i], count, plan.delta) for i in open_}
        tests = {i: test for i, test in found_tests.items() if test is not None}
        runnable = list(tests)
        adjusted = step_down(
            [[tests[i].p_value, *_equivalence(tests[i])] for i in runnable], alphas[look]
        )
        final = look == len(alphas) - 1  # the design's last look: nothing left to stop
        for i, adjusted_ps in zip(runnable, adjusted, strict=True):
            test = tests[i]
            found = {
                "look": look,
                "test": test,
                "alpha": alphas[look],
                "open": len(open_),
                "p_adjusted": adjusted_ps[0],
                "equivalence_p_adjusted": adjusted_ps[1] if len(adjusted_ps) > 1 else None,
            }
            verdict = _verdict(found)
            if verdict == "unresolved" and not final and _futile(test, plan, len(open_)):
                verdict = "futile"
            last[i] = {**found, "verdict": verdict}
            if verdict != "unresolved":
                decisions[i] = last[i]
        for i in set(open_) - set(runnable) - set(last):
            last[i] = {"look": look, "test": None, "alpha": alphas[look], "open": len(open_)}
    return [decisions[i] or last[i] for i in range(len(keys))]


def _equivalence(test: "_Test") -> list[float]:
    return [] if test.equivalence_p is None else [test.equivalence_p]


def _verdict(found: dict) -> str:
    if found["p_adjusted"] <= found["alpha"]:
        return "better" if found["test"].estimate > 0 else "worse"
    adjusted = found["equivalence_p_adjusted"]
    if adjusted is not None and adjusted <= found["alpha"]:
        return "equivalent"
    return "unresolved"


def _futile(test: "_Test", plan: Design, comparisons: int) -> bool:
    """Whether the design's most seeds cannot give the planned power against its difference
    of interest (delta, or the difference seen where larger), at its last look's alpha."""
    if plan.delta is None or not plan.looks:
        return False
    needed = _seeds_for(test, plan, comparisons, max(plan.delta, abs(test.estimate)))
    return needed is not None and needed > plan.looks[-1]


def _planned_level(test: "_Test", plan: Design, comparisons: int) -> float:
    """The level seeds are planned at: the alpha of the design's last look at Holm's first
    step, divided by a group's pairs."""
    return plan.look_alphas()[-1] / (comparisons * test.groups)


def _seeds_for(test: "_Test", plan: Design, comparisons: int, target: float | None) -> int | None:
    """Seeds per cell for the planned power against `target` (None: the difference seen)."""
    level = _planned_level(test, plan, comparisons)
    return seeds_for_power(test.differences, level, plan.power, target)


def _test(cells: dict, key: tuple, count: int | None, delta: float | None) -> _Test | None:
    comparison, human = key
    x_names, y_names = comparison.members()
    x_cells = [_cell(cells, name, human) for name in x_names]
    y_cells = [_cell(cells, name, human) for name in y_names]
    tasks, seeds = _common([*x_cells, *y_cells])
    seeds = seeds[:count] if count is not None else seeds
    if not seeds or (count is not None and len(seeds) < count):
        return None

    def matrix(cell: dict) -> np.ndarray:
        return np.array([[cell[(task, seed)] for task in tasks] for seed in seeds])

    x, y = [matrix(c) for c in x_cells], [matrix(c) for c in y_cells]
    pairs = [[xi - yj for yj in y] for xi in x]
    zero = [[signflip.one_sided(d, 0.0) for d in row] for row in pairs]
    exact = all(t.error is None for row in zero for t in row)
    error = max([0.0, *(2.0 * t.error for row in zero for t in row if t.error is not None)])
    low = high = None
    if delta is not None:
        low = [[signflip.one_sided(d, -delta) for d in row] for row in pairs]
        high = [[signflip.one_sided(d, delta) for d in row] for row in pairs]
    means = np.array([[float(d.mean()) for d in row] for row in pairs])
    best = (int(np.argmax([m.mean() for m in x])), int(np.argmax([m.mean() for m in y])))
    return _Test(
        tasks=tasks,
        seeds=seeds,
        x=x,
        y=y,
        estimate=float(np.max(np.min(means, axis=1))),
        p_better=_lower_end([[2 * t.above for t in row] for row in zero]),
        p_worse=_upper_end([[2 * t.below for t in row] for row in zero]),
        p_above=None if low is None else _lower_end([[2 * t.above for t in r] for r in low]),
        p_below=None if high is None else _upper_end([[2 * t.below for t in r] for r in high]),
        p_exact=exact,
        p_error=error,
        best=best,
    )


def _lower_end(p: list[list[float]]) -> float:
    """The p of "max over x of min over y of the lower ends exceeds the shift": some x whose
    every pair's lower end does."""
    return float(min(1.0, np.min(np.max(np.array(p), axis=1))))


def _upper_end(p: list[list[float]]) -> float:
    """The p of "max over x of min over y of the upper ends falls short of the shift": for
    every x, some pair's upper end does."""
    return float(min(1.0, np.max(np.min(np.array(p), axis=1))))


def _entry(key: tuple, decision: dict, plan: Design) -> dict:
    comparison, human = key
    x, y = comparison.members()
    test: _Test | None = decision["test"]
    entry = {
        "name": comparison.label,
        "algorithm": x[0] if len(x) == 1 else x,
        "vs": y[0] if len(y) == 1 else y,
        "human": human,
        "statistic": "mean difference",
        "look": decision["look"] + 1,
        "alpha": decision["alpha"],
        "delta": plan.delta,
    }
    if test is None:
        return {
            **entry,
            **dict.fromkeys(("tasks", "diff", "diff_low", "diff_high", "interval_level")),
            **dict.fromkeys(("p_value", "p_exact", "p_error", "p_adjusted", "equivalence_p")),
            **dict.fromkeys(("equivalence_p_adjusted", "seeds_needed", "seeds_needed_for")),
            **dict.fromkeys(("iqm_diff", "iqm_low", "iqm_high", "algorithm_best", "vs_best")),
            **dict.fromkeys(("prob_improvement", "prob_low", "prob_high")),
            "seeds": 0,
            "verdict": "unresolved",
            "futile": False,
            "why": "no (task, seed) run that both sides have",
        }
    level = 1.0 - decision["alpha"] / decision["open"]
    low, high = _interval(test, level)
    described = paired_difference(test.x, test.y, DESCRIPTIVE_LEVEL)
    verdict, why = decision["verdict"], None
    needed, needed_for = None, None
    if verdict in ("unresolved", "futile"):
        needed, needed_for = _seeds_needed(test, plan, decision)
        why = _why_unresolved(test, decision)
        verdict = "unresolved"
    return {
        **entry,
        "tasks": test.tasks,
        "seeds": len(test.seeds),
        "diff": test.estimate,
        "diff_low": low,
        "diff_high": high,
        "interval_level": level,
        "p_value": test.p_value,
        "p_exact": test.p_exact,
        "p_error": test.p_error,
        "p_adjusted": decision["p_adjusted"],
        "equivalence_p": test.equivalence_p,
        "equivalence_p_adjusted": decision["equivalence_p_adjusted"],
        "verdict": verdict,
        "futile": decision["verdict"] == "futile",
        "why": why,
        "seeds_needed": needed,
        "seeds_needed_for": needed_for,
        "algorithm_best": x[test.best[0]],
        "vs_best": y[test.best[1]],
        "iqm_diff": described["diff"],
        "iqm_low": described["diff_low"],
        "iqm_high": described["diff_high"],
        "prob_improvement": described["prob_improvement"],
        "prob_low": described["prob_low"],
        "prob_high": described["prob_high"],
    }


def _interval(test: _Test, level: float) -> tuple[float, float]:
    """The comparison's interval at `level`: max over x of min over y of the pairs'."""
    pair_level = 1.0 - (1.0 - level) / test.groups
    ends = np.array(
        [[signflip.interval(xi - yj, pair_level) for yj in test.y] for xi in test.x]
    )  # (x, y, 2)
    return float(np.max(np.min(ends[..., 0], axis=1))), float(np.max(np.min(ends[..., 1], axis=1)))


def _seeds_needed(test: _Test, plan: Design, decision: dict) -> tuple[int | None, str | None]:
    """Seeds per cell for the planned power against delta, else the observed difference."""
    needed = _seeds_for(test, plan, decision["open"], plan.delta)
    if needed is None:
        return None, None
    target = f"delta {plan.delta:g}" if plan.delta is not None else "the observed difference"
    return needed, target


def _why_unresolved(test: _Test, decision: dict) -> str | None:
    differing = int(np.count_nonzero(test.differences))
    level = decision["alpha"] / decision["open"]
    smallest = test.groups * signflip.smallest_p(differing)
    if decision["verdict"] == "futile":
        return "futile: the design's most seeds give less than the planned power"
    if smallest > level:
        return (
            f"{differing} differing pairs: the exact test's smallest p, {smallest:.3g}, is "
            f"above the level {level:.3g}; it needs {fewest_pairs(level / test.groups)}"
        )
    return None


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
    """Whether no comparison is left to decide (each decided, or stopped as futile)."""
    return all(entry["verdict"] != "unresolved" or entry["futile"] for entry in entries)


def plan_seeds(summaries: list[RunSummary], plan: Design, humans: int = 1) -> list[dict]:
    """Per comparison of `plan`, the seeds per cell its verdict needs at the planned power,
    from the paired spread of a pilot's runs (`summaries`), at the level of the design's last
    look (Holm's first step), against delta, else the difference the pilot shows."""
    cells = scores_by_cell(summaries)
    pilot_humans = sorted({human for _, human in cells if human is not None}) or [None]
    comparisons = len(plan.comparisons) * humans
    planned = []
    for comparison in plan.comparisons:
        for human in pilot_humans:
            test = _test(cells, (comparison, human), None, None)
            label = human if len(pilot_humans) > 1 else None
            row = {"name": comparison.label, "human": label, "pilot_seeds": 0}
            if test is None:
                planned.append({**row, "seeds_needed": None, "spread": None, "diff": None})
                continue
            differences = test.differences
            planned.append(
                {
                    **row,
                    "pilot_seeds": len(test.seeds),
                    "tasks": len(test.tasks),
                    "diff": test.estimate,
                    "spread": float(np.sqrt(differences.var(axis=0, ddof=1).mean()))
                    if len(test.seeds) > 1
                    else None,
                    "level": _planned_level(test, plan, comparisons),
                    "seeds_needed": _seeds_for(test, plan, comparisons, plan.delta),
                    "against": f"delta {plan.delta:g}" if plan.delta is not None else "pilot's",
                }
            )
    return planned
