"""Camera frames of the live scene for the page (`benchsuite teleop --camera`), drawn without
slowing the env's steps.

After each step the loop takes a `Snapshot` of the training env's simulator (positions,
velocities, the hand's mocap target and the model's site and body positions, where Meta-World
puts the goal and the objects: a few hundred numbers, copied in microseconds) and offers it
to the `Camera`. The camera's thread owns its own render env (`Task.make_render_env`, its GL
context made and used in that thread only); it takes the latest snapshot, sets it into its
env's data, runs `mujoco.mj_forward` and renders, encodes the frame as a JPEG and hands it to
the bridge, which the server sends to the page as a binary message. A snapshot that arrives
while a frame is rendered replaces the one waiting: the frames show the latest state, as
often as the machine renders (MuJoCo's rendering and Pillow's encoding release the GIL, so
the loop's steps go on meanwhile). Evaluation episodes run in another env: no frames then.
"""

import io
import logging
import threading
import time
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from benchsuite.tasks import Task
from benchsuite.tasks.metaworld import MetaWorldEnv
from benchsuite.teleop.bridge import Bridge

log = logging.getLogger("benchsuite.teleop")

QUALITY = 80  # JPEG quality of the frames


@dataclass(frozen=True)
class Snapshot:
    """What the scene of a Meta-World env is made of, copied out of its simulator."""

    qpos: np.ndarray
    qvel: np.ndarray
    mocap_pos: np.ndarray
    mocap_quat: np.ndarray
    site_pos: np.ndarray
    body_pos: np.ndarray

    @classmethod
    def of(cls, sim) -> "Snapshot":
        """From a Meta-World env (`MetaWorldEnv._sim`): its `model` and `data`."""
        data, model = sim.data, sim.model
        return cls(
            data.qpos.copy(),
            data.qvel.copy(),
            data.mocap_pos.copy(),
            data.mocap_quat.copy(),
            model.site_pos.copy(),
            model.body_pos.copy(),
        )

    def apply(self, sim) -> None:
        """Sets the scene into another env of the same task and recomputes its poses."""
        data, model = sim.data, sim.model
        data.qpos[:], data.qvel[:] = self.qpos, self.qvel
        data.mocap_pos[:], data.mocap_quat[:] = self.mocap_pos, self.mocap_quat
        model.site_pos[:], model.body_pos[:] = self.site_pos, self.body_pos
        mujoco.mj_forward(model, data)


def simulator(env: gym.Env):
    """The Meta-World simulator under `env`'s wrappers."""
    inner = env.unwrapped
    assert isinstance(inner, MetaWorldEnv), "teleop runs Meta-World tasks (loop.check)"
    return inner._sim


def encode(frame: np.ndarray) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(frame).save(buffer, format="JPEG", quality=QUALITY)
    return buffer.getvalue()


class Camera:
    """The render thread: `start()`, `offer(snapshot)` after each step, `close()` at the end
    (it waits for the frame under way). `frames` and `render_s` count what it drew."""

    def __init__(self, task: Task, size: tuple[int, int], bridge: Bridge):
        self.task, self.size, self.bridge = task, size, bridge
        self.frames = 0
        self.render_s = 0.0  # time spent rendering and encoding
        self.error: str | None = None
        self._latest: Snapshot | None = None
        self._closed = False
        self._lock = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="teleop-camera", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def offer(self, snapshot: Snapshot) -> None:
        with self._lock:
            self._latest = snapshot
            self._lock.notify()

    def close(self, timeout: float = 10.0) -> None:
        with self._lock:
            self._closed = True
            self._lock.notify()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _next(self) -> Snapshot | None:
        """The latest snapshot not yet drawn (waits for one); None once closed."""
        with self._lock:
            while self._latest is None and not self._closed:
                self._lock.wait()
            snapshot, self._latest = self._latest, None
            return None if self._closed else snapshot

    def _run(self) -> None:
        try:
            env = self.task.make_render_env(0, None, self.size)
        except Exception as error:  # reported on the page and in the log
            self._fail(error)
            return
        try:
            env.reset(seed=0)
            sim = simulator(env)
            while (snapshot := self._next()) is not None:
                started = time.perf_counter()
                snapshot.apply(sim)
                jpeg = encode(np.asarray(env.render()))
                self.render_s += time.perf_counter() - started
                self.frames += 1
                self.bridge.set_frame(jpeg)
        except Exception as error:
            self._fail(error)
        finally:
            env.close()

    def _fail(self, error: Exception) -> None:
        self.error = f"{type(error).__name__}: {error}"
        log.warning("teleop: the camera stopped: %s", self.error)
        self.bridge.set_camera_error(self.error)
