"""How well a task's expert (the simulated human's own skill) solves the task alone: the
task's own, or an SB3 PPO file (`checkpoint`), acting with its mean or a draw from its
Gaussian, with the spread of that Gaussian where it has one."""

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from benchsuite.errors import BadInput
from benchsuite.evaluation import evaluate, mean_cost, mean_return, success_rate
from benchsuite.tasks import Task

STD_QUANTILES = (0.1, 0.5, 0.9)


@dataclass(frozen=True)
class ExpertReport:
    task: str
    expert: str  # "the task's" or the checkpoint's path
    action: str  # "mean" or "sample"
    episodes: int
    success_rate: float
    mean_steps_to_success: float | None  # over the successful episodes; None if none succeeded
    max_steps_to_success: int | None
    mean_return: float
    mean_steps: float  # episode length, successful or not
    mean_cost: float | None  # the task's safety cost per episode (None: the task has none)
    route_completion: float | None  # mean at the episodes' ends (None: the task reports none)
    std_quantiles: list[list[float]] | None  # per action dimension, the std's 10/50/90%
    # quantiles over the visited states (None: a scripted expert)
    steps_per_s: float

    def as_dict(self) -> dict:
        return asdict(self)


def measure_expert(
    task: Task,
    episodes: int,
    horizon: int | None = None,
    checkpoint: Path | None = None,
    action: Literal["mean", "sample"] = "mean",
    seed: int = 0,
) -> ExpertReport:
    """The expert alone on the task's first `episodes` evaluation goals; `sample` draws each
    action from its Gaussian (seeded by `seed`), clipped to the box."""
    if action == "sample" and checkpoint is None and not task.gaussian_expert:
        raise BadInput(f"{task.name}'s own expert is scripted: it has no Gaussian to draw from")
    advisor = task.make_advisor(checkpoint)
    rng = np.random.default_rng(seed)
    stds: list[np.ndarray] = []

    def policy(obs: np.ndarray) -> np.ndarray:
        advice = advisor(obs)
        if advice.std is None:
            return advice.action
        stds.append(advice.std)
        return advice.action if action == "mean" else advice.draw(rng)

    start = time.perf_counter()
    results = evaluate(policy, task, episodes, horizon)
    elapsed = time.perf_counter() - start
    solved = [e.steps_to_success for e in results if e.steps_to_success is not None]
    routes = [e.route_completion for e in results if e.route_completion is not None]
    quantiles = np.quantile(np.array(stds), STD_QUANTILES, axis=0).T if stds else None
    return ExpertReport(
        task=task.name,
        expert="the task's" if checkpoint is None else str(checkpoint),
        action=action,
        episodes=episodes,
        success_rate=success_rate(results),
        mean_steps_to_success=float(np.mean(solved)) if solved else None,
        max_steps_to_success=max(solved) if solved else None,
        mean_return=mean_return(results),
        mean_steps=float(np.mean([e.length for e in results])),
        mean_cost=mean_cost(results) if task.has_cost else None,
        route_completion=float(np.mean(routes)) if routes else None,
        std_quantiles=quantiles.tolist() if quantiles is not None else None,
        steps_per_s=sum(e.length for e in results) / elapsed,
    )
