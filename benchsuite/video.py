"""Episodes rendered offscreen to an MP4, who was in control marked on every frame:

    with VideoFile(Path("policy.mp4"), parse_size("320x240")) as video:
        played = record_policy(video, task, policy, task.eval_goals(1), horizon=500)
    with VideoFile(Path("replay.mp4"), (320, 240)) as video:
        replayed = replay_episodes(video, task, dataset, episodes=1)  # video=None: no frames

Each frame carries a border in the colour of who chose the action that led to it (blue: the
agent, orange: the human) and a label: the episode, the step, who was in control and whether
the episode has succeeded so far. `record_policy` plays a policy alone (every frame "agent
alone"); `replay_episodes` replays a dataset's episodes open loop: each is reset to its stored
goal and its recorded actions are executed, each frame marked from the stored `takeover`.

Rendering needs an OpenGL backend that works without a display: EGL (Debian: libegl1,
libegl-mesa0, libgl1-mesa-dri) or OSMesa (libosmesa6). Gymnasium's MuJoCo renderer reads
MUJOCO_GL when it makes its first GL context, not only MuJoCo at import: `use_backend`
honours MUJOCO_GL when it is set, else probes egl, then osmesa, each in a subprocess (a failed
backend leaves PyOpenGL bound to its platform in the process that tried it), and sets
MUJOCO_GL for this process before the first frame; a set MUJOCO_GL that cannot render here is
bad input too, before any frame.
"""

import functools
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from benchsuite.datasets.store import Dataset
from benchsuite.errors import BadInput
from benchsuite.tasks import Task

Policy = Callable[[np.ndarray], np.ndarray]
Size = tuple[int, int]
"""(width, height) of a frame in pixels, both even (the MP4's colour format needs it)."""

FPS = 20
AGENT_COLOUR = (40, 110, 255)
HUMAN_COLOUR = (255, 120, 0)
LABEL_HEIGHT = 12
"""Pixels of the label strip at the top of a frame, inside the border."""

BACKENDS = ("egl", "osmesa")
"""The offscreen backends tried, in order, when MUJOCO_GL is not set."""
KNOWN_BACKENDS = (*BACKENDS, "glfw")
"""The values of MUJOCO_GL benchsuite accepts (glfw needs a display)."""
PACKAGES = (
    "EGL: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri; "
    "or OSMesa: apt-get install libosmesa6"
)
_PROBE = (
    "import mujoco.{0} as gl; context = gl.GLContext(8, 8); context.make_current(); context.free()"
)


def border_width(size: Size) -> int:
    return max(4, min(size) // 20)


MUJOCO_VALUES: tuple[str, ...] = (*KNOWN_BACKENDS, "glx", "enable", "enabled", "on", "true")
MUJOCO_VALUES += ("1", "disable", "disabled", "off", "false", "0")
"""The values of MUJOCO_GL that MuJoCo's import accepts on Linux (it fails on any other)."""


def check_gl_variable(to_render: bool = False) -> None:
    """MUJOCO_GL, when set, is a value MuJoCo's import accepts (every command imports it) and,
    `to_render`, names a backend benchsuite renders with."""
    value = os.environ.get("MUJOCO_GL", "").lower().strip()
    if value and value not in (KNOWN_BACKENDS if to_render else MUJOCO_VALUES):
        raise BadInput(
            f"MUJOCO_GL={value!r} is not a rendering backend "
            f"{'benchsuite renders with' if to_render else 'MuJoCo knows'}: set it to one of "
            f"{', '.join(KNOWN_BACKENDS)} or unset it (benchsuite then picks egl or osmesa); "
            f"the Debian packages of the offscreen ones: {PACKAGES}"
        )


def use_backend() -> str:
    """The GL backend this process renders with, set in MUJOCO_GL: its value if set, else
    the first of egl, osmesa whose context a subprocess could make."""
    check_gl_variable(to_render=True)
    chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    if chosen:
        if not _renders(chosen):
            raise BadInput(
                f"MUJOCO_GL={chosen}: MuJoCo cannot make a GL context with it here; install "
                f"it ({PACKAGES}), or unset MUJOCO_GL to let benchsuite try egl, then osmesa"
            )
        return chosen
    found = find_backend()
    if found is None:
        raise BadInput(f"no offscreen rendering backend works here: install one ({PACKAGES})")
    os.environ["MUJOCO_GL"] = found
    return found


def find_backend() -> str | None:
    """The first of egl, osmesa that can render here, or None."""
    return next((backend for backend in BACKENDS if _renders(backend)), None)


@functools.cache
def _renders(backend: str) -> bool:
    """Whether a fresh process can make a GL context with `backend` (about 1 s)."""
    environment = {**os.environ, "MUJOCO_GL": backend}
    environment.pop("PYOPENGL_PLATFORM", None)
    probe = subprocess.run(
        [sys.executable, "-c", _PROBE.format(backend)],
        env=environment,
        capture_output=True,
        timeout=120,
        check=False,
    )
    return probe.returncode == 0


def parse_size(text: str) -> Size:
    """'320x240' -> (320, 240): even sizes of at least 64 x 48 pixels."""
    width, separator, height = text.lower().partition("x")
    if not (separator and width.isdigit() and height.isdigit()):
        raise BadInput(f"video size {text!r}: expected WIDTHxHEIGHT, e.g. 320x240")
    size = int(width), int(height)
    if size[0] % 2 or size[1] % 2 or size[0] < 64 or size[1] < 48:
        raise BadInput(f"video size {text!r}: width and height must be even, at least 64x48")
    return size


def stamp(frame: np.ndarray, human: bool, text: str) -> np.ndarray:
    """The frame with a border in the colour of who was in control and `text` at its top."""
    from PIL import Image, ImageDraw

    height, width = frame.shape[:2]
    edge = border_width((width, height))
    marked = np.array(frame, dtype=np.uint8)
    colour = np.array(HUMAN_COLOUR if human else AGENT_COLOUR, dtype=np.uint8)
    marked[:edge], marked[-edge:], marked[:, :edge], marked[:, -edge:] = (colour,) * 4
    image = Image.fromarray(marked)
    draw = ImageDraw.Draw(image)
    draw.rectangle((edge, edge, width - edge - 1, edge + LABEL_HEIGHT - 1), fill=(0, 0, 0))
    draw.text((edge + 2, edge), text, fill=(255, 255, 255))
    return np.asarray(image)


class VideoFile:
    """An MP4 (H.264, the ffmpeg that imageio-ffmpeg bundles) written frame by frame."""

    def __init__(self, path: Path, size: Size, fps: int = FPS):
        self.path, self.size, self.fps = path, size, fps
        self.frames = 0
        self._writer: Any = None

    def __enter__(self) -> "VideoFile":
        import imageio.v2 as imageio

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            self.path, fps=self.fps, codec="libx264", macro_block_size=2, quality=7
        )
        return self

    def add(self, frame: np.ndarray) -> None:
        self._writer.append_data(frame)
        self.frames += 1

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self._writer.close()


