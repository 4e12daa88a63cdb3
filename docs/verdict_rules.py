"""The family-wise error rate and the power of two verdict rules, measured by simulation on
the shape of the bench: 3 tasks, 4 algorithms, 10 evaluation episodes per run, seeds in rounds
of 5 up to 20 (4 looks), two comparisons, alpha 0.05.

NEW is the project's rule (`benchsuite.report.comparisons.decide`: the exact task-stratified
sign-flip test, Holm's step-down over the comparisons, alpha spent over the looks), with
O'Brien-Fleming and Pocock spending, and at one look of 5 seeds (the bench as shipped). OLD is
the rule before it, reimplemented here: a paired stratified percentile bootstrap of the IQM
difference at level 1 - alpha / (m L) (Bonferroni over the m comparisons and L looks), better
or worse where the interval excludes 0 and enough pairs differ, with 2,000 resamples (the
project used 10,000). Each rule is measured under no difference (the share of simulations
with any better or worse verdict, family-wise) and with pvp_2to1 0.15 above pvp (the share
deciding "pvp_2to1 vs pvp" better); the benches are seeded, so the table is reproducible.

    python docs/verdict_rules.py [--sims N]

prints a markdown table for docs/suites.md; N (default 2000) simulations per rule and setting.
"""

import argparse
import math
import time
from functools import cache, partial

import numpy as np
import scipy.stats

from benchsuite.config import Comparison
from benchsuite.report.comparisons import Design, decide

TASKS = {"reach-v3": 0.5, "push-v3": 0.3, "pick-place-v3": 0.95}
"""Each task's base success; pick-place near the ceiling."""
ALGORITHMS = ("pvp", "pvp_2to1", "bc", "hg_dagger")
EPISODES = 10
SEED_SPREAD = 0.15
"""The standard deviation of a (seed, task)'s effect, shared by the four algorithms."""
RUN_SPREAD = 0.1
"""The standard deviation of each run's own effect."""
COMPARISONS = [
    Comparison(algorithm="pvp_2to1", vs="pvp"),
    Comparison(
        algorithm=["pvp", "pvp_2to1"], vs=["bc", "hg_dagger"], name="best PVP vs best imitation"
    ),
]
ALPHA = 0.05
LOOKS = [5, 10, 15, 20]
ONE_LOOK = [5]
EFFECT = 0.15
OLD_REPS = 2_000


def bench_cells(rng: np.random.Generator, effect: float = 0.0, seeds: int = 20) -> dict:
    """One simulated bench, {(algorithm, None): {(task, seed): success}} for seeds 0 ..
    seeds-1: pvp_2to1 is `effect` above the others before clipping."""
    base = np.array(list(TASKS.values()))
    seed_effect = rng.normal(0.0, SEED_SPREAD, size=(seeds, len(TASKS)))
    cells = {}
    for algorithm in ALGORITHMS:
        shift = effect if algorithm == "pvp_2to1" else 0.0
        run = rng.normal(0.0, RUN_SPREAD, size=(seeds, len(TASKS)))
        success = rng.binomial(EPISODES, np.clip(base + seed_effect + run + shift, 0, 1))
        cells[(algorithm, None)] = {
            (task, seed): success[seed, column] / EPISODES
            for seed in range(seeds)
            for column, task in enumerate(TASKS)
        }
    return cells


def new_rule(cells: dict, looks: list[int], spending: str = "obrien-fleming") -> tuple:
    """(each comparison's verdict, seeds per cell used) by the project's `decide`."""
    if len(looks) > 1:
        plan = Design(COMPARISONS, ALPHA, 0.1, 0.8, spending, looks=looks, taken=looks)
    else:
        plan = Design(COMPARISONS, ALPHA, looks=None, taken=looks)
    decisions = decide(cells, [(c, None) for c in COMPARISONS], plan)
    return [d["verdict"] for d in decisions], max(looks[d["look"]] for d in decisions)


def old_rule(cells: dict, looks: list[int]) -> tuple:
    """(each comparison's verdict, seeds per cell used) by the rule of HEAD before the
    sign-flip test: at each look, each open comparison's bootstrap verdict."""
    level = 1.0 - ALPHA / (len(COMPARISONS) * len(looks))
    fewest = math.ceil(1.0 - math.log2(1.0 - level) - 1e-9)  # HEAD's stats.fewest_pairs
    tasks = sorted(TASKS)
    verdicts: list[str | None] = [None] * len(COMPARISONS)
    for count in looks:
        matrices = np.array(
            [
                [[cells[(a, None)][(task, seed)] for task in tasks] for seed in range(count)]
                for a in ALGORITHMS
            ]
        )  # (algorithms, seeds, tasks)
        resampled = np.take_along_axis(matrices[:, None], _draws(count)[None], axis=2)
        scores, point = _iqm(resampled), _iqm(matrices)  # (algorithms, reps), (algorithms,)
        for i, comparison in enumerate(COMPARISONS):
            if verdicts[i] is None:
                verdicts[i] = _old_verdict(comparison, matrices, scores, point, level, fewest)
        if None not in verdicts:
            return verdicts, count
    return [v or "unresolved" for v in verdicts], looks[-1]


