"""An example benchsuite plugin: a 2-D point-mass reaching task, an algorithm and a human.

Everything here reaches benchsuite through entry points only (see pyproject.toml).
"""

from typing import ClassVar

import gymnasium as gym
import numpy as np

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


class ExampleAlgorithm:
    """An example algorithm that always takes the human's action.

    It learns nothing; it only shows how an algorithm plugin registers.
    """

    def __init__(self, task: Task, seed: int = 0):
        self.task, self.seed = task, seed

    def act(self, obs: np.ndarray, human_action: np.ndarray | None = None) -> np.ndarray:
        if human_action is None:
            raise ValueError("ExampleAlgorithm only copies the human")
        return np.asarray(human_action, dtype=np.float32)


class ExampleHuman:
    """An example human who follows the task's expert at every step.

    It never hesitates and never errs; it only shows how a human plugin registers.
    """

    def __init__(self, task: Task, seed: int = 0):
        self.expert = task.make_expert()

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.expert(obs)
