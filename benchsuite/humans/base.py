"""The interface of the human plugins: what SharedControl, training, planning and the suite
checks ask of a human in the loop.

A human is a registered `Human` subclass with a pydantic `Config` (extra keys are errors),
built once per run as `cls(config, task, seed)`. In the loop, each step, SharedControl calls
`step(obs, proposal)` and executes the human's action when it takes over (`proposal` None is
a demonstration: the human in full control); once the human's budget of steps is spent it
only asks `violates(obs, proposal)`, for the record. `reset()` starts each episode. A human
may also bring a recorded dataset that the algorithm takes in before learning (`dataset`),
and may only judge, never stepping in (`acts_online` False).
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np
from pydantic import BaseModel


@dataclass(frozen=True)
class HumanStep:
    """What the human did at one step (SharedControl turns it into the step record)."""

    takeover: bool  # the human's action is executed this step
    decision: bool  # the human was free to choose this step (not held by a takeover or a delay)
    step_in: bool  # a decision to step in: the takeover starts now, or after the delay
    action: np.ndarray | None  # the issued action when in control
    agent_violation: bool  # C(s, proposal)
    action_violation: bool  # C(s, issued action); False when not in control


ConfigT = TypeVar("ConfigT", bound=BaseModel)


class Human(ABC, Generic[ConfigT]):
    """A human of config type `ConfigT` (its `Config`)."""

    Config: ClassVar[type[BaseModel]]
    config: ConfigT

    dataset: Any = None
    """A dataset of human interventions (benchsuite.datasets.store.Dataset) that training
    preloads into the algorithm before `learn`, or None."""

    @property
    def acts_online(self) -> bool:
        """False for a human that only judges the proposals and never steps in during
        training (a recorded human without an online one): training gives it no budget."""
        return True

    @abstractmethod
    def __init__(self, config: ConfigT, task, seed: int):
        """One run's human on `task`, its random draws from `seed`."""

    @classmethod
    def resolve(cls, config: ConfigT, task: str) -> ConfigT:
        """The config with what its runs depend on beyond the suite's words written in (a
        simulated human's rule on `task`, a dataset's content hash): planning hashes it."""
        return config

    @classmethod
    def dataset_name(cls, spec: dict) -> str | None:
        """The name of the dataset a suite's `spec` of this human reads (collected before the
        runs when missing), or None."""
        return None

    @classmethod
    def simulated_specs(cls, spec: dict) -> list[tuple[tuple[str, ...], dict]]:
        """The simulated humans inside a suite's `spec` of this human, each with where it sits
        in the spec (() for the spec itself): the suite checks their rules on its tasks."""
        return []

    @abstractmethod
    def reset(self) -> None:
        """A new episode starts."""

    @abstractmethod
    def violates(self, obs: np.ndarray, action: np.ndarray) -> bool:
        """C(s, a): whether `action` violates the human's intention in `obs`."""

    @abstractmethod
    def step(self, obs: np.ndarray, proposal: np.ndarray | None) -> HumanStep:
        """Judges the agent's `proposal` and decides whether to take over this step; with
        `proposal` None the human is in full control and acts."""
