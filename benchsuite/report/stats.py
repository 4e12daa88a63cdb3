"""Interval estimates over runs x tasks, with rliable: IQM of final success with a 95%
stratified bootstrap interval, and the probability of improvement of one algorithm over
another. Pure functions on arrays: (runs, tasks) score matrices."""

import contextlib
import warnings

import numpy as np
from rliable import library as rly
from rliable import metrics

# rliable 1.2 hands arch a RandomState, which arch 7 accepts with a FutureWarning.
warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)

BOOTSTRAP_REPS = 2000
"""Bootstrap resamples; the estimates are seeded, so a report is reproducible."""


@contextlib.contextmanager
def _seeded_global_rng(seed: int):
    """rliable 1.2's stratified bootstrap draws from numpy's global generator (whatever
    `random_state` says): seed it for the call, then put it back."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def iqm_with_interval(scores: np.ndarray, seed: int = 0) -> tuple[float, float, float]:
    """(IQM, low, high) of a (runs, tasks) matrix: the 25% trimmed mean over all its cells, and
    the 95% interval of the bootstrap that resamples runs within each task."""
    with _seeded_global_rng(seed):
        estimates, intervals = rly.get_interval_estimates(
            {"x": scores},
            lambda x: np.array([metrics.aggregate_iqm(x)]),
            reps=BOOTSTRAP_REPS,
            random_state=np.random.RandomState(seed),
        )
    return float(estimates["x"][0]), float(intervals["x"][0, 0]), float(intervals["x"][1, 0])


def probability_of_improvement(
    scores_x: np.ndarray, scores_y: np.ndarray, seed: int = 0
) -> tuple[float, float, float]:
    """P(X > Y) averaged over tasks (ties count half), with its 95% bootstrap interval."""
    with _seeded_global_rng(seed):
        estimates, intervals = rly.get_interval_estimates(
            {"pair": (scores_x, scores_y)},
            metrics.probability_of_improvement,
            reps=BOOTSTRAP_REPS,
            random_state=np.random.RandomState(seed),
        )
    low, high = np.ravel(intervals["pair"])
    return float(estimates["pair"]), float(low), float(high)
