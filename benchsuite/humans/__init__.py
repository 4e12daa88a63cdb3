"""Human models (`HUMANS` registry): the simulated human is built in, the recorded human
(`model: dataset`) lives with its data in benchsuite.datasets.human, others come as plugins.

A human entry of a suite is a mapping whose `model` names the registered class; the class's
`Config` (a pydantic model, extra keys are errors) validates the rest.
"""

from pydantic import ValidationError

from benchsuite.errors import from_validation_error
from benchsuite.humans.base import Human, HumanStep
from benchsuite.humans.simulated import SimulatedHuman, SimulatedHumanConfig
from benchsuite.registry import HUMANS
from benchsuite.tasks import Task


def human_class(spec: dict) -> type[Human]:
    """The registered class of the human `spec` describes (`model`, simulated by default)."""
    return HUMANS.get(spec.get("model", "simulated"))


def make_human(spec: dict, task: Task, seed: int, where: str = "human") -> Human:
    """Builds the human `spec` describes (`{"model": "simulated", "epsilon": 0.1, ...}`)."""
    cls = human_class(spec)
    try:
        config = cls.Config.model_validate(spec)
    except ValidationError as error:
        raise from_validation_error(error, where) from None
    return cls(config, task, seed)


__all__ = [
    "Human",
    "HumanStep",
    "SimulatedHuman",
    "SimulatedHumanConfig",
    "human_class",
    "make_human",
]
