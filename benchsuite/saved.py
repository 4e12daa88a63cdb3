"""A finished run's saved policy, loaded and evaluated again (`benchsuite evaluate`):

    algorithm, task, budget = load_policy(Path("results/bench/RUN_ID"))
    episodes, seconds = evaluate_saved(Path("results/bench/RUN_ID"))  # as its last evaluation

`evaluate_saved` plays the run's fixed evaluation goals with its budget's horizon and
`eval_until_success`, in a new evaluation env, so its success is the run's final success.
"""

import contextlib
import time
from pathlib import Path

import torch
import yaml

from benchsuite.algorithms import make_algorithm
from benchsuite.algorithms.base import CPU, Algorithm
from benchsuite.errors import BadInput
from benchsuite.evaluation import Episode, evaluate, evaluation_env
from benchsuite.registry import TASKS
from benchsuite.tasks import Task

POLICY_FILES = ("model.pt", "model.zip")


def load_policy(run_dir: Path, device: torch.device = CPU) -> tuple[Algorithm, Task, dict]:
    """(the run's algorithm with its final policy loaded, its task, its budget as recorded)."""
    spec_file = run_dir / "spec.yaml"
    if not spec_file.is_file():
        raise BadInput(f"{run_dir}: not a run folder (it has no spec.yaml)")
    if not any((run_dir / name).is_file() for name in POLICY_FILES):
        raise BadInput(
            f"{run_dir}: no saved policy ({' or '.join(POLICY_FILES)}): the run has not "
            "finished, or its folder was copied without model files (as baselines/ are)"
        )
    spec = yaml.safe_load(spec_file.read_text())
    task = TASKS.get(spec["task"])
    env = evaluation_env(task, spec["budget"].get("horizon"))
    spaces = env.observation_space, env.action_space
    env.close()
    algorithm = make_algorithm(spec["algorithm"], *spaces, spec["seed"], device=device)
    algorithm.load(run_dir / "model")
    algorithm.bind(task)
    return algorithm, task, spec["budget"]


def evaluate_saved(
    run_dir: Path, episodes: int | None = None, until_success: bool | None = None
) -> tuple[list[Episode], float]:
    """(episodes, the seconds they took to play): the saved policy on the run's first
    `episodes` fixed goals (default: the run's eval_episodes), each episode to the horizon
    or, with `until_success` (default: the run's eval_until_success), to its first success.
    One torch thread, as a run's."""
    torch.set_num_threads(1)
    algorithm, task, budget = load_policy(run_dir)
    if until_success is None:
        until_success = budget.get("eval_until_success", False)
    with contextlib.closing(evaluation_env(task, budget.get("horizon"))) as env:
        start = time.perf_counter()
        played = evaluate(
            algorithm.act,
            task,
            episodes or budget["eval_episodes"],
            until_success=until_success,
            env=env,
        )
        return played, time.perf_counter() - start