@cache
def _draws(count: int) -> np.ndarray:
    """HEAD's stratified, paired resamples of `count` seeds (seeded 0): (reps, seeds, tasks)."""
    return np.random.default_rng(0).integers(0, count, size=(OLD_REPS, count, len(TASKS)))


def _iqm(scores: np.ndarray) -> np.ndarray:
    """rliable's IQM over the seeds x tasks of the last two axes."""
    flat = scores.reshape(*scores.shape[:-2], -1)
    return scipy.stats.trim_mean(flat, proportiontocut=0.25, axis=-1)


def _old_verdict(comparison, matrices, scores, point, level, fewest) -> str | None:
    """HEAD's verdict of one comparison at one look, None while unresolved: each side its
    best member, chosen again in every resample, for the interval; the pairs counted are
    those of the members best on the data."""
    x, y = ([ALGORITHMS.index(name) for name in side] for side in comparison.members())
    rows = np.arange(OLD_REPS)
    chosen_x = np.array(x)[np.argmax(scores[x], axis=0)]
    chosen_y = np.array(y)[np.argmax(scores[y], axis=0)]
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(scores[chosen_x, rows] - scores[chosen_y, rows], [tail, 1 - tail])
    best_x, best_y = x[int(np.argmax(point[x]))], y[int(np.argmax(point[y]))]
    if np.count_nonzero(matrices[best_x] != matrices[best_y]) < fewest:
        return None
    return "better" if low > 0.0 else "worse" if high < 0.0 else None


def simulate(rule, effect: float, sims: int, seed: int) -> tuple[list[list[str]], list[int]]:
    """Each simulated bench's verdicts and seeds per cell used, by `rule`."""
    rng = np.random.default_rng(seed)
    outcomes = [rule(bench_cells(rng, effect)) for _ in range(sims)]
    return [verdicts for verdicts, _ in outcomes], [seeds for _, seeds in outcomes]


def share(hits: list[bool]) -> tuple[float, float]:
    """(share, its Monte-Carlo standard error)."""
    rate = float(np.mean(hits))
    return rate, math.sqrt(rate * (1.0 - rate) / len(hits))


def family_wise_error(
    sims: int, seed: int = 0, spending: str = "obrien-fleming"
) -> tuple[float, float]:
    """(rate, standard error) of any false verdict under no difference, by the NEW rule with
    4 looks."""
    verdicts, _ = simulate(partial(new_rule, looks=LOOKS, spending=spending), 0.0, sims, seed)
    return share([any(v in ("better", "worse") for v in found) for found in verdicts])


RULES = [
    ("NEW: sign-flip, Holm, O'Brien-Fleming spending", LOOKS, partial(new_rule, looks=LOOKS)),
    (
        "NEW: sign-flip, Holm, Pocock spending",
        LOOKS,
        partial(new_rule, looks=LOOKS, spending="pocock"),
    ),
    ("NEW: sign-flip, Holm (as shipped)", ONE_LOOK, partial(new_rule, looks=ONE_LOOK)),
    ("OLD: bootstrap IQM, Bonferroni", LOOKS, partial(old_rule, looks=LOOKS)),
    ("OLD: bootstrap IQM, Bonferroni", ONE_LOOK, partial(old_rule, looks=ONE_LOOK)),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sims", type=int, default=2000, help="simulations per rule (2000)")
    args = parser.parse_args()
    start = time.perf_counter()
    print(
        "| rule | looks | false verdicts under the null (family-wise) "
        "| power for +0.15 (2:1 vs 1:1) | mean seeds per cell | simulations |"
    )
    print("|---|---|---|---|---|---|")
    for name, looks, rule in RULES:
        null, null_seeds = simulate(rule, 0.0, args.sims, seed=1)
        found, effect_seeds = simulate(rule, EFFECT, args.sims, seed=2)
        error = share([any(v in ("better", "worse") for v in verdicts) for verdicts in null])
        power = share([verdicts[0] == "better" for verdicts in found])
        print(
            f"| {name} | {len(looks)} ({', '.join(map(str, looks))} seeds) "
            f"| {error[0]:.3f} ± {error[1]:.3f} | {power[0]:.3f} ± {power[1]:.3f} "
            f"| {np.mean(null_seeds):.1f} (null), {np.mean(effect_seeds):.1f} (+0.15) "
            f"| {args.sims} |"
        )
    print(
        f"\nalpha {ALPHA}, 2 comparisons; ± one Monte-Carlo standard error; OLD with "
        f"{OLD_REPS:,} bootstrap resamples (the project used 10,000); "
        f"{time.perf_counter() - start:.0f} s."
    )


if __name__ == "__main__":
    main()
