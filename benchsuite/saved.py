"""A finished run's saved policy, loaded and evaluated again (`benchsuite evaluate`):

    algorithm, task, spec = load_policy(Path("results/bench/RUN_ID"))  # spec: a RunSpec
    episodes, seconds = evaluate_saved(Path("results/bench/RUN_ID"))  # as its last evaluation
    goals = saved_goals(task, spec, 3, "train")
    curve = read_curve(Path("results/bench/RUN_ID"))  # benchsuite.files: its columns

`evaluate_saved` plays the run's fixed evaluation goals with its budget's horizon and
`eval_until_success`, in a new evaluation env, so its success is the run's final success;
with goals="train" it plays the first goals the run's training env drew instead (the same
generator, seeded by the run's seed): the goals it learned on, against the held-out ones.
`evaluation_record` is what `benchsuite evaluate --json` prints of it.
"""

import contextlib
import dataclasses
import time
from pathlib import Path
from typing import Literal

import numpy as np
import torch
import yaml

from benchsuite.algorithms import make_algorithm
from benchsuite.algorithms.base import CPU, Algorithm
from benchsuite.budget import Budget
from benchsuite.errors import BadInput
from benchsuite.evaluation import (
    Episode,
    evaluate,
    evaluation_env,
    mean_return,
    run_episode,
    success_rate,
)
from benchsuite.records import RunSpec
from benchsuite.registry import TASKS
from benchsuite.tasks import Task

POLICY_FILES = ("model.pt", "model.zip")


def read_spec(run_dir: Path) -> RunSpec:
    """The run's spec.yaml (its task, algorithm, human, budget and seed)."""
    spec_file = run_dir / "spec.yaml"
    if not spec_file.is_file():
        raise BadInput(f"{run_dir}: not a run folder (it has no spec.yaml)")
    return RunSpec.from_record(yaml.safe_load(spec_file.read_text()))


def load_policy(run_dir: Path, device: torch.device = CPU) -> tuple[Algorithm, Task, RunSpec]:
    """(the run's algorithm with its final policy loaded, its task, its spec)."""
    spec = read_spec(run_dir)
    if not any((run_dir / name).is_file() for name in POLICY_FILES):
        raise BadInput(
            f"{run_dir}: no saved policy ({' or '.join(POLICY_FILES)}): the run has not "
            "finished, or its folder was copied without model files (as baselines/ are)"
        )
    task = TASKS.get(spec.task)
    env = evaluation_env(task, spec.budget.horizon)
    spaces = env.observation_space, env.action_space
    env.close()
    algorithm = make_algorithm(spec.algorithm_config, *spaces, spec.seed, device=device)
    algorithm.load(run_dir / "model")
    algorithm.bind(task)
    return algorithm, task, spec


Goals = Literal["fixed", "train"]


def saved_goals(task: Task, spec: RunSpec, count: int, goals: Goals) -> list:
    """The first `count` goals to play a saved policy on: the task's fixed evaluation goals,
    or with goals="train" the first a training env seeded like the run's draws."""
    if goals == "fixed":
        return task.eval_goals(count)
    drawn: list[np.ndarray] = []
    with contextlib.closing(task.make_env(spec.seed, spec.budget.horizon)) as env:
        for _ in range(count):
            env.reset()
            drawn.append(env.unwrapped.goal)  # type: ignore[attr-defined]
    return drawn


def plays_until_success(budget: Budget, until_success: bool | None) -> bool:
    """Whether a saved policy's episodes end at their first success: as asked, or as the
    run's evaluation did."""
    return budget.eval_until_success if until_success is None else until_success


def evaluate_saved(
    run_dir: Path,
    episodes: int | None = None,
    until_success: bool | None = None,
    goals: Goals = "fixed",
) -> tuple[list[Episode], float]:
    """(episodes, the seconds they took to play): the saved policy on the run's first
    `episodes` fixed goals (default: as many as the run's final evaluation), or with
    goals="train" on the first goals of a training env seeded like the run's; each episode to
    the horizon or, with `until_success` (default: the run's eval_until_success), to its first
    success. One torch thread, as a run's."""
    torch.set_num_threads(1)
    algorithm, task, spec = load_policy(run_dir)
    budget = spec.budget
    until_success = plays_until_success(budget, until_success)
    count = episodes or budget.final_episodes
    horizon = budget.horizon
    env = evaluation_env(task, horizon) if goals == "fixed" else task.make_env(spec.seed, horizon)
    with contextlib.closing(env):
        start = time.perf_counter()
        if goals == "fixed":
            played = evaluate(algorithm.act, task, count, until_success=until_success, env=env)
        else:  # each reset draws the training generator's next goal
            played = [run_episode(env, algorithm.act, None, until_success) for _ in range(count)]
        return played, time.perf_counter() - start


def kept_evaluation_file(run_dir: Path, episodes: int) -> Path:
    """Where a run keeps an evaluation of its first `episodes` fixed goals."""
    return run_dir / f"evaluate-{episodes}.json"


def evaluation_record(
    run_dir: Path,
    episodes: list[Episode],
    seconds: float,
    goals: Goals,
    until_success: bool,
    run_final_success: float | None,
) -> dict:
    """What `benchsuite evaluate --json` prints (and RUN/evaluate-N.json holds): the saved
    policy's success, return and steps on the goals played, each episode's, and the run's own
    final success beside them (None for a run without a summary)."""
    return {
        "run": str(run_dir),
        "episodes": len(episodes),
        "success": success_rate(episodes),
        "return": mean_return(episodes),
        "steps": sum(episode.length for episode in episodes),
        "seconds": seconds,
        "goals": goals,
        "until_success": until_success,
        "run_final_success": run_final_success,
        "per_episode": [dataclasses.asdict(episode) for episode in episodes],
    }
