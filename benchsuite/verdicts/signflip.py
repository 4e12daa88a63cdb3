"""The exact paired sign-flip test of a difference between two algorithms, stratified by
task, on its decision statistic: the task-balanced mean difference.

A seed gives two algorithms the same training goals, evaluation goals and human stream, so
their runs on one (task, seed) are a pair, and `differences` is a (seeds, tasks) matrix of
paired differences. Every task has the same seeds, so the mean over tasks of each task's mean
difference is the mean of all P pairs. Under "no difference" the two runs of a pair are
exchangeable: each difference keeps or flips its sign with probability 1/2, independently,
and the 2^P sign patterns are equally likely. Flipping the subset F lowers the mean by
2 S_F / P (S_F: F's sum), so the one-sided p is P(S_F <= 0), and for a shift s (the null
"the difference is s") P(mean of F <= s). The test's confidence interval is the set of shifts
it does not reject: its ends are order statistics of the subsets' means (Hartigan 1969).

Success is a count over evaluation episodes, so the differences lie on a grid of 1/G: the
subset sums are integers and their distribution over all 2^P patterns is computed exactly by
adding one pair at a time (a convolution), at any P. Off a grid, or for an interval over more
than `EXACT_CELLS`, Monte Carlo draws `DRAWS` sign patterns and reports its error.
`scipy.stats.permutation_test(permutation_type="samples")` flips signs too, but enumerates
the 2^P patterns (exact to about 20 pairs) and inverts no interval.
"""

from dataclasses import dataclass

import numpy as np

DRAWS = 200_000
"""Sign patterns drawn where the test is not exact; seeded, so a report is reproducible."""
EXACT_CELLS = 2 * 10**8
"""The work (pairs x subset sizes x subset sums) up to which an interval is exact."""
_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Tested:
    """A p value: exact, or Monte Carlo with its standard error."""

    p: float
    exact: bool = True
    error: float = 0.0


@dataclass(frozen=True)
class Tails:
    """The one-sided p values of the null "the difference is `shift`": against a difference
    above it, P(F empty or mean of F <= shift), and below it, P(F empty or mean of F >=
    shift); with the Monte-Carlo standard error of the smaller, None where exact."""

    above: float
    below: float
    error: float | None = None


def p_value(differences: np.ndarray) -> Tested:
    """Two-sided p of "no difference": P(|mean*| >= |mean|) over the sign patterns."""
    tails = one_sided(differences, 0.0)
    return Tested(
        min(1.0, 2.0 * min(tails.above, tails.below)),
        tails.error is None,
        2.0 * (tails.error or 0.0),
    )


def equivalence_p(differences: np.ndarray, delta: float) -> Tested:
    """p of "the difference is at least delta in size" against "inside (-delta, delta)": two
    one-sided tests, each held to half the level, as the ends of a two-sided interval are. At
    or below a exactly when the interval at 1 - a lies inside (-delta, delta)."""
    low, high = one_sided(differences, -delta), one_sided(differences, delta)
    exact = low.error is None and high.error is None
    error = 0.0 if exact else 2.0 * max(low.error or 0.0, high.error or 0.0)
    return Tested(min(1.0, 2.0 * max(low.above, high.below)), exact, error)


def smallest_p(pairs: int) -> float:
    """The smallest two-sided p the test can give on `pairs` differing pairs: 2 / 2^P."""
    return min(1.0, 2.0 ** (1 - pairs))


def interval(differences: np.ndarray, level: float) -> tuple[float, float]:
    """The shifts the test does not reject at 1 - level, two-sided: (low, high), within
    [-1, 1], where success differences lie (the whole of it when no shift can be rejected)."""
    means, masses, empty = _subset_means(differences)
    tail = (1.0 - level) / 2.0
    low = _first_beyond(means, masses, empty, tail)
    high = -_first_beyond(-means[::-1], masses[::-1], empty, tail)
    return max(-1.0, low), min(1.0, high)


