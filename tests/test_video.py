"""Videos of episodes (benchsuite/video.py): `evaluate RUN --video` renders a saved policy
alone, `dataset replay ID --video` a dataset's episodes open loop, each frame marked with who
was in control; without a backend that renders, bad input naming the packages to install."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import flat, run_cli
from test_judge import make_dataset

from benchsuite.datasets.store import Dataset
from benchsuite.errors import BadInput
from benchsuite.tasks.base import Task
from benchsuite.video import (
    AGENT_COLOUR,
    HUMAN_COLOUR,
    border_width,
    find_backend,
    parse_size,
    stamp,
)

SUITE = """\
name: v
seeds: 1
budget: {env_steps: 100, eval_every: 100, eval_episodes: 1, horizon: 24}
tasks: [reach-v3]
humans:
  careful: {model: simulated}
algorithms:
  pvp: {algo: pvp, learning_starts: 50, batch_size: 16}
"""
SIZE = (160, 120)

needs_rendering = pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") is None
    and not os.environ.get("BENCHSUITE_REQUIRE_RENDERING")  # CI (.ci/run) fails instead
    and find_backend() is None,
    reason="no offscreen rendering backend here: install EGL (libegl1 libgl1-mesa-dri) or "
    "OSMesa (libosmesa6), as .ci/run does",
)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> tuple[Path, Dataset]:
    """(a results folder, its dataset of 150 steps: a perfect human over a stand-in agent)."""
    results = tmp_path_factory.mktemp("replay")
    human = {"epsilon": 0.0, "kappa": 0.0}
    return results, make_dataset(results / "datasets", "mix-v0", human, 150)


def frames_of(path: Path) -> list[np.ndarray]:
    import imageio.v2 as imageio

    with imageio.get_reader(path) as reader:
        return [np.asarray(frame) for frame in reader]


def border(frame: np.ndarray) -> np.ndarray:
    """The mean colour of the middle of the frame's left border."""
    height = frame.shape[0]
    edge = border_width((frame.shape[1], height))
    return frame[height // 3 : 2 * height // 3, 1 : edge - 1].reshape(-1, 3).mean(axis=0)


def near(colour: np.ndarray, expected: tuple[int, int, int]) -> bool:
    return bool(np.abs(colour - np.array(expected)).max() < 40)  # H.264 shifts colours a little


@needs_rendering
def test_a_saved_policy_renders_alone_to_a_video(tmp_path):
    (tmp_path / "v.yaml").write_text(SUITE)
    done = run_cli("run", str(tmp_path / "v.yaml"), "--results", str(tmp_path), "--workers", "1")
    assert done.returncode == 0, done.stdout + done.stderr
    (run,) = (path for path in (tmp_path / "v").iterdir() if path.is_dir())
    video = tmp_path / "out" / "policy.mp4"
    shown = run_cli(
        *("evaluate", str(run), "--video", str(video), "--video-size", "160x120"),
        *("--frame-every", "2", "--no-until-success", "--json"),
    )
    assert shown.returncode == 0, shown.stdout + shown.stderr
    report = json.loads(shown.stdout)
    assert report["frames"] == 12 and report["per_episode"][0]["steps"] == 24
    frames = frames_of(video)
    assert len(frames) == 12 and frames[0].shape == (SIZE[1], SIZE[0], 3)
    assert all(near(border(frame), AGENT_COLOUR) for frame in frames)


@needs_rendering
def test_a_dataset_replays_open_loop_with_the_human_marked(dataset, tmp_path):
    results, recording = dataset
    video = tmp_path / "replay.mp4"
    shown = run_cli(
        *("dataset", "replay", recording.id, "--results", str(results), "--json"),
        *("--video", str(video), "--video-size", "160x120", "--frame-every", "10"),
    )
    assert shown.returncode == 0, shown.stdout + shown.stderr
    report = json.loads(shown.stdout)
    assert report["max_drift"] < 1e-6  # MuJoCo is deterministic: the replay is the recording
    frames = frames_of(video)
    assert len(frames) == report["frames"] == 10 and frames[0].shape == (SIZE[1], SIZE[0], 3)
    human = recording["takeover"][0:100:10]  # the rendered steps 1, 11, 21, ...
    assert human.any() and not human.all(), "the test needs frames of both"
    for frame, by_human in zip(frames, human, strict=True):
        assert near(border(frame), HUMAN_COLOUR if by_human else AGENT_COLOUR)


def test_the_replay_without_a_video_reports_the_drift_alone(dataset):
    results, recording = dataset
    shown = run_cli("dataset", "replay", recording.id, "--results", str(results), "--episodes", "2")
    assert shown.returncode == 0, shown.stdout + shown.stderr
    assert "2 episodes replayed open loop, 150 steps" in flat(shown.stdout)


@pytest.mark.parametrize(
    "environment",
    [{"MUJOCO_GL": "unknown"}, {"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/none"}],
    ids=["unknown backend", "egl without its library"],
)
def test_without_a_backend_it_is_bad_input_naming_the_packages(dataset, tmp_path, environment):
    results, recording = dataset
    command = ["dataset", "replay", recording.id, "--results", str(results)]
    shown = subprocess.run(
        [sys.executable, "-m", "benchsuite.cli", *command, "--video", str(tmp_path / "no.mp4")],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1", **environment},
        timeout=120,
        check=False,
    )
    assert shown.returncode == 2, shown.stdout + shown.stderr
    assert "libosmesa6" in flat(shown.stderr) and "libgl1-mesa-dri" in flat(shown.stderr)
    assert "Traceback" not in shown.stderr and "Exception ignored" not in shown.stderr
    assert not (tmp_path / "no.mp4").exists()


def test_a_stamp_marks_the_border_and_labels_the_frame():
    frame = np.full((120, 160, 3), 128, dtype=np.uint8)
    human = stamp(frame, True, "ep 1 | step 3 | human")
    assert near(border(human), HUMAN_COLOUR) and near(border(stamp(frame, False, "")), AGENT_COLOUR)
    edge = border_width(SIZE)
    label = human[edge : edge + 12, edge : SIZE[0] - edge]
    assert (label > 200).any() and (label == 0).any()  # white text on black
    assert (frame == 128).all()  # the frame itself is left as it was


def test_sizes_must_be_even_and_a_task_may_not_render():
    assert parse_size("320x240") == (320, 240)
    for text in ("321x240", "320", "10x10"):
        with pytest.raises(BadInput, match="video size"):
            parse_size(text)

    class Plain(Task):
        name, family, default_horizon = "plain", "test", 10
        make_env = eval_goals = make_expert = None  # type: ignore[assignment]

    with pytest.raises(BadInput, match="cannot render"):
        Plain().make_render_env(0, None, SIZE)
