"""Human models (`HUMANS` registry): the simulated human is built in, the recorded human
(`model: dataset`) lives with its data in benchsuite.datasets.human, others come as plugins.

A human entry of a suite is a mapping whose `model` names the registered class; the class's
`Config` (a pydantic model, extra keys are errors) validates the rest.
"""

from benchsuite.humans.base import Human, HumanStep
from benchsuite.humans.simulated import SimulatedHuman, SimulatedHumanConfig
from benchsuite.located import validate
from benchsuite.registry import HUMANS
from benchsuite.tasks import Task


def human_class(spec: dict) -> type[Human]:
    """The registered class of the human `spec` describes (`model`, simulated by default)."""
    return HUMANS.get(spec.get("model", "simulated"))


def make_human(spec: dict, task: Task, seed: int, where: str = "human") -> Human:
    """Builds the human `spec` describes (`{"model": "simulated", "epsilon": 0.1, ...}`)."""
    cls = human_class(spec)
    return cls(validate(cls.Config, spec, where), task, seed)


__all__ = [
    "Human",
    "HumanStep",
    "SimulatedHuman",
    "SimulatedHumanConfig",
    "human_class",
    "make_human",
]
