"""One training run: the task's env (inside SharedControl when the algorithm uses a human),
the budget, periodic evaluation of the agent alone on the fixed goals, and the run's logs.

Algorithms drive the session; the session never calls into the algorithm except its policy
(for evaluation) and `curve_extras` (figures for the curve):

    if human is not None and human.dataset is not None:
        algorithm.preload(human.dataset)
    session = Session(task, human, budget, seed, algorithm, on_progress=..., on_evaluation=...)
    algorithm.learn(session)        # loops `while session.running: session.step(action)`
    result = session.result()
    session.close()
"""

import math
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
import torch
from pydantic import BaseModel

from benchsuite.algorithms import algorithm_class, validate_algorithm
from benchsuite.algorithms.base import CPU, Algorithm, AlgorithmConfig
from benchsuite.budget import Budget
from benchsuite.control import SharedControl, Transition
from benchsuite.errors import BadInput
from benchsuite.evaluation import (
    Episode,
    evaluate,
    evaluation_env,
    mean_cost,
    mean_return,
    success_rate,
)
from benchsuite.humans import Human, human_class, make_human
from benchsuite.recording import EpisodeRecorder
from benchsuite.records import CurvePoint
from benchsuite.tasks import Task


class TrainingDiverged(RuntimeError):
    """A loss became NaN or infinite: the run is saved as failed, the suite goes on."""


TIME_PARTS = ("updates", "env", "human", "evaluation", "other")
"""The parts of a run's wall time (`RunResult.time_s`): the algorithm's gradient updates and
refits (what it times with `session.timing("updates")`, the batches it assembles and the loss
figures it logs there included), env steps and resets, the human's decision at each step
(its expert and its rule, inside SharedControl), evaluation, and the rest (action selection,
buffers, the session's own work)."""

TIMED_PARTS = ("updates", "env", "evaluation")
"""The parts a session times itself; SharedControl times the human inside "env"."""


class Stopwatch:
    """A run's wall time by TIME_PARTS: blocks timed into TIMED_PARTS, the human's seconds
    moved out of "env", and "other" the rest of the wall time."""

    def __init__(self):
        self.started = time.perf_counter()
        self.seconds = dict.fromkeys(TIMED_PARTS, 0.0)

    @contextmanager
    def timing(self, part: str):
        """Adds the wall time of the block to `part`, one of TIMED_PARTS."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[part] += time.perf_counter() - start

    def wall(self) -> float:
        return time.perf_counter() - self.started

    def parts(self, human_s: float, wall: float | None = None) -> dict[str, float]:
        """The seconds of each of TIME_PARTS so far, `other` only when given the `wall`
        seconds of the run so far; `human_s` is taken out of the env steps that hold it."""
        measured = {**self.seconds, "env": self.seconds["env"] - human_s, "human": human_s}
        parts = {part: measured[part] for part in TIME_PARTS if part in measured}
        return parts if wall is None else {**parts, "other": wall - sum(parts.values())}


@dataclass
class RunResult:
    curve: list[CurvePoint]
    train_log: list[dict]
    compliance: dict | None  # figures of the whole run (None without a human)
    env_steps: int
    wall_s: float
    train_s: float  # wall time less evaluation
    time_s: dict[str, float] = field(default_factory=dict)  # wall_s by TIME_PARTS
    episodes: list[dict] = field(default_factory=list)
    dataset_human_steps: int = 0  # human steps of a recorded human's dataset, not in compliance
    train_cost: float | None = None  # the task's safety cost over all training steps
    recorded: list | None = None  # Minari episode buffers of the run (`record_episodes=True`)
    final_evaluation: list[Episode] = field(default_factory=list)  # its episodes, per goal
    final_evaluation_s: float = 0.0  # the seconds they took to play


class EndOnSuccess(gym.Wrapper):
    """Ends a training episode at its first success (terminated), as Meta-World's own
    `terminate_on_success` does: more episodes, so more goals, per env step. Evaluation
    always runs the full horizon."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated or bool(info["is_success"]), truncated, info


