"""Task families. A task makes seeded training envs, fixed evaluation goals and its expert."""

import importlib.util
import os
from pathlib import Path

import gymnasium as gym

from benchsuite.tasks.advice import Advice, Advisor, Expert
from benchsuite.tasks.base import Task


def _name_glfw_library() -> None:
    """gymnasium's MuJoCo module imports glfw, which picks its library by starting one Python
    per candidate file. A Ctrl-C to the process group while one starts prints that
    interpreter's traceback. Naming the wheel's own build, as glfw would pick it (X11, or
    Wayland in a Wayland session), skips the search."""
    glfw = importlib.util.find_spec("glfw")
    if glfw is None or not glfw.submodule_search_locations:
        return
    variant = os.environ.get("PYGLFW_LIBRARY_VARIANT", os.environ.get("XDG_SESSION_TYPE", ""))
    folder = "wayland" if variant.lower() == "wayland" else "x11"
    library = Path(glfw.submodule_search_locations[0]) / folder / "libglfw.so"
    if library.is_file():
        os.environ.setdefault("PYGLFW_LIBRARY", str(library))


_name_glfw_library()  # before any task module imports Meta-World


def make_env(task: str, seed: int = 0, horizon: int | None = None) -> gym.Env:
    """The training env of a registered task: the entry point of `env_spec`."""
    from benchsuite.registry import TASKS

    return TASKS.get(task).make_env(seed, horizon)


def env_spec(task: Task, horizon: int | None = None) -> gym.envs.registration.EnvSpec:
    """A Gymnasium spec that `gymnasium.make` turns into the task's env (recorded in datasets,
    so that Minari's `recover_environment` works; Meta-World's own MT1 spec has a lambda as
    its entry point, which Gymnasium cannot serialise)."""
    return gym.envs.registration.EnvSpec(
        id=f"benchsuite/{task.name}",
        entry_point="benchsuite.tasks:make_env",
        kwargs={"task": task.name, "horizon": horizon},
        disable_env_checker=True,
    )


__all__ = ["Advice", "Advisor", "Expert", "Task", "env_spec", "make_env"]
