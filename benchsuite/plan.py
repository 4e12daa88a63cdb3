"""Planning: a suite becomes RunSpecs, each with an id from the hash of its resolved spec.

A run's hash covers only what affects its result: the task, the seed, the budget, the
algorithm's full config (defaults filled in), the human's full config (None for algorithms
that use no human, which therefore run once per task and seed; a recorded human's includes
its dataset's content hash, so the datasets must exist to plan) and the package version.
Display names (the suite's labels for algorithms and humans) are not hashed.
"""

import hashlib
import json
from dataclasses import dataclass

from pydantic import BaseModel

from benchsuite import __version__
from benchsuite.algorithms import algorithm_class, validate_algorithm
from benchsuite.algorithms.base import AlgorithmConfig
from benchsuite.budget import Budget
from benchsuite.config import Suite
from benchsuite.humans import human_class


@dataclass(frozen=True)
class RunSpec:
    suite: str
    task: str
    algorithm: str  # the suite's name for the algorithm configuration
    algorithm_config: dict
    human: str | None  # the suite's name for the human; None when the algorithm uses none
    human_config: dict | None
    seed: int
    budget: dict

    def resolved(self) -> dict:
        """What the run's result depends on (hashed) plus its labels."""
        return {
            "task": self.task,
            "seed": self.seed,
            "budget": self.budget,
            "algorithm": self.algorithm_config,
            "human": self.human_config,
            "benchsuite": __version__,
        }

    @property
    def digest(self) -> str:
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def run_id(self) -> str:
        human = self.human or "no-human"
        return f"{self.task}.{self.algorithm}.{human}.s{self.seed}-{self.digest[:10]}"

    def as_dict(self) -> dict:
        return {
            "suite": self.suite,
            "run_id": self.run_id,
            "algorithm_name": self.algorithm,
            "human_name": self.human,
            **self.resolved(),
        }


def _full_human(spec: dict, task: str) -> dict:
    """The human's full config on `task`, with what its runs depend on beyond the suite's
    words (a recorded human adds its dataset's content hash: `resolve`)."""
    cls = human_class(spec)
    return cls.resolve(cls.Config.model_validate(spec), task).model_dump(mode="json")


def plan(suite: Suite) -> list[RunSpec]:
    budget = suite.budget
    runs = []
    for task in suite.tasks:
        for name, spec in suite.algorithms.items():
            config = validate_algorithm(spec, f"algorithms.{name}").model_dump(mode="json")
            uses_human = algorithm_class(spec).uses_human
            humans = (
                [(human, _full_human(h, task)) for human, h in suite.humans.items()]
                if uses_human
                else [(None, None)]
            )
            recorded = budget.for_algorithm(uses_human).recorded()
            for human, human_config in humans:
                for seed in suite.seed_list:
                    runs.append(
                        RunSpec(suite.name, task, name, config, human, human_config, seed, recorded)
                    )
    return runs


def run_configs(spec: dict) -> tuple[AlgorithmConfig, BaseModel | None, Budget]:
    """The validated algorithm, human and budget configs of a planned run's spec (`as_dict`).
    `plan` validated them; this is their one re-validation, where the spec arrives in a worker
    process (or a Ray task) as plain data (and spec.yaml records it)."""
    human = spec["human"]
    return (
        validate_algorithm(spec["algorithm"]),
        None if human is None else human_class(human).Config.model_validate(human),
        Budget(**spec["budget"]),
    )
