"""Planning: a suite becomes RunSpecs, each with an id from the hash of its resolved spec.

A run's hash covers only what affects its result: the task, the seed, the budget, the
algorithm's full config (defaults filled in), the human's full config (None for algorithms
that use no human, which therefore run once per task and seed; a recorded human's includes
its dataset's content hash, so the datasets must exist to plan) and the package version.
Display names (the suite's labels for algorithms and humans) are not hashed.
"""

from pydantic import BaseModel

from benchsuite.algorithms import algorithm_class, validate_algorithm
from benchsuite.algorithms.base import AlgorithmConfig
from benchsuite.config import Suite
from benchsuite.humans import human_class
from benchsuite.records import RunSpec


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
            decided = budget.for_algorithm(uses_human)
            for human, human_config in humans:
                for seed in suite.seed_list:
                    runs.append(
                        RunSpec(suite.name, task, name, config, human, human_config, seed, decided)
                    )
    return runs


def run_configs(spec: RunSpec) -> tuple[AlgorithmConfig, BaseModel | None]:
    """The validated algorithm and human configs of a planned run. `plan` validated them;
    this is their one re-validation, where the spec arrives in a worker process (or a Ray
    task) with its configs as plain data (and spec.yaml records them)."""
    human = spec.human_config
    return (
        validate_algorithm(spec.algorithm_config),
        None if human is None else human_class(human).Config.model_validate(human),
    )