@dataclass(frozen=True)
class Played:
    """One rendered episode: its steps, frames, success, and for a replay the largest
    absolute difference between a replayed and the recorded observation."""

    steps: int
    frames: int
    success: bool
    drift: float | None = None


class _Renderer:
    """Frames of one render env, every `frame_every`-th step, into `video`."""

    def __init__(self, video: VideoFile, task: Task, horizon: int | None, frame_every: int):
        use_backend()
        self.video, self.frame_every = video, frame_every
        self.env = task.make_render_env(0, horizon, video.size)

    def frame(self, step: int, human: bool, text: str) -> bool:
        """Renders after step `step` (1-based) if it is one of those kept; True if it was."""
        if (step - 1) % self.frame_every:
            return False
        try:
            image = self.env.render()
        except BadInput:
            raise
        except Exception as error:  # MuJoCo or PyOpenGL could not make a context
            backend = os.environ.get("MUJOCO_GL")
            raise BadInput(
                f"rendering failed with MUJOCO_GL={backend} ({type(error).__name__}: {error}); "
                f"install an offscreen backend ({PACKAGES}) or set MUJOCO_GL to another"
            ) from None
        self.video.add(stamp(np.asarray(image), human, text))
        return True

    def close(self) -> None:
        self.env.close()


def _label(episode: int, step: int, who: str, success: bool) -> str:
    return f"ep {episode}  step {step}  {who}" + ("  success" if success else "")


def record_policy(
    video: VideoFile,
    task: Task,
    policy: Policy,
    goals: list,
    horizon: int | None = None,
    until_success: bool = False,
    frame_every: int = 1,
) -> list[Played]:
    """`policy` alone on each goal (as an evaluation plays it), every frame in agent control."""
    renderer = _Renderer(video, task, horizon, frame_every)
    played = []
    try:
        for episode, goal in enumerate(goals, 1):
            obs, _ = renderer.env.reset(seed=0 if episode == 1 else None, options={"goal": goal})
            steps, frames, success, done = 0, 0, False, False
            while not done:
                obs, _, terminated, truncated, info = renderer.env.step(policy(obs))
                steps += 1
                success = bool(info["is_success"])
                frames += renderer.frame(
                    steps, False, _label(episode, steps, "agent alone", success)
                )
                done = terminated or truncated or (until_success and success)
            played.append(Played(steps, frames, success))
    finally:
        renderer.close()
    return played


def episode_slices(dataset: Dataset) -> Iterator[slice]:
    """The rows of each of the dataset's episodes, in order (an episode starts at t = 0)."""
    starts = [int(row) for row in np.flatnonzero(dataset["t"] == 0)]
    for start, end in zip(starts, [*starts[1:], len(dataset)], strict=True):
        yield slice(start, end)


def replay_episodes(
    video: VideoFile | None,
    task: Task,
    dataset: Dataset,
    episodes: int,
    frame_every: int = 1,
    horizon: int | None = None,
) -> list[Played]:
    """The dataset's first `episodes` episodes replayed open loop: each reset to its stored
    goal, its recorded actions executed; each frame marked human or agent from the stored
    `takeover`, each episode's drift the largest |replayed - recorded| observation. Without a
    video nothing is rendered (the drift alone)."""
    renderer = _Renderer(video, task, horizon, frame_every) if video else None
    env = renderer.env if renderer else task.make_env(0, horizon)
    played = []
    try:
        for episode, rows in enumerate(episode_slices(dataset), 1):
            if episode > episodes:
                break
            goal = dataset.goals[episode - 1]
            obs, _ = env.reset(seed=0 if episode == 1 else None, options={"goal": goal})
            drift = float(np.max(np.abs(obs - dataset["obs"][rows.start])))
            frames, success, steps = 0, False, 0
            for row in range(rows.start, rows.stop):
                obs, _, terminated, truncated, info = env.step(dataset["actions"][row])
                steps += 1
                drift = max(drift, float(np.max(np.abs(obs - dataset["next_obs"][row]))))
                success = bool(info["is_success"])
                human = bool(dataset["takeover"][row])
                if renderer:
                    who = "human" if human else "agent"
                    frames += renderer.frame(steps, human, _label(episode, steps, who, success))
                if terminated or truncated:
                    break
            played.append(Played(steps, frames, success, drift))
    finally:
        env.close()
    return played
