"""How the variance of a paired difference in final success splits between training seeds and
evaluation goals, and the number of final evaluation episodes (one a goal) that buys a
verdict the most precision per CPU second.

A comparison pairs two algorithms' runs of one seed; both play the same fixed goals. Their
difference on goal g of seed s, D[s, g] = Y_a[s, g] - Y_b[s, g], is a crossed layout of
seeds x goals without replication: D = mu + seed_s + goal_g + interaction_sg. The final
success over the first m goals then spreads over seeds as

    spread(m)^2 = seed + interaction / m

(every pair plays the same goals, so their own effect is the same in every pair); were the
goals drawn anew for each run, as PVP4Real's evaluation draws its scenarios, `goal / m` would
add. The variances are the two-way ANOVA's moment estimates.

A seed's CPU time is the run's other work plus m episodes; the verdict's precision grows as
seeds / spread(m)^2. Their product is least at m* = sqrt(run_s * interaction / (episode_s *
seed)).
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VarianceSplit:
    """The variance components of a paired difference in success, per episode played (the
    moment estimates as they come: a small component may be estimated below 0)."""

    seed: float  # between training seeds: what more episodes cannot remove
    goal: float  # between goals, the same in every pair when the goals are fixed
    interaction: float  # seed x goal (with each episode's own noise): shrinks as 1 / episodes
    seeds: int
    episodes: int

    def spread(self, episodes: int, drawn: bool = False) -> float:
        """The standard deviation over seeds of the difference in success on `episodes` goals
        (fixed ones, or with `drawn` ones each run draws anew)."""
        per_episode = self.interaction + (max(self.goal, 0.0) if drawn else 0.0)
        return math.sqrt(max(self.seed, 0.0) + per_episode / episodes)


def variance_split(differences: np.ndarray) -> VarianceSplit:
    """The components of (seeds, episodes) paired differences of success (1, 0 or -1 each).

    Args:
        differences: at least two seeds and two episodes, on the same goals for every seed.

    Returns:
        The split, its estimates raw, so that pooling them over tasks is unbiased (`spread`
        takes a negative seed part as 0).
    """
    seeds, episodes = differences.shape
    if seeds < 2 or episodes < 2:
        raise ValueError(f"a split needs two seeds and two episodes, got {seeds} and {episodes}")
    by_seed = differences.mean(axis=1)
    by_goal = differences.mean(axis=0)
    residual = differences - by_seed[:, None] - by_goal[None, :] + differences.mean()
    mean_square = float((residual**2).sum()) / ((seeds - 1) * (episodes - 1))
    seed = (episodes * float(by_seed.var(ddof=1)) - mean_square) / episodes
    goal = (seeds * float(by_goal.var(ddof=1)) - mean_square) / seeds
    return VarianceSplit(seed, goal, mean_square, seeds, episodes)


def pooled(splits: list[VarianceSplit]) -> VarianceSplit:
    """The mean split over tasks (a verdict's spread is the mean of its tasks' variances)."""
    return VarianceSplit(
        seed=float(np.mean([split.seed for split in splits])),
        goal=float(np.mean([split.goal for split in splits])),
        interaction=float(np.mean([split.interaction for split in splits])),
        seeds=min(split.seeds for split in splits),
        episodes=min(split.episodes for split in splits),
    )


def cpu_per_precision(split: VarianceSplit, episodes: int, run_s: float, episode_s: float) -> float:
    """CPU seconds a seed costs times the variance it leaves: lower buys a verdict cheaper.

    Args:
        episodes: final evaluation episodes.
        run_s: a run's seconds apart from its final evaluation.
        episode_s: the seconds of one final evaluation episode.
    """
    return (run_s + episodes * episode_s) * split.spread(episodes) ** 2


def best_episodes(split: VarianceSplit, run_s: float, episode_s: float, most: int) -> int:
    """The final evaluation's episodes, from 1 to `most`, of the least `cpu_per_precision`
    (the cost is convex in them: the optimum's two neighbours hold the least)."""
    if split.seed <= 0.0:
        return most
    optimum = math.sqrt(run_s * max(split.interaction, 0.0) / (episode_s * split.seed))
    candidates = {min(most, max(1, math.floor(optimum))), min(most, max(1, math.ceil(optimum)))}
    return min(sorted(candidates), key=lambda m: cpu_per_precision(split, m, run_s, episode_s))