def _first_beyond(means: np.ndarray, masses: np.ndarray, empty: float, tail: float) -> float:
    """The smallest mean m with empty + mass(means <= m) > tail; -inf where none is needed."""
    if empty > tail:
        return -np.inf
    index = int(np.searchsorted(empty + np.cumsum(masses), tail, side="right"))
    return float(means[min(index, len(means) - 1)])


def one_sided(differences: np.ndarray, shift: float) -> Tails:
    """The one-sided p values of the null "the difference is `shift`"."""
    values = np.asarray(differences, float).ravel() - shift
    grid = _grid(values)
    if grid is None:
        return _drawn_tails(values)
    steps = np.rint(values * grid).astype(np.int64)
    steps = steps[steps != 0]  # a zero flips to itself: its factor is 1
    low = int(steps[steps < 0].sum())
    sums = np.zeros(int(steps[steps > 0].sum()) - low + 1)
    sums[-low] = 1.0
    for step in steps:  # the distribution of S_F, one pair at a time
        moved = np.zeros_like(sums)
        if step > 0:
            moved[step:] = sums[:-step]
        else:
            moved[:step] = sums[-step:]
        sums = 0.5 * (sums + moved)
    return Tails(float(sums[: -low + 1].sum()), float(sums[-low:].sum()))


def _drawn_tails(values: np.ndarray) -> Tails:
    sums = _drawn(values)[0]
    above = float(1 + np.count_nonzero(sums <= _TOLERANCE)) / (DRAWS + 1)
    below = float(1 + np.count_nonzero(sums >= -_TOLERANCE)) / (DRAWS + 1)
    p = min(above, below)
    return Tails(above, below, float(np.sqrt(p * (1 - p) / DRAWS)))


def _drawn(values: np.ndarray, chunk: int = 20_000) -> tuple[np.ndarray, np.ndarray]:
    """(S_F, |F|) of DRAWS random subsets F (each pair in F with probability 1/2)."""
    rng = np.random.default_rng(0)
    sums, sizes = [], []
    for start in range(0, DRAWS, chunk):
        flipped = rng.random((min(chunk, DRAWS - start), len(values))) < 0.5
        sums.append(flipped @ values)
        sizes.append(flipped.sum(axis=1))
    return np.concatenate(sums), np.concatenate(sizes)


def _subset_means(differences: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(the means of the non-empty subsets F, sorted; their masses; the empty subset's mass)."""
    values = np.asarray(differences, float).ravel()
    grid = _grid(values)
    steps = None if grid is None else np.rint(values * grid).astype(np.int64)
    span = 0 if steps is None else int(np.abs(steps).sum())
    if steps is None or len(values) * (len(values) + 1) * (2 * span + 1) > EXACT_CELLS:
        sums, sizes = _drawn(values)
        keep = sizes > 0
        means = sums[keep] / sizes[keep]
        order = np.argsort(means, kind="stable")
        return means[order], np.full(len(order), 1 / (DRAWS + 1)), 1 / (DRAWS + 1)
    low = int(steps[steps < 0].sum())
    joint = np.zeros((len(steps) + 1, span + 1))  # [|F|, S_F - low]
    joint[0, -low] = 1.0
    for step in steps:
        moved = np.zeros_like(joint)
        if step >= 0:
            moved[1:, step:] = joint[:-1, : joint.shape[1] - step]
        else:
            moved[1:, :step] = joint[:-1, -step:]
        joint = 0.5 * (joint + moved)
    assert grid is not None  # the exact branch: steps on a grid
    sizes, sums = np.nonzero(joint[1:])
    masses = joint[1:][sizes, sums]
    means = (sums + low) / ((sizes + 1) * grid)
    order = np.argsort(means, kind="stable")
    return means[order], masses[order], float(joint[0, -low])


def _grid(values: np.ndarray, largest: int = 1000) -> int | None:
    """The smallest G <= `largest` with every value a multiple of 1/G, else None."""
    unique = np.unique(np.round(values, 12))
    grids = np.arange(1, largest + 1)[:, None]
    scaled = unique[None, :] * grids
    fits = np.all(np.abs(scaled - np.rint(scaled)) < _TOLERANCE * grids, axis=1)
    found = np.flatnonzero(fits)
    return int(found[0] + 1) if len(found) else None