def training_env(
    task: Task, budget: Budget, seed: int, human: Human | None, record_episodes: bool
) -> tuple[gym.Env, SharedControl | None, EpisodeRecorder | None]:
    """The run's env stack, (outermost env, its SharedControl, its recorder): the task's env,
    ending episodes at success if the budget says so, inside SharedControl with a human, and
    recorded step by step with `record_episodes`. A recorded human replays its dataset
    (preloaded by `train`); online it steps in only when it continues as a simulated human,
    else it only judges (a human budget of 0)."""
    env = task.make_env(seed, budget.horizon)
    if budget.end_on_success:
        env = EndOnSuccess(env)
    control = None
    if human is not None:
        env = control = SharedControl(env, human, budget.human_steps if human.acts_online else 0)
    if record_episodes and control is None:
        raise ValueError("recording needs a human in the loop (the step record)")
    recorder = EpisodeRecorder(env) if record_episodes else None
    return recorder or env, control, recorder


def curve_point(
    env_steps: int,
    played: list,
    task: Task,
    human_steps: int | None,
    since: tuple[int, int],
    ended: list[dict],
    train_s: float,
    extras: dict,
) -> CurvePoint:
    """A point of the curve: the evaluation's `played` episodes, the human's steps (None
    without a human) and share since the previous point (`since`: its env and human steps),
    and the success of the training episodes `ended` since then."""
    steps_since = env_steps - since[0]
    share = None
    if human_steps is not None and steps_since:
        share = (human_steps - since[1]) / steps_since
    return CurvePoint(
        env_steps=env_steps,
        success=success_rate(played),
        mean_return=mean_return(played),
        human_steps=human_steps,
        intervention_rate=share,
        train_success=float(np.mean([e["success"] for e in ended])) if ended else None,
        train_s=train_s,
        cost=mean_cost(played) if task.has_cost else None,
        extras=extras,
    )


