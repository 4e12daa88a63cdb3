"""Provenance: what a result was made with (the commit, the package versions, the machine,
the command, the device), and how a worker process is set up so that its results compare.
"""

import ctypes
import multiprocessing
import os
import platform
import signal
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import torch

from benchsuite.devices import describe_device

PACKAGES = (
    "benchsuite",
    "torch",
    "numpy",
    "gymnasium",
    "metaworld",
    "mujoco",
    "stable-baselines3",
    "pydantic",
    "optuna",
    "minari",
    "h5py",
    "metadrive-simulator",
)


def package_versions() -> dict[str, str | None]:
    """The installed versions of the packages a result depends on (None: not installed)."""

    def package(name: str):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {name: package(name) for name in PACKAGES}


def repro(command: list[str], device: torch.device) -> dict:
    """A run's repro.json: the commit, packages, machine, command and device it ran with."""

    def git(*args: str):
        try:
            done = subprocess.run(
                ["git", *args],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
                cwd=Path(__file__).parent,
            )
            return done.stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    status = git("status", "--porcelain")
    return {
        "git_sha": git("rev-parse", "HEAD"),
        "git_dirty": None if status is None else bool(status),
        "packages": package_versions(),
        "python": platform.python_version(),
        "cpu": _cpu_name(),
        "host": platform.node(),
        "pid": os.getpid(),
        "command": command,
        "torch_threads": 1,
        **describe_device(device),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """`workers` fresh worker processes (spawned: no state inherited from the command), each
    set up by `worker_init`: the runs', the datasets' and the study trials' pool."""
    return ProcessPoolExecutor(
        workers, mp_context=multiprocessing.get_context("spawn"), initializer=worker_init
    )


def worker_init() -> None:
    """A worker process: one BLAS thread, and it dies with the command."""
    os.environ["OMP_NUM_THREADS"] = "1"
    if sys.platform.startswith("linux"):  # die with the command, even when it is killed -9
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
