"""The Gymnasium env of a MetaDrive task: MetaDrive runs in a child process (simulator.py)
and this env talks to it through a socket.

Scenarios are the task's goals: `reset(seed=s)` reseeds the env's own scenario sampler, which
draws each training episode's scenario from the task's training scenarios;
`reset(options={"goal": g})` plays scenario `g` (an evaluation scenario). The child starts on
the first reset, so an env made only for its spaces costs nothing. A seeded reset of an env
that has played starts a new engine in the child first: MetaDrive's physics keeps
float-level traces from one episode to the next, and a seeded reset must start as a new env
would (the task contract), which is what lets a run reuse one evaluation env.
"""

import contextlib
import socket
import subprocess
import sys
from multiprocessing.connection import Connection

import gymnasium as gym
import numpy as np

from benchsuite.tasks.metadrive import simulator

EGO_VALUES = 19
"""Ego-state and navigation values, first in MetaDrive's LidarStateObservation; then 4 values
for each of the nearest vehicles, then one per lidar beam."""
OBSERVATION_SIZE = 275
"""The observation with 240 beams and the 4 nearest vehicles (MetaDrive's PPO expert's)."""
WITHOUT_VEHICLES = np.r_[0:EGO_VALUES, EGO_VALUES + 16 : OBSERVATION_SIZE]
"""Of those, the 259 values of the observation without the nearest vehicles (MetaDrive's
default lidar, PVP4Real's env)."""
ANSWER_TIMEOUT_S = 300  # a start (about 3 s) or a step (milliseconds); longer means stuck


def observation_size(lidar: dict) -> int:
    """The number of values MetaDrive observes with the lidar settings `lidar`."""
    return EGO_VALUES + 4 * lidar["num_others"] + lidar["num_lasers"]


class MetaDriveEnv(gym.Env):
    metadata = {"render_modes": []}  # noqa: RUF012  gymnasium declares it an instance field

    def __init__(self, config: dict, scenarios: range, horizon: int, seed: int = 0):
        self._config = config
        self.scenarios = scenarios  # those of training episodes
        start = config["start_seed"]
        self._playable = range(start, start + config["num_scenarios"])
        self.horizon = horizon
        size = observation_size(config["vehicle_config"]["lidar"])
        self.observation_space = gym.spaces.Box(0.0, 1.0, (size,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._scenario_rng = np.random.default_rng(seed)
        self._connection: Connection | None = None
        self._process: subprocess.Popen | None = None
        self.scenario: int | None = None
        self._t = 0
        self._cost = 0.0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._scenario_rng = np.random.default_rng(seed)
        goal = (options or {}).get("goal")
        if goal is None:
            goal = self.scenarios[self._scenario_rng.integers(len(self.scenarios))]
        if int(goal) != goal or int(goal) not in self._playable:
            raise ValueError(f"scenario {goal!r}: expected a MetaDrive seed in {self._playable}")
        self.scenario = int(goal)
        self._t, self._cost = 0, 0.0
        if seed is not None and self._process is not None:
            self._call("renew")
        obs = self._call("reset", self.scenario)
        return obs, {"scenario": self.scenario}

    def step(self, action):
        obs, reward, terminated, info = self._call("step", np.asarray(action, dtype=np.float32))
        self._t += 1
        self._cost += info["cost"]
        info.update(
            success=info["arrive_dest"],
            is_success=info["arrive_dest"],  # an arrival ends the episode
            total_cost=self._cost,
            scenario=self.scenario,
        )
        truncated = not terminated and self._t >= self.horizon
        return obs, reward, terminated, truncated, info

    @property
    def goal(self) -> int | None:
        """The scenario (MetaDrive's seed) of the current episode."""
        return self.scenario

    def close(self):
        process, connection = self._process, self._connection
        if process is None or connection is None:
            return
        with contextlib.suppress(OSError):  # the child may be gone already
            connection.send(("close",))
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        connection.close()
        self._process = self._connection = None

    def __del__(self):
        if getattr(self, "_process", None) is not None:
            self.close()

    def _call(self, command: str, *args):
        connection = self._connection or self._start()
        connection.send((command, *args))
        return self._receive(connection)

    def _start(self) -> Connection:
        # A fresh interpreter, not multiprocessing's spawn: that one re-runs the user's main
        # script in the child, which breaks any script without a __main__ guard.
        ours, theirs = socket.socketpair()
        try:
            self._process = subprocess.Popen(
                [sys.executable, "-m", simulator.__name__, str(theirs.fileno())],
                pass_fds=[theirs.fileno()],
                stdin=subprocess.DEVNULL,
            )
        finally:
            theirs.close()
        self._connection = Connection(ours.detach())
        self._connection.send(self._config)
        shape = self._receive(self._connection)
        if tuple(shape) != self.observation_space.shape:
            raise RuntimeError(f"MetaDrive observes {shape}, expected {self.observation_space}")
        return self._connection

    @staticmethod
    def _receive(connection: Connection):
        if not connection.poll(ANSWER_TIMEOUT_S):
            raise RuntimeError(f"MetaDrive did not answer within {ANSWER_TIMEOUT_S} s")
        try:
            status, payload = connection.recv()
        except EOFError:
            raise RuntimeError("the MetaDrive process ended unexpectedly") from None
        if status == "error":
            raise RuntimeError(f"MetaDrive failed:\n{payload}")
        return payload
