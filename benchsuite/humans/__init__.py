"""Human models (`HUMANS` registry): the simulated human is built in, others come as plugins.

A human entry of a suite is a mapping whose `model` names the registered class; the class's
`Config` (a pydantic model, extra keys are errors) validates the rest.
"""

from pydantic import ValidationError

from benchsuite.errors import from_validation_error
from benchsuite.humans import recorded
from benchsuite.humans.simulated import HumanStep, SimulatedHuman, SimulatedHumanConfig
from benchsuite.registry import HUMANS
from benchsuite.tasks import Task


def make_human(spec: dict, task: Task, seed: int, where: str = "human"):
    """Builds the human `spec` describes (`{"model": "simulated", "epsilon": 0.1, ...}`)."""
    cls = HUMANS.get(spec.get("model", "simulated"))
    try:
        config = cls.Config.model_validate(spec)
    except ValidationError as error:
        raise from_validation_error(error, where) from None
    return cls(config, task, seed)


__all__ = ["HumanStep", "SimulatedHuman", "SimulatedHumanConfig", "make_human", "recorded"]
