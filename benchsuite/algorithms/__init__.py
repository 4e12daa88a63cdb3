"""Built-in algorithm plugins (`ALGORITHMS` registry): each module registers its classes.

An algorithm entry of a suite is a mapping whose `algo` names the registered class; the
class's `Config` (a pydantic model, extra keys are errors) validates the rest.
"""

import torch

from benchsuite.algorithms import imitation, pvp, references
from benchsuite.algorithms.base import CPU, Algorithm, AlgorithmConfig, TrainingSession
from benchsuite.errors import BadInput
from benchsuite.located import validate
from benchsuite.registry import ALGORITHMS


def algorithm_class(spec: dict, where: str = "algorithm") -> type[Algorithm]:
    if "algo" not in spec:
        raise BadInput(f"{where}: missing key 'algo' (the registered algorithm's name)")
    return ALGORITHMS.get(spec["algo"])


def validate_algorithm(spec: dict, where: str = "algorithm") -> AlgorithmConfig:
    """The validated config of `spec` ({"algo": "pvp_reweight", "ratio": {...}, ...})."""
    return validate(algorithm_class(spec, where).Config, spec, where)


def make_algorithm(
    spec: dict,
    observation_space,
    action_space,
    seed: int,
    where: str = "algorithm",
    device: torch.device = CPU,
):
    config = validate_algorithm(spec, where)
    return algorithm_class(spec, where)(config, observation_space, action_space, seed, device)


__all__ = [
    "Algorithm",
    "AlgorithmConfig",
    "TrainingSession",
    "imitation",
    "make_algorithm",
    "pvp",
    "references",
    "validate_algorithm",
]
