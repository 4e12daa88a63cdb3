"""How well each task's scripted expert (the simulated human's own skill) solves the task."""

import time
from dataclasses import asdict, dataclass

import numpy as np

from benchsuite.evaluation import evaluate, mean_return, success_rate
from benchsuite.tasks import Task


@dataclass(frozen=True)
class ExpertReport:
    task: str
    episodes: int
    success_rate: float
    mean_steps_to_success: float | None  # over the successful episodes; None if none succeeded
    max_steps_to_success: int | None
    mean_return: float
    steps_per_s: float

    def as_dict(self) -> dict:
        return asdict(self)


def measure_expert(task: Task, episodes: int, horizon: int | None = None) -> ExpertReport:
    start = time.perf_counter()
    results = evaluate(task.make_expert(), task, episodes, horizon)
    elapsed = time.perf_counter() - start
    solved = [e.steps_to_success for e in results if e.steps_to_success is not None]
    return ExpertReport(
        task=task.name,
        episodes=episodes,
        success_rate=success_rate(results),
        mean_steps_to_success=float(np.mean(solved)) if solved else None,
        max_steps_to_success=max(solved) if solved else None,
        mean_return=mean_return(results),
        steps_per_s=sum(e.length for e in results) / elapsed,
    )
