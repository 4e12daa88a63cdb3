"""The MetaDrive side of a task env: runs in a process of its own (see env.py), since MetaDrive
allows one engine per process and training evaluates on a second env beside the first.

Offline: MetaDrive's engine calls `BaseEngine.try_pull_asset` when it starts, which downloads
its asset archive (textures, 3D models) unless the package's `assets/` folder holds the current
version. Only rendering reads those assets; these tasks never render (`use_render=False`,
lidar state observations), so this process turns the check off before the engine starts.
Nothing is downloaded and nothing is written into site-packages.

Imports nothing heavy of benchsuite: this module is what each env process loads.
"""

import logging
import os
import signal
import sys
import traceback
from multiprocessing.connection import Connection

import numpy as np

INFO_KEYS = (
    "arrive_dest",
    "out_of_road",
    "crash",
    "crash_vehicle",
    "crash_object",
    "crash_building",
    "crash_sidewalk",
    "cost",
    "route_completion",
    "velocity",
)
"""What each step sends back of MetaDrive's info (all numbers or flags)."""


def make_simulator(config: dict):
    """MetaDrive's SafeMetaDriveEnv with `config`, physics only, with no asset download."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # metadrive imports pygame
    from metadrive.engine.base_engine import BaseEngine
    from metadrive.envs.safe_metadrive_env import SafeMetaDriveEnv

    BaseEngine.try_pull_asset = staticmethod(_no_asset_download)
    return SafeMetaDriveEnv({**config, "use_render": False, "log_level": logging.WARNING})


def _no_asset_download() -> None:
    """In place of MetaDrive's update check: the assets serve only rendering."""


def serve(connection: Connection) -> None:
    """Reads the config, then answers ("reset", scenario) and ("step", action) until
    ("close",) or the parent's end; ("renew",) replaces the simulator by a new one (a new
    engine plays exactly what a new process plays, in a second rather than several)."""
    simulator = None
    try:
        config = connection.recv()
        simulator = make_simulator(config)
        connection.send(("ok", simulator.observation_space.shape))
        while True:
            try:
                command, *args = connection.recv()
            except EOFError:  # the parent is gone
                return
            if command == "close":
                return
            if command == "renew":
                simulator.close()
                simulator = None
                simulator = make_simulator(config)
                connection.send(("ok", None))
                continue
            try:
                connection.send(("ok", _answer(simulator, command, *args)))
            except Exception:
                connection.send(("error", traceback.format_exc()))
    except Exception:
        connection.send(("error", traceback.format_exc()))
    finally:
        if simulator is not None:
            simulator.close()


def _answer(simulator, command: str, *args):
    """MetaDrive's own horizon is off (env.py counts the steps): it never truncates."""
    if command == "reset":
        obs, _ = simulator.reset(seed=args[0])
        return obs
    if command == "step":
        obs, reward, terminated, _, info = simulator.step(np.asarray(args[0]))
        return obs, float(reward), bool(terminated), {key: info[key] for key in INFO_KEYS}
    raise ValueError(f"unknown command {command!r}")


if __name__ == "__main__":  # started by env.py with its end of a socket pair
    # Ctrl-C in a terminal reaches this process too; the parent ends it (closing the socket).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    serve(Connection(int(sys.argv[1])))
