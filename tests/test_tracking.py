"""TensorBoard events: every run writes its curve and training log beside its CSVs, the same
numbers read back with TensorBoard's own reader; `--no-tensorboard` writes none."""

import csv
import math
import textwrap

import pytest
from conftest import run_cli
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

SUITE = textwrap.dedent("""\
    name: tb
    seeds: 1
    budget: {env_steps: 300, eval_every: 100, eval_episodes: 2, horizon: 60}
    tasks: [reach-v3]
    humans: {careful: {model: simulated}}
    algorithms:
    """)
PVP = "  pvp: {algo: pvp, learning_starts: 50, batch_size: 16, log_every: 50}\n"
BC = "  bc: {algo: bc, demo_steps: 100, updates_per_fit: 20}\n"


def _rows(path) -> list[dict]:
    return list(csv.DictReader(path.open()))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tracking")
    (folder / "tb.yaml").write_text(SUITE + PVP)
    done = run_cli("run", str(folder / "tb.yaml"), "--results", str(folder), "--workers", "1")
    assert done.returncode == 0, done.stdout + done.stderr
    (run,) = [path for path in (folder / "tb").iterdir() if path.is_dir()]
    return run


def test_the_events_hold_the_curve_and_the_training_log(run_dir):
    events = EventAccumulator(str(run_dir / "tensorboard"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"eval/success", "eval/return", "eval/human_steps", "train/td_loss"} <= tags
    for prefix, file in (("eval", "curve.csv"), ("train", "train.csv")):
        rows = _rows(run_dir / file)
        assert rows
        for column in rows[0]:
            if column == "env_steps" or all(row[column] == "" for row in rows):
                continue
            written = events.Scalars(f"{prefix}/{column}")
            expected = [(int(r["env_steps"]), float(r[column])) for r in rows if r[column] != ""]
            assert [event.step for event in written] == [step for step, _ in expected]
            for event, (_, value) in zip(written, expected, strict=True):
                assert math.isclose(event.value, value, rel_tol=1e-6, abs_tol=1e-7), column


def test_no_tensorboard_writes_no_events(tmp_path):
    (tmp_path / "tb.yaml").write_text(SUITE + BC)
    done = run_cli("run", str(tmp_path / "tb.yaml"), "--results", str(tmp_path), "--no-tensorboard")
    assert done.returncode == 0, done.stdout + done.stderr
    (run,) = [path for path in (tmp_path / "tb").iterdir() if path.is_dir()]
    assert (run / "curve.csv").is_file() and not (run / "tensorboard").exists()
