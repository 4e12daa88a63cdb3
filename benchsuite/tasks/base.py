"""The interface every task plugin implements (Meta-World's 50 tasks are the built-in ones).

Contract of the envs a task makes:
- `reset(seed=s)` reseeds the env's own goal sampler; `reset(options={"goal": g})` starts an
  episode on goal `g`, one of `eval_goals(n)`.
- every step's `info` has `success` (this step) and `is_success` (True once the episode has
  succeeded at any step so far, the episode's success as the benchmark counts it).
"""

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

Expert = Callable[[np.ndarray], np.ndarray]
"""A scripted policy: observation in, an action inside the action box out."""


class Task(ABC):
    name: str
    family: str
    default_horizon: int

    @abstractmethod
    def make_env(self, seed: int, horizon: int | None = None) -> gym.Env:
        """A training env whose goals are drawn from a generator seeded by `seed`."""

    @abstractmethod
    def eval_goals(self, n: int) -> list[Any]:
        """`n` distinct evaluation goals, the same in every run and process for this task;
        the first k of `eval_goals(n)` are `eval_goals(k)`."""

    @abstractmethod
    def make_expert(self) -> Expert:
        """The task's scripted expert, its actions clipped to the action box."""

    def describe(self) -> str:
        return f"{self.family} task, horizon {self.default_horizon}"
