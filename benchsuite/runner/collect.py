"""Collection: one training run of an algorithm (PVP by default, as in the source paper) with
a simulated human, every transition of it kept as a dataset of human interventions.

A suite's `datasets:` section names recipes; `benchsuite run` collects the datasets its
recorded humans need and that are missing, before it plans (a run's hash covers its dataset's
content hash). A recipe collected twice on one machine gives the same content hash.
"""

import time
from pathlib import Path

from benchsuite import __version__
from benchsuite.algorithms import algorithm_class, validate_algorithm
from benchsuite.budget import Budget
from benchsuite.datasets.recipe import DatasetRecipe
from benchsuite.datasets.store import (
    Dataset,
    dataset_dir,
    dataset_id,
    read_dataset,
    read_metadata,
    write_dataset,
)
from benchsuite.errors import BadInput
from benchsuite.files import CLAIM_POLL_S, Claim
from benchsuite.humans import human_class
from benchsuite.humans.simulated import SimulatedHuman
from benchsuite.provenance import package_versions
from benchsuite.registry import TASKS
from benchsuite.tasks import env_spec
from benchsuite.training import train


def collect(
    task_name: str,
    name: str,
    recipe: DatasetRecipe,
    budget: Budget,
    root: Path,
    force: bool = False,
    on_progress=None,
    exist_ok: bool = False,
) -> Dataset:
    """Runs the recipe on the task and writes the dataset TASK/NAME under `root`. While
    another process collects the same dataset (a claim file), this one waits for it; a
    dataset that exists then is an error, or, with `exist_ok`, returned as it is."""
    identifier = dataset_id(task_name, name)
    made = made_by(recipe, budget, task_name)  # bad input is reported before anything else
    claim = Claim(root / ".claims" / identifier)
    while not claim.acquire():
        time.sleep(CLAIM_POLL_S)
    try:
        if dataset_dir(identifier, root).exists() and not force:
            if exist_ok:
                return read_dataset(identifier, root)
            raise BadInput(f"dataset {identifier} already exists in {root} (--force replaces it)")
        return _collect(task_name, name, made, root, force, on_progress)
    finally:
        claim.release()


def made_by(recipe: DatasetRecipe, budget: Budget, task: str) -> dict:
    """What a dataset records of how it was made: the collecting algorithm's and human's full
    configs (the human's rule on `task` written in), the seed and the budget (a suite's recipe
    must match an existing dataset's)."""
    algorithm = validate_algorithm(recipe.algorithm, "algorithm").model_dump(mode="json")
    if not algorithm_class(algorithm).uses_human:
        raise BadInput(f"algorithm {algorithm['algo']} uses no human: nothing to collect")
    if recipe.env_steps is not None:
        budget = budget.model_copy(update={"env_steps": recipe.env_steps})
    budget = budget.for_algorithm(uses_human=True)
    return {
        "algorithm": algorithm,
        "human": SimulatedHuman.resolve(recipe.human, task).model_dump(mode="json"),
        "seed": recipe.seed,
        "budget": budget.recorded(),
    }


def _collect(task_name: str, name: str, made: dict, root, force, on_progress) -> Dataset:
    identifier = dataset_id(task_name, name)
    budget = Budget(**made["budget"])
    human = made["human"]
    task = TASKS.get(task_name)
    _, result = train(
        task,
        made["algorithm"],
        human,
        budget,
        made["seed"],
        on_progress=on_progress,
        record_episodes=True,
    )
    metadata = {
        "description": (
            f"{made['algorithm']['algo']} with a simulated human (epsilon {human['epsilon']}, "
            f"kappa {human['kappa']}) on {task_name}, seed {made['seed']}, "
            f"{budget.env_steps} steps"
        ),
        "task": task_name,
        "name": name,
        **made,
        "compliance": result.compliance,
        "curve": [point.row() for point in result.curve],
        "wall_s": result.wall_s,
        "packages": package_versions(),
        "benchsuite": __version__,
    }
    return write_dataset(
        identifier, result.recorded, env_spec(task, budget.horizon), metadata, root, force
    )


def needed(suite) -> list[tuple[str, str]]:
    """(task, dataset name) of every dataset the suite's recorded humans read."""
    read = (human_class(spec).dataset_name(spec) for spec in suite.humans.values())
    names = sorted({name for name in read if name is not None})
    return [(task, name) for task in suite.tasks for name in names]


def missing(suite, root: Path) -> list[tuple[str, str]]:
    """The needed datasets not in `root`. An error for one that no recipe of the suite makes,
    and for an existing one that the suite's recipe would not make (another recipe under the
    same name and version)."""
    absent = []
    budget = suite.budget
    for task, name in needed(suite):
        identifier = dataset_id(task, name)
        if not dataset_dir(identifier, root).exists():
            absent.append((task, name))
        elif name in suite.datasets:
            recorded = read_metadata(identifier, root)
            expected = made_by(suite.datasets[name], budget, task)
            differ = [key for key, value in expected.items() if recorded.get(key) != value]
            if differ:
                raise BadInput(
                    f"dataset {identifier} in {root} was made by another recipe than the "
                    f"suite's datasets.{name} (they differ in {', '.join(differ)}); give the "
                    "recipe a new version (-vN) or remove the old dataset"
                )
    unmade = sorted({name for _, name in absent if name not in suite.datasets})
    if unmade:
        raise BadInput(
            f"suite {suite.name}: no dataset {', '.join(unmade)} in {root} and no recipe for it "
            "in the suite's `datasets:` section; collect it with `benchsuite collect` or add "
            "a recipe"
        )
    return absent


def collect_missing(
    suite, root: Path, absent: list[tuple[str, str]], workers: int, on_done=None
) -> list[str]:
    """Collects the `absent` datasets of a suite (`missing`) on `workers` processes; returns
    the errors (empty when every one was written). `on_done(identifier, error)` as each ends."""
    from concurrent.futures import as_completed

    from benchsuite.provenance import worker_pool

    budget = suite.budget
    errors = []
    with worker_pool(min(workers, len(absent))) as pool:
        futures = {
            pool.submit(collect, task, name, suite.datasets[name], budget, root, exist_ok=True): (
                task,
                name,
            )
            for task, name in absent
        }
        for future in as_completed(futures):
            identifier = dataset_id(*futures[future])
            try:
                future.result()
                error = None
            except Exception as failure:
                error = f"{identifier}: {type(failure).__name__}: {failure}"
                errors.append(error)
            if on_done:
                on_done(identifier, error)
    return errors
