"""The shared layer of the algorithm plugins.

An algorithm is a registered class with a pydantic `Config` (extra keys are errors) whose
`algo` default is its name. Its class attributes declare what it can do (`uses_human`,
`preloads_datasets`, `diagnostics`); the runner, the suite checks and the report read them.
It is built from its config, the task's spaces and a seed, trains by driving a `Session` (the
run's env, budget, evaluation and logs) and acts deterministically for evaluation:

    algo = ALGORITHMS.get(spec["algo"])(config, observation_space, action_space, seed, device)
    algo.learn(session)
    action = algo.act(obs)

`device` is where a torch learner keeps its networks and computes its updates; the numpy side
(observations, actions, buffers, the random draws that pick batches) stays on the CPU, so a
run draws the same batches and noise on every device.
"""

from abc import ABC, abstractmethod
from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, field_validator

from benchsuite.errors import BadInput

if TYPE_CHECKING:  # training imports the algorithms: for the annotations only
    from benchsuite.budget import Budget
    from benchsuite.control import Transition

CPU = torch.device("cpu")


@runtime_checkable
class TrainingSession(Protocol):
    """What `learn` drives: the run's env inside shared control with its human, its budget,
    evaluation on schedule and its logs (benchsuite.training.Session implements it)."""

    budget: "Budget"  # env_steps, eval_every, human_steps, ... of the run
    env: gym.Env  # the training env as the algorithm sees it (its spaces)
    obs: np.ndarray  # the current observation
    env_steps: int  # env steps taken so far

    @property
    def running(self) -> bool:
        """False once the budget's env steps are spent: `learn` returns then."""

    @property
    def human_steps_left(self) -> int | None:
        """The human's steps left in its budget (None: no cap)."""

    def step(self, action: np.ndarray | None) -> "Transition":
        """One env step with the agent's proposal; None puts the human in full control (a
        demonstration). The human may take over; the transition's info holds the step
        record (proposal, executed_action, takeover, takeover_start, ...)."""

    def end_episode(self) -> None:
        """Ends the current episode early (a demonstration that has done its job)."""

    def log(self, **values: float | None) -> None:
        """A row of the training log (train.csv)."""

    def timing(self, part: str) -> AbstractContextManager[None]:
        """Adds the block's wall time to `part` ("updates") of the run's time breakdown."""


class AlgorithmConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    algo: str
    """The algorithm's name: each config states it once, as this field's default."""

    @field_validator("algo")
    @classmethod
    def _names_this_algorithm(cls, value: str) -> str:
        name = cls.model_fields["algo"].default
        if value != name:
            raise ValueError(f"{cls.__name__} is {name!r}'s config, not {value!r}'s")
        return value

    @property
    def fixed_human_to_agent(self) -> float | None:
        """The human:agent ratio of the learner's data when it is fixed (the report plots
        success per ratio); None: the learner weighs no ratio, or one that moves."""
        return None


class Algorithm(ABC):
    Config: ClassVar[type[AlgorithmConfig]]
    uses_human: ClassVar[bool] = True
    """False for references that never see a human (td3, expert): their runs ignore humans."""
    preloads_datasets: ClassVar[bool] = False
    """True when `preload` takes in a recorded human's dataset (a suite may then give it one)."""
    diagnostics: ClassVar[tuple[str, ...]] = ()
    """Columns of its training log (train.csv) the report plots per run (diagnostics.png)."""

    def __init__(
        self,
        config: AlgorithmConfig,
        observation_space: gym.spaces.Box,
        action_space: gym.spaces.Box,
        seed: int,
        device: torch.device = CPU,
    ):
        self.config = config
        self.observation_space = observation_space
        self.action_space = action_space
        self.seed = seed
        self.device = device

    def bind(self, task) -> None:
        """Called once with the run's task before the first evaluation (the expert needs it)."""

    def preload(self, dataset) -> None:
        """Takes in a recorded human's dataset (benchsuite.datasets.store.Dataset) before
        `learn`; an algorithm that implements it sets `preloads_datasets`."""
        raise BadInput(f"{self.config.algo} cannot learn from a recorded human's dataset")

    @abstractmethod
    def learn(self, session: TrainingSession) -> None:
        """Trains until the session's budget is spent (`session.running` turns False)."""

    @abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic policy's action in the action box."""

    def curve_extras(self) -> dict:
        """Figures added to each point of the run's curve (for example the ratio in force)."""
        return {}

    def policy_state(self) -> dict:
        """What `save` writes: the tensors (state dicts) the deterministic policy needs."""
        return {}

    def load_policy_state(self, state: dict) -> None:
        """Restores what `policy_state` returned."""

    def save(self, path: Path) -> Path:
        """Writes the final policy to `path` with the suffix .pt; returns the file written."""
        file = Path(path).with_suffix(".pt")
        torch.save(_on_cpu(self.policy_state()), file)  # loads on any machine
        return file

    def load(self, path: Path) -> None:
        file = Path(path).with_suffix(".pt")
        self.load_policy_state(torch.load(file, map_location=self.device, weights_only=True))


def _on_cpu(state):
    """A (nested) state dict with its tensors on the CPU."""
    if isinstance(state, dict):
        return {key: _on_cpu(value) for key, value in state.items()}
    return state.cpu() if isinstance(state, torch.Tensor) else state
