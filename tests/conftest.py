"""Shared test setup: warning filters, one torch thread, the reach-v3 task, the CLI runner."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml

from benchsuite.registry import TASKS


def pytest_configure(config):
    # benchsuite.tasks.metaworld silences this warning of the scripted experts at import, but
    # pytest resets the warning filters around each test; silence it for the whole session.
    config.addinivalue_line("filterwarnings", r"ignore:Constant\(s\) may be too high:UserWarning")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Unit tests run on one core (with OMP_NUM_THREADS=1): deterministic and comparable."""
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def reach():
    """reach-v3 and its (observation, action) spaces."""
    task = TASKS.get("reach-v3")
    env = task.make_env(0, 50)
    spaces = env.observation_space, env.action_space
    env.close()
    return task, spaces


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """`benchsuite ARGS` in a fresh process, one thread, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "benchsuite.cli", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        timeout=300,
        check=False,
    )


def run_suite(folder: Path, text: str) -> Path:
    """The results of the suite `text`, run into `folder` on one worker."""
    suite = folder / "suite.yaml"
    suite.write_text(text)
    done = run_cli("run", str(suite), "--results", str(folder), "--workers", "1")
    assert done.returncode == 0, done.stdout + done.stderr
    return folder / yaml.safe_load(text)["name"]


def flat(text: str) -> str:
    """The text with its line wrapping undone (rich wraps long messages)."""
    return " ".join(text.split())
