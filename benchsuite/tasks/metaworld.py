"""The 50 Meta-World v3 tasks (`reach-v3`, ...), each with its scripted expert.

Meta-World's MT1 benchmark draws each episode's goal from 50 variations chosen by an RNG seeded
when the env is built, and ignores `reset(seed=...)`. Here the goal sampling is owned by the
benchmark instead:
- training envs draw a fresh goal at every reset from the env's own generator, seeded by the
  run's seed (`reset(seed=...)` reseeds it), through Meta-World's `seeded_rand_vec` mode;
- evaluation goals come from a generator with a fixed seed, independent of any run, so every
  run of a task is evaluated on the same goals. They are drawn by Meta-World's own reset (which
  rejects invalid layouts) and replayed frozen, as MT1 replays its tasks.
"""

import functools
import gc
import pickle
import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from metaworld.env_dict import ALL_V3_ENVIRONMENTS
from metaworld.policies import ENV_POLICY_MAP
from metaworld.policies.policy import Policy
from metaworld.types import Task as MetaWorldTaskRecord

from benchsuite.registry import TASKS
from benchsuite.tasks.base import Task

# The scripted experts warn on nearly every call that their gains saturate; the env clips anyway.
warnings.filterwarnings("ignore", message=r"Constant\(s\) may be too high")

EVAL_GOAL_SEED = 20_231_214
"""Seed of the evaluation goals: a constant, so they do not depend on any run's seed."""

DEFAULT_HORIZON = 500
CAMERA = "corner3"
"""The camera of rendered frames: Meta-World's view from above the table's far corner."""


class MetaWorldEnv(gym.Env):
    """One Meta-World task with the goal observable, goals seeded by the benchmark."""

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012  gymnasium: an instance field

    def __init__(
        self,
        task_name: str,
        horizon: int = DEFAULT_HORIZON,
        seed: int = 0,
        render_size: tuple[int, int] | None = None,
    ):
        """`render_size` (width, height): `render()` returns that RGB frame, offscreen, from
        Meta-World's `corner3` camera (MuJoCo picks its GL backend from MUJOCO_GL)."""
        self.task_name = task_name
        self.horizon = horizon
        env_cls = ALL_V3_ENVIRONMENTS[task_name]
        if render_size is None:
            self._sim = env_cls()
            self.render_mode = None
        else:
            width, height = render_size
            self._sim = env_cls(
                render_mode="rgb_array", camera_name=CAMERA, width=width, height=height
            )
            self.render_mode = "rgb_array"
        self._sim.max_path_length = horizon
        # set_task switches on the observable goal and the task's own setup; the placeholder
        # goal is never used for an episode: every reset sets a sampled or a given goal first.
        reset_space = self._sim._random_reset_space
        assert reset_space is not None, "every v3 env has its goal space"
        placeholder = reset_space.low
        self._sim.set_task(_task_record(task_name, env_cls, placeholder))
        self._sim.seeded_rand_vec = True
        self._sim.seed(seed)
        self.observation_space = self._sim.observation_space
        self.action_space = self._sim.action_space
        self._succeeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._sim.seed(seed)
        goal = (options or {}).get("goal")
        if goal is None:
            self._sim._freeze_rand_vec = False  # draw a fresh goal from the seeded generator
        else:
            self._sim._freeze_rand_vec = True
            self._sim._last_rand_vec = np.asarray(goal, dtype=np.float64)
        obs, info = self._sim.reset()
        self._succeeded = False
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self._sim.step(action)
        self._succeeded = self._succeeded or bool(info["success"])
        info["is_success"] = self._succeeded
        return obs, float(reward), terminated, truncated, info

    def render(self) -> np.ndarray:
        if self.render_mode is None:
            raise RuntimeError("made without a render_size: it cannot render")
        # MuJoCo reads its pixels from the bottom row up; Meta-World returns them so
        return np.ascontiguousarray(np.flipud(self._sim.render()))

    @property
    def goal(self) -> np.ndarray:
        """The goal (Meta-World's random vector) of the current episode."""
        return np.array(self._sim._last_rand_vec)

    def close(self):
        self._sim.close()
        renderer = self._sim.mujoco_renderer
        if renderer is not None and renderer.viewer is not None:
            # The viewer's GL context frees itself again when collected: let that happen now,
            # while the GL libraries are loaded, not at the interpreter's exit (a traceback).
            renderer._viewers.clear()
            renderer.viewer = None
            gc.collect()


def _task_record(task_name: str, env_cls: type, rand_vec: np.ndarray) -> MetaWorldTaskRecord:
    data = {"rand_vec": rand_vec, "env_cls": env_cls, "partially_observable": False}
    return MetaWorldTaskRecord(env_name=task_name, data=pickle.dumps(data))


class MetaWorldTask(Task):
    family = "metaworld"
    default_horizon = DEFAULT_HORIZON
    rules = ("direction", "gap_linf", "gap_l2")
    default_rule = "direction"

    def __init__(self, name: str):
        self.name = name

    def make_env(self, seed: int, horizon: int | None = None) -> MetaWorldEnv:
        return MetaWorldEnv(self.name, horizon or self.default_horizon, seed=seed)

    def make_render_env(
        self, seed: int, horizon: int | None, size: tuple[int, int]
    ) -> MetaWorldEnv:
        return MetaWorldEnv(self.name, horizon or self.default_horizon, seed, render_size=size)

    def eval_goals(self, n: int) -> list[np.ndarray]:
        return list(_eval_goals(self.name, n))

    def make_expert(self):
        policy_class: Callable[[], Policy] = ENV_POLICY_MAP[self.name]  # a concrete one
        policy = policy_class()

        def expert(obs: np.ndarray) -> np.ndarray:
            # Some experts edit the observation in place (door-open shifts the handle position):
            # give them a copy. Raw actions leave the box (drawer-close z up to ~10): clip.
            action = policy.get_action(np.array(obs, dtype=np.float64))
            return np.clip(action, -1.0, 1.0).astype(np.float32)

        return expert


@functools.cache
def _eval_goals(task_name: str, n: int) -> tuple[np.ndarray, ...]:
    """Draws goals until `n` distinct ones, from a fixed seed: a prefix of any longer draw."""
    sampler = MetaWorldEnv(task_name, seed=EVAL_GOAL_SEED)
    goals: list[np.ndarray] = []
    for _ in range(100 * n):
        if len(goals) == n:
            break
        sampler._sim._freeze_rand_vec = False
        sampler._sim.reset()
        goal = np.array(sampler._sim._last_rand_vec)
        if not any(np.allclose(goal, seen) for seen in goals):
            goals.append(goal)
    sampler.close()
    if len(goals) < n:
        raise RuntimeError(f"{task_name}: could only draw {len(goals)} distinct goals of {n}")
    for goal in goals:
        goal.setflags(write=False)
    return tuple(goals)


for _name in ALL_V3_ENVIRONMENTS:
    TASKS.add(MetaWorldTask(_name))
