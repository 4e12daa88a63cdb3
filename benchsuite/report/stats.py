"""Interval estimates over runs x tasks, as rliable defines them: the IQM, mean, median and
optimality gap of final success and the performance profile, each with a 95% stratified
bootstrap interval; and the description of a paired comparison (the difference of IQMs and
the probability of improvement, with a paired stratified bootstrap). Descriptions only: the
verdicts come from the exact test of `benchsuite.verdicts`. Pure functions on arrays: (runs,
tasks) score matrices.

The statistics are rliable's (`rliable.metrics`, its percentile stratified bootstrap); the
resampling is done here, vectorised over all resamples at once: rliable's loop costs about
0.6 s per interval, which made a report of a bench take a minute. The tests hold the two to the
same numbers.
"""

import numpy as np
import scipy.stats

BOOTSTRAP_REPS = 10_000
"""Resamples per interval; seeded, so a report is reproducible."""


def stratified_resamples(
    matrices: np.ndarray, reps: int = BOOTSTRAP_REPS, seed: int = 0
) -> np.ndarray:
    """(members, reps, runs, tasks) resamples of (members, runs, tasks) matrices: within each
    task, runs drawn with replacement (stratified), the same draws for every member (paired)."""
    _, runs, tasks = matrices.shape
    draws = np.random.default_rng(seed).integers(0, runs, size=(reps, runs, tasks))
    return np.take_along_axis(matrices[:, None], draws[None], axis=2)


def iqm(scores: np.ndarray) -> np.ndarray:
    """rliable's aggregate_iqm: the 25% trimmed mean over the runs x tasks of the last two
    axes."""
    flat = scores.reshape(*scores.shape[:-2], -1)
    return scipy.stats.trim_mean(flat, proportiontocut=0.25, axis=-1)


def mean(scores: np.ndarray) -> np.ndarray:
    """rliable's aggregate_mean: the mean over tasks of each task's mean."""
    return scores.mean(axis=-2).mean(axis=-1)


def median(scores: np.ndarray) -> np.ndarray:
    """rliable's aggregate_median: the median over tasks of each task's mean."""
    return np.median(scores.mean(axis=-2), axis=-1)


def optimality_gap(scores: np.ndarray) -> np.ndarray:
    """rliable's aggregate_optimality_gap (gamma 1): how far the scores fall short of 1."""
    return 1.0 - np.minimum(scores, 1.0).mean(axis=(-2, -1))


AGGREGATES = {"IQM": iqm, "mean": mean, "median": median, "optimality gap": optimality_gap}


def interval(
    scores: np.ndarray, statistic=iqm, level: float = 0.95, seed: int = 0
) -> tuple[float, float, float]:
    """(estimate, low, high) of `statistic` on a (runs, tasks) matrix, with its percentile
    stratified bootstrap interval at `level`."""
    estimates = statistic(stratified_resamples(scores[None].astype(float), seed=seed)[0])
    low, high = _percentiles(estimates, level)
    return float(statistic(scores.astype(float))), float(low), float(high)


def iqm_with_interval(scores: np.ndarray, seed: int = 0) -> tuple[float, float, float]:
    """(IQM, low, high) of a (runs, tasks) matrix, 95% stratified bootstrap interval."""
    return interval(scores, iqm, 0.95, seed)


def performance_profile(
    scores: np.ndarray, taus: np.ndarray, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """rliable's score distribution: per tau, the share of runs x tasks scoring above it, and
    its 95% stratified bootstrap interval (2, len(taus))."""

    def profile(x: np.ndarray) -> np.ndarray:
        return (x[..., None] > taus).mean(axis=(-3, -2))

    resampled = profile(stratified_resamples(scores[None].astype(float), seed=seed)[0])
    return profile(scores.astype(float)), _percentiles(resampled, 0.95)


def paired_difference(
    x: list[np.ndarray],
    y: list[np.ndarray],
    level: float = 0.95,
    reps: int = BOOTSTRAP_REPS,
    seed: int = 0,
) -> dict:
    """IQM of X minus IQM of Y with a paired, stratified bootstrap interval at `level`, and the
    probability of improvement P(X > Y) with its interval.

    `x` and `y` hold one (seeds, tasks) score matrix per member of a side, all of one shape,
    row i of every matrix being seed i: a seed gives every algorithm the same training and
    evaluation goals and the same human stream, so the runs of one (task, seed) are a pair. A
    resample draws seeds with replacement within each task (stratified) and takes the same
    draws for every matrix (paired). A side of several members scores as its best member, chosen
    again in each resample, so that the interval carries the choice.

    Returns diff, diff_low, diff_high, prob_improvement, prob_low, prob_high, and the members
    chosen on the data (best_x, best_y: indices)."""
    matrices = np.stack([*x, *y]).astype(float)  # (members, seeds, tasks)
    resampled = stratified_resamples(matrices, reps, seed)  # (members, reps, seeds, tasks)
    scores = iqm(resampled)  # (members, reps)
    point = iqm(matrices)
    split = len(x)
    best_x, best_y = int(np.argmax(point[:split])), split + int(np.argmax(point[split:]))
    chosen_x = np.argmax(scores[:split], axis=0)
    chosen_y = split + np.argmax(scores[split:], axis=0)
    rows = np.arange(reps)
    diffs = scores[chosen_x, rows] - scores[chosen_y, rows]
    probs = probability_of_improvement(resampled[chosen_x, rows], resampled[chosen_y, rows])
    diff_low, diff_high = _percentiles(diffs, level)
    prob_low, prob_high = _percentiles(probs, level)
    return {
        "diff": float(point[best_x] - point[best_y]),
        "diff_low": float(diff_low),
        "diff_high": float(diff_high),
        "prob_improvement": float(probability_of_improvement(matrices[best_x], matrices[best_y])),
        "prob_low": float(prob_low),
        "prob_high": float(prob_high),
        "best_x": best_x,
        "best_y": best_y - split,
    }


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """rliable's P(X > Y): per task the share of all (x run, y run) pairs with x above y,
    ties counting half, averaged over tasks; over the last two axes (runs, tasks). Unpaired:
    it compares every run of X with every run of Y, not each seed's pair."""
    above = (x[..., :, None, :] > y[..., None, :, :]).mean(axis=(-3, -2))
    ties = (x[..., :, None, :] == y[..., None, :, :]).mean(axis=(-3, -2))
    return (above + 0.5 * ties).mean(axis=-1)


def _percentiles(estimates: np.ndarray, level: float) -> np.ndarray:
    tail = (1.0 - level) / 2.0
    return np.quantile(estimates, [tail, 1.0 - tail], axis=0)
