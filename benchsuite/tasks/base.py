"""The interface every task plugin implements (Meta-World's 50 tasks are built in, MetaDrive's
safe driving with the `metadrive` extra).

Contract of the envs a task makes:
- `reset(seed=s)` reseeds the env's own goal sampler and starts as a new env made with seed
  `s` would (a run reuses one evaluation env on that promise); `reset(options={"goal": g})`
  starts an episode on goal `g`, one of `eval_goals(n)`;
- every step's `info` has `success` (this step) and `is_success` (True once the episode has
  succeeded at any step so far, the episode's success as the benchmark counts it);
- a task with a safety cost (`has_cost`) puts each step's cost in `info["cost"]`; the benchmark
  sums it per episode and reports it beside the human-intention violations.
"""

from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from benchsuite.errors import BadInput
from benchsuite.tasks.advice import Advice, Advisor, Expert
from benchsuite.tasks.checkpoint import read_policy


class Task(ABC):
    name: str
    family: str
    default_horizon: int
    rules: tuple[str, ...] = ("gap_linf", "gap_l2")
    """The intention rules that can judge this task's actions (humans/rules.py)."""
    default_rule: str = "gap_linf"
    """The rule of a simulated human that names none."""
    has_cost: bool = False
    gaussian_expert: bool = False
    """Whether the task's own expert is a Gaussian policy (its advice has a std)."""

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

    def make_render_env(self, seed: int, horizon: int | None, size: tuple[int, int]) -> gym.Env:
        """An env as `make_env` makes it whose `render()` returns an RGB frame of `size`
        (width, height), rendered offscreen (benchsuite.video). A task that cannot render
        says so."""
        raise BadInput(f"task {self.name} ({self.family}) cannot render frames for a video")

    def make_advisor(self, checkpoint: Path | None = None) -> Advisor:
        """The expert as the simulated human consults it: the task's own (a Gaussian expert
        overrides this), or the Gaussian policy of an SB3 PPO file (tasks/checkpoint.py)."""
        if checkpoint is not None:
            policy = read_policy(Path(checkpoint))
            view = self.observation_view(policy.inputs, checkpoint)
            return lambda obs: policy.advise(view(obs))
        expert = self.make_expert()
        return lambda obs: Advice(expert(obs))

    def observation_view(self, size: int, checkpoint: Path) -> Callable[[np.ndarray], np.ndarray]:
        """The `size` values of an observation that an expert trained on `size` inputs reads
        (a task whose envs had other observation layouts maps them here)."""
        observed = self.make_env(0).observation_space.shape
        if observed != (size,):
            raise BadInput(
                f"expert checkpoint {checkpoint} reads {size} observation values; "
                f"{self.name} observes {observed}"
            )
        return lambda obs: obs

    def require_own_expert(self) -> None:
        """Bad input when the task's own expert cannot advise on its observations."""

    def unavailable(self) -> str | None:
        """Why the task cannot run here (a missing optional dependency), or None."""
        return None

    def describe(self) -> str:
        return f"{self.family} task, horizon {self.default_horizon}"
