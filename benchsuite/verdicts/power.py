"""The seeds a verdict needs: the fewest for the exact test to reach a level at all, and those
that give it a stated power against a difference of interest, from the paired spread seen.

Power by the normal approximation of the sign-flip test: with P pairs of within-task
standard deviation sigma and a true difference mu, the mean difference spreads as
sigma / sqrt(P), and the test's null spreads as sqrt(E[d^2] / P), E[d^2] = sigma^2 + mu^2
(the flips do not centre the differences). It rejects with probability `power` when
sqrt(P) mu = z_power sigma + z_level sqrt(sigma^2 + mu^2). tests/test_verdicts.py checks by
resampling observed pairs that the planned seeds decide as often as planned.
"""

import math

import numpy as np
import scipy.stats


def fewest_pairs(level: float) -> int:
    """The fewest differing pairs at which the exact two-sided test can reach `level`: its
    smallest p, 2 / 2^P, must not exceed it."""
    return max(1, math.ceil(1.0 - math.log2(level) - 1e-9))


def seeds_for_power(
    differences: np.ndarray, level: float, power: float, delta: float | None = None
) -> int | None:
    """Seeds per (task, algorithm) cell at which the exact test at `level` decides with
    probability `power`, against a difference `delta` on every task, or else against the
    observed one (whose tied pairs, the share seen, cannot show it), from the (seeds, tasks)
    paired differences seen; None when there is no difference to detect or fewer than two
    seeds to measure the spread."""
    seeds, tasks = differences.shape
    observed = float(differences.mean())
    target = abs(observed) if delta is None else abs(delta)
    if seeds < 2 or target < 1e-9:  # no difference (to the floats' rounding)
        return None
    sigma = math.sqrt(float(differences.var(axis=0, ddof=1).mean()))
    differing = 1.0 if delta is not None else np.count_nonzero(differences) / differences.size
    # against the observed difference, the tasks keep their own: their spread about 0 widens
    # the test's null as much as the seeds' spread does
    task_means = differences.mean(axis=0)
    null_sigma = None if delta is not None else math.sqrt(sigma**2 + float(np.mean(task_means**2)))
    return seeds_at_spread(sigma, target, tasks, level, power, differing, null_sigma)


def seeds_at_spread(
    sigma: float,
    target: float,
    tasks: int,
    level: float,
    power: float,
    differing: float = 1.0,
    null_sigma: float | None = None,
) -> int:
    """Seeds per cell for `power` at `level` against a difference `target` on each of `tasks`
    tasks, when a pair's difference spreads by `sigma` within a task and a share `differing`
    of the pairs differ at all (the exact test's floor counts only those). The sign-flip
    test's null spreads by a pair's root mean square, `null_sigma` (default: that of `target`
    on every task, hypot(sigma, target))."""
    z_level = scipy.stats.norm.isf(level / 2.0)
    z_power = scipy.stats.norm.ppf(power)
    null = math.hypot(sigma, target) if null_sigma is None else null_sigma
    pairs = ((z_power * sigma + z_level * null) / target) ** 2
    exact = math.ceil(fewest_pairs(level) / (tasks * differing))
    return max(math.ceil(pairs / tasks), exact)