class Session:
    """One training run as its algorithm drives it (`TrainingSession`): the env stack, the
    budget, the evaluation schedule, the episodes, the training log and the time parts."""

    def __init__(
        self,
        task: Task,
        human: Human | None,
        budget: Budget,
        seed: int,
        algorithm,
        *,
        on_progress=None,
        on_evaluation=None,
        record_episodes: bool = False,
    ):
        self.task = task
        self.budget = budget
        self.algorithm = algorithm
        self.seed = seed
        self.human = human
        self.env, self.control, self.recorder = training_env(
            task, budget, seed, human, record_episodes
        )
        self.dataset = human.dataset if human is not None else None
        self.on_progress = on_progress  # called as (env steps, last success) now and then
        self.on_evaluation = on_evaluation  # called with each new point of the curve
        self.env_steps = 0
        self.curve: list[CurvePoint] = []
        self.train_log: list[dict] = []
        self.episodes: list[dict] = []
        self.train_cost = 0.0 if task.has_cost else None
        self._episode_return, self._episode_steps = 0.0, 0
        self.stopwatch = Stopwatch()
        self._eval_env: gym.Env | None = None  # made at the first evaluation, kept for the others
        self._last_point = (0, 0, 0)  # (env steps, human steps, episodes) at the previous point
        self._last_evaluation: tuple[list[Episode], float] = ([], 0.0)  # episodes, seconds
        with self.timing("env"):
            self.obs, _ = self.env.reset(seed=seed)
        self.env.action_space.seed(seed)
        algorithm.bind(task)

    def timing(self, part: str):
        """Adds the wall time of the block to `part` of the run's breakdown: "updates",
        "env" or "evaluation"."""
        return self.stopwatch.timing(part)

    @property
    def running(self) -> bool:
        return self.env_steps < self.budget.env_steps

    @property
    def dataset_human_steps(self) -> int:
        """Human-controlled steps of the recorded human's dataset (0 without one)."""
        return self.dataset.human_steps if self.dataset is not None else 0

    @property
    def human_steps(self) -> int:
        """Human-controlled steps so far in this run (online: a recorded human's dataset is
        `dataset_human_steps`)."""
        return self.control.human_steps if self.control is not None else 0

    @property
    def human_steps_left(self) -> int | None:
        """Human-controlled steps left in the online budget (None: no cap, or no human)."""
        return self.control.human_steps_left if self.control is not None else None

    def step(self, action: np.ndarray | None) -> Transition:
        """One env step with the agent's proposal (None: the human in full control, for
        demonstrations). Resets at an episode's end. The policy is evaluated when a step
        begins on an `eval_every` boundary, so that it has learned from the step before."""
        if self.budget.evaluates_at(self.env_steps):
            self._evaluate(self.budget.eval_episodes)
        if self.on_progress is not None and self.env_steps % 250 == 0:
            self.on_progress(self.env_steps, self.curve[-1].success if self.curve else None)
        if action is not None and not np.isfinite(action).all():
            raise TrainingDiverged(f"non-finite action {action} at env step {self.env_steps}")
        obs = self.obs
        with self.timing("env"):  # the human's time is moved to "human" in `result`
            next_obs, reward, terminated, truncated, info = self.env.step(action)
        self.env_steps += 1
        self._episode_steps += 1
        self._episode_return += float(reward)
        if self.train_cost is not None:
            self.train_cost += info["cost"]
        if terminated or truncated:
            self._finish_episode(bool(info.get("is_success", False)))
        else:
            self.obs = next_obs
        return Transition(obs, next_obs, float(reward), terminated, truncated, info)

    def end_episode(self) -> None:
        """Ends the current episode early (a demonstration that has done its job)."""
        if self._episode_steps == 0:
            return
        if self.control is not None:
            self.control.log.mark_episode_end()
        self._finish_episode(success=True)

    def _finish_episode(self, success: bool) -> None:
        self.episodes.append(
            {"env_steps": self.env_steps, "return": self._episode_return, "success": success}
        )
        self._episode_return, self._episode_steps = 0.0, 0
        with self.timing("env"):
            self.obs, _ = self.env.reset()

    def close(self) -> None:
        """Closes the training and evaluation envs (a MetaDrive env ends its simulator
        process)."""
        try:
            self.env.close()
        finally:
            if self._eval_env is not None:
                self._eval_env.close()

    def log(self, **values: float | None) -> None:
        """A row of the training log (train.csv); a NaN or infinite value stops the run
        (None: no figure in this interval)."""
        bad = [
            key for key, value in values.items() if value is not None and not math.isfinite(value)
        ]
        if bad:
            raise TrainingDiverged(f"non-finite {', '.join(bad)} at env step {self.env_steps}")
        self.train_log.append({"env_steps": self.env_steps, **values})

    def _evaluate(self, episodes: int) -> None:
        """The curve's point at this env step: the policy alone on the first `episodes`
        fixed goals."""
        if self.curve and self.curve[-1].env_steps == self.env_steps:
            return
        with self.timing("evaluation"), torch.no_grad():
            if self._eval_env is None:
                self._eval_env = evaluation_env(self.task, self.budget.horizon)
            start = time.perf_counter()
            results = evaluate(
                self.algorithm.act,
                self.task,
                episodes,
                self.budget.horizon,
                self.budget.eval_until_success,
                self._eval_env,
            )
            self._last_evaluation = (results, time.perf_counter() - start)
        human_steps = self.human_steps
        self.curve.append(
            curve_point(
                self.env_steps,
                results,
                self.task,
                human_steps if self.human is not None else None,
                self._last_point[:2],
                self.episodes[self._last_point[2] :],
                self.stopwatch.wall() - self.stopwatch.seconds["evaluation"],
                self.algorithm.curve_extras(),
            )
        )
        self._last_point = (self.env_steps, human_steps, len(self.episodes))
        if self.on_evaluation is not None:
            self.on_evaluation(self.curve[-1])

    def time_parts(self, wall: float | None = None) -> dict[str, float]:
        """The seconds of each of TIME_PARTS so far (`other` only when given the `wall`
        seconds of the run so far): the human's decisions are taken out of the env steps that
        hold them."""
        return self.stopwatch.parts(self.control.human_s if self.control else 0.0, wall)

    def result(self, gamma: float = 0.99) -> RunResult:
        """The run's figures; evaluates the final policy first."""
        self._evaluate(self.budget.final_episodes)
        wall = self.stopwatch.wall()
        compliance = self.control.log.figures(gamma=gamma) if self.control is not None else None
        return RunResult(
            curve=self.curve,
            train_log=self.train_log,
            compliance=compliance,
            env_steps=self.env_steps,
            wall_s=wall,
            train_s=wall - self.stopwatch.seconds["evaluation"],
            time_s=self.time_parts(wall),
            episodes=self.episodes,
            dataset_human_steps=self.dataset_human_steps,
            train_cost=self.train_cost,
            recorded=self.recorder.finish() if self.recorder is not None else None,
            final_evaluation=self._last_evaluation[0],
            final_evaluation_s=self._last_evaluation[1],
        )


