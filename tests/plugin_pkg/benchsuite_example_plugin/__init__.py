"""An example benchsuite plugin: a 2-D point-mass reaching task, an algorithm that learns
from a human's takeovers, and a human who takes over; each implements its interface
(benchsuite.tasks.Task, benchsuite.algorithms.Algorithm, benchsuite.humans.Human) and a suite
trains them with `benchsuite run` like the built-ins (tests/test_registry.py does).

Everything here reaches benchsuite through entry points only (see pyproject.toml).
"""

from typing import ClassVar, Literal

import gymnasium as gym
import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field

from benchsuite.algorithms import Algorithm, AlgorithmConfig, TrainingSession
from benchsuite.algorithms.base import CPU
from benchsuite.humans import Human, HumanStep
from benchsuite.tasks import Expert, Task

EVAL_GOAL_SEED = 12_345
"""Seed of the evaluation goals: a constant, independent of any run's seed."""

STEP_SIZE = 0.05
"""How far the point moves per step at full action."""

SUCCESS_RADIUS = 0.05


class PointReachEnv(gym.Env):
    """A point in [-1, 1]^2 that starts at the origin and must reach a goal.

    Observation: (x, y, goal_x, goal_y); action: a velocity in [-1, 1]^2.
    """

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, seed: int = 0, horizon: int = 50):
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._goal_rng = np.random.default_rng(seed)
        self._pos = np.zeros(2)
        self._goal = np.zeros(2)
        self._steps = 0
        self._succeeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._goal_rng = np.random.default_rng(seed)
        goal = (options or {}).get("goal")
        self._goal = sample_goal(self._goal_rng) if goal is None else np.array(goal, dtype=float)
        self._pos = np.zeros(2)
        self._steps = 0
        self._succeeded = False
        return self._obs(), {}

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        self._pos = np.clip(self._pos + STEP_SIZE * action, -1.0, 1.0)
        self._steps += 1
        distance = float(np.linalg.norm(self._pos - self._goal))
        success = distance < SUCCESS_RADIUS
        self._succeeded = self._succeeded or success
        info = {"success": float(success), "is_success": self._succeeded}
        truncated = self._steps >= self.horizon
        return self._obs(), -distance, False, truncated, info

    @property
    def goal(self) -> np.ndarray:
        return self._goal.copy()

    def _obs(self) -> np.ndarray:
        return np.concatenate([self._pos, self._goal]).astype(np.float32)


def sample_goal(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-0.8, 0.8, size=2)


class PointReachTask(Task):
    family = "point-mass"
    default_horizon = 50

    def __init__(self, name: str = "point-reach"):
        self.name = name

    def make_env(self, seed: int, horizon: int | None = None) -> PointReachEnv:
        return PointReachEnv(seed=seed, horizon=horizon or self.default_horizon)

    def eval_goals(self, n: int) -> list[np.ndarray]:
        # Drawn one by one from a fixed seed, so any n gives a prefix of a longer draw.
        rng = np.random.default_rng(EVAL_GOAL_SEED)
        goals: list[np.ndarray] = []
        while len(goals) < n:
            goal = sample_goal(rng)
            if all(np.linalg.norm(goal - seen) > 1e-6 for seen in goals):
                goals.append(goal)
        return goals

    def make_expert(self) -> Expert:
        def expert(obs: np.ndarray) -> np.ndarray:
            # Straight to the goal: full speed, slowing down only for the last step.
            delta = obs[2:4] - obs[0:2]
            distance = float(np.linalg.norm(delta))
            if distance == 0.0:
                return np.zeros(2, dtype=np.float32)
            speed = min(1.0, distance / STEP_SIZE)
            return (speed * delta / distance).astype(np.float32)

        return expert


POINT_REACH = PointReachTask()


class ExampleAlgorithmConfig(AlgorithmConfig):
    algo: Literal["example-algorithm"] = "example-algorithm"
    refit_every: int = Field(50, ge=1, description="env steps between least-squares refits")
    ridge: float = Field(1e-3, ge=0.0, description="L2 penalty of the least-squares fit")


class ExampleAlgorithm(Algorithm):
    """A linear policy fitted by ridge regression to the human's actions in its takeovers:
    HG-DAgger's data rule with the smallest learner."""

    Config = ExampleAlgorithmConfig

    def __init__(self, config, observation_space, action_space, seed, device=CPU):
        super().__init__(config, observation_space, action_space, seed, device)
        self.weights = np.zeros((observation_space.shape[0] + 1, action_space.shape[0]))
        self.inputs: list[np.ndarray] = []
        self.targets: list[np.ndarray] = []

    def learn(self, session: TrainingSession) -> None:
        while session.running:
            step = session.step(self.act(session.obs))
            if step.info["takeover"]:  # the human's action, where it stepped in
                self.inputs.append(_features(step.obs))
                self.targets.append(step.info["executed_action"])
            if session.env_steps % self.config.refit_every == 0 and self.inputs:
                with session.timing("updates"):
                    self._fit()
                session.log(rows=float(len(self.inputs)))

    def _fit(self) -> None:
        x, y = np.array(self.inputs), np.array(self.targets)
        gram = x.T @ x + self.config.ridge * np.eye(x.shape[1])
        self.weights = np.linalg.solve(gram, x.T @ y)

    def act(self, obs: np.ndarray) -> np.ndarray:
        low, high = self.action_space.low, self.action_space.high
        return np.clip(_features(obs) @ self.weights, low, high).astype(np.float32)

    def policy_state(self) -> dict:
        return {"weights": torch.from_numpy(self.weights.copy())}

    def load_policy_state(self, state: dict) -> None:
        self.weights = state["weights"].numpy()


def _features(obs: np.ndarray) -> np.ndarray:
    return np.append(np.asarray(obs, dtype=float), 1.0)


class ExampleHumanConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    model: Literal["example-human"] = "example-human"
    kappa: float = Field(0.0, ge=0.0, le=1.0, description="probability of missing a bad proposal")


class ExampleHuman(Human[ExampleHumanConfig]):
    """A human who steps in, with the task's expert action, whenever the proposal points away
    from the expert's direction (and misses that with probability kappa)."""

    Config = ExampleHumanConfig

    def __init__(self, config: ExampleHumanConfig, task: Task, seed: int):
        self.config = config
        self.expert = task.make_expert()
        self.rng = np.random.default_rng([seed, 1])

    def reset(self) -> None:
        pass

    def violates(self, obs: np.ndarray, action: np.ndarray) -> bool:
        return float(np.dot(action, self.expert(obs))) <= 0.0

    def step(self, obs: np.ndarray, proposal: np.ndarray | None) -> HumanStep:
        action = self.expert(obs)
        if proposal is None:  # a demonstration
            return HumanStep(True, False, False, action, False, False)
        violation = self.violates(obs, proposal)
        takeover = violation and self.rng.random() >= self.config.kappa
        return HumanStep(takeover, True, takeover, action if takeover else None, violation, False)
