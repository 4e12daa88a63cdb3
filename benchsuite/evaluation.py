"""Evaluation: a deterministic policy alone on a task's fixed evaluation goals.

An episode succeeds when `info["success"]` was 1 at any of its steps (Meta-World computes it
per step and it can fall back to 0); the task envs report that as `info["is_success"]`. An
evaluation may end each episode at its first success (`eval_until_success`): the success rate
is the same, the steps after it are not played, and the return is the return up to it. A
task's safety cost (`info["cost"]`, MetaDrive's crashes and leaving the road) is summed.
"""

import contextlib
from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from benchsuite.tasks import Task

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Episode:
    success: bool
    episode_return: float
    length: int
    steps_to_success: int | None  # first step (1-based) at which the task was solved
    cost: float = 0.0  # the task's safety cost over the episode (0 for a task without one)
    route_completion: float | None = None  # the share of the route driven at the end, where
    # the task reports it (`info["route_completion"]`, MetaDrive's)


def run_episode(
    env: gym.Env, policy: Policy, goal=None, until_success: bool = False, seed: int | None = None
) -> Episode:
    """One episode on `goal`; with `until_success` it ends at its first success (the success
    is the same, its return and cost are those up to that step). `seed`: a seeded reset, which
    starts the env as a new one (the task contract)."""
    obs, _ = env.reset(seed=seed, options={"goal": goal})
    total, cost, steps, first_success = 0.0, 0.0, 0, None
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        cost += info.get("cost", 0.0)
        steps += 1
        if first_success is None and info["is_success"]:
            first_success = steps
        done = terminated or truncated or (until_success and first_success is not None)
    route = info.get("route_completion")
    return Episode(first_success is not None, total, steps, first_success, cost, route)


def evaluate(
    policy: Policy,
    task: Task,
    episodes: int,
    horizon: int | None = None,
    until_success: bool = False,
    env: gym.Env | None = None,
) -> list[Episode]:
    """Runs `policy` once on each of the task's first `episodes` evaluation goals, in `env`
    (an `evaluation_env` that a run reuses for all its evaluations) or, when None, in one made
    here and closed after. The first episode's reset is seeded: it starts the env as a new
    one, so a reused env plays what a new one plays."""
    if env is not None:
        goals = task.eval_goals(episodes)
        return [
            run_episode(env, policy, goal, until_success, seed=0 if i == 0 else None)
            for i, goal in enumerate(goals)
        ]
    with contextlib.closing(evaluation_env(task, horizon)) as new:
        return evaluate(policy, task, episodes, horizon, until_success, new)


def evaluation_env(task: Task, horizon: int | None = None) -> gym.Env:
    """The env that evaluations run in (seed 0: its goals are given, not drawn)."""
    return task.make_env(seed=0, horizon=horizon)


def success_rate(episodes: list[Episode]) -> float:
    return float(np.mean([e.success for e in episodes]))


def mean_return(episodes: list[Episode]) -> float:
    return float(np.mean([e.episode_return for e in episodes]))


def mean_cost(episodes: list[Episode]) -> float:
    return float(np.mean([e.cost for e in episodes]))