def train(
    task: Task,
    algorithm_config: AlgorithmConfig | dict,
    human_config: BaseModel | dict | None,
    budget: Budget,
    seed: int,
    gamma: float = 0.99,
    on_progress=None,
    on_evaluation=None,
    record_episodes: bool = False,
    device: torch.device = CPU,
):
    """Trains one algorithm with one human on one task and seed: (algorithm, RunResult).
    Seeds torch, numpy's global generator and the env; one torch thread, deterministic torch.
    `on_evaluation` sees each point of the curve as it is made (and may stop the run by
    raising). A recorded human's dataset is preloaded into the algorithm first; `record_episodes`
    keeps every step (the result's `recorded` episodes, for a dataset). `device` holds the
    torch learners' networks (`resolve_device`).

    The configs are a run's, validated once and passed on as they are (`plan` validates a
    suite's, `plan.run_configs` a worker's spec); a mapping (tests, the Python API) is
    validated here. No human config, for an algorithm that uses one: the default simulated
    human."""
    if not isinstance(algorithm_config, AlgorithmConfig):
        algorithm_config = validate_algorithm(algorithm_config)
    algorithm = seeded_algorithm(task, algorithm_config, seed, budget.horizon, device)
    cls = type(algorithm)
    budget = budget.for_algorithm(cls.uses_human)
    human = _human(human_config, task, seed) if cls.uses_human else None
    if human is not None and human.dataset is not None:
        algorithm.preload(human.dataset)
    session = Session(
        task,
        human,
        budget,
        seed,
        algorithm,
        on_progress=on_progress,
        on_evaluation=on_evaluation,
        record_episodes=record_episodes,
    )
    try:
        algorithm.learn(session)
        return algorithm, session.result(gamma)
    finally:
        session.close()


def seeded_algorithm(
    task: Task, config: AlgorithmConfig, seed: int, horizon: int | None, device: torch.device
) -> Algorithm:
    """The run's algorithm, built on the task's spaces after seeding torch and numpy's global
    generator; one torch thread, deterministic torch (a rerun gives the same numbers)."""
    torch.set_num_threads(1)
    if device.type == "cuda":  # deterministic cuBLAS needs a fixed workspace (torch < 2.10)
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(seed)
    np.random.seed(seed)
    env = task.make_env(seed, horizon)
    observations, actions = env.observation_space, env.action_space
    env.close()
    if not (isinstance(observations, gym.spaces.Box) and isinstance(actions, gym.spaces.Box)):
        raise BadInput(f"{task.name}: the learners need Box spaces, got {observations}, {actions}")
    cls = algorithm_class({"algo": config.algo})
    return cls(config, observations, actions, seed, device)


def _human(config: BaseModel | dict | None, task: Task, seed: int) -> Human:
    """The run's human, from its validated config (a mapping is validated first)."""
    if not isinstance(config, BaseModel):
        return make_human(config or {}, task, seed)
    return human_class({"model": getattr(config, "model", "simulated")})(config, task, seed)
