"""`benchsuite evaluate RUN_DIR`: a finished run's saved policy plays its fixed goals again
and gets the run's final evaluation figures."""

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import flat, run_cli, run_suite

from benchsuite.saved import evaluate_saved

SUITE = """\
name: e
seeds: 1
budget: {env_steps: 200, eval_every: 100, eval_episodes: 3, horizon: 60}
tasks: [reach-v3]
humans:
  careful: {model: simulated}
algorithms:
  pvp: {algo: pvp, learning_starts: 50, batch_size: 16}
  bc: {algo: bc, demo_steps: 100, updates_per_fit: 50}
  expert: {algo: expert}
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    results = run_suite(tmp_path_factory.mktemp("evaluate"), SUITE)
    return sorted(path for path in results.iterdir() if path.is_dir())


def test_a_saved_policy_gets_its_runs_final_evaluation(runs):
    assert len(runs) == 3
    for run in runs:
        evaluated = run_cli("evaluate", str(run), "--json")
        assert evaluated.returncode == 0, evaluated.stderr
        report = json.loads(evaluated.stdout)
        summary = json.loads((run / "summary.json").read_text())
        last = list(csv.DictReader((run / "curve.csv").open()))[-1]
        assert report["episodes"] == 3 and report["success"] == summary["final_success"]
        assert report["return"] == pytest.approx(float(last["return"]), rel=1e-12)
        assert report["run_final_success"] == summary["final_success"]


def test_until_success_plays_fewer_steps_for_the_same_success(runs):
    (expert,) = [run for run in runs if ".expert." in run.name]
    full, _ = evaluate_saved(expert, until_success=False)
    short, _ = evaluate_saved(expert, until_success=True)
    assert [e.success for e in full] == [e.success for e in short]
    assert any(e.success for e in full)
    assert sum(e.length for e in short) < sum(e.length for e in full) == 3 * 60


def test_a_folder_without_a_policy_is_bad_input(runs, tmp_path):
    copy = tmp_path / runs[0].name
    shutil.copytree(runs[0], copy, ignore=shutil.ignore_patterns("model.*"))
    done = run_cli("evaluate", str(copy))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "no saved policy (model.pt or model.zip)" in flat(done.stderr)
    done = run_cli("evaluate", str(tmp_path))
    assert done.returncode == 2 and "not a run folder (it has no spec.yaml)" in flat(done.stderr)


def test_train_goals_are_the_first_goals_of_a_training_env_seeded_like_the_run(runs, reach):
    from benchsuite.evaluation import run_episode
    from benchsuite.saved import load_policy

    (bc,) = [run for run in runs if ".bc." in run.name]
    task, _ = reach
    env = task.make_env(0, 60)  # the run's seed and horizon
    drawn = []
    for _ in range(3):
        env.reset()
        drawn.append(env.goal.copy())
    fixed = task.eval_goals(3)
    assert not any(np.allclose(goal, other) for goal in drawn for other in fixed)
    policy = load_policy(bc)[0]
    env = task.make_env(0, 60)
    expected = [run_episode(env, policy.act, goal) for goal in drawn]
    played, _ = evaluate_saved(bc, goals="train", until_success=False)
    assert played == expected
    assert played != evaluate_saved(bc, until_success=False)[0]
    shown = run_cli("evaluate", str(bc), "--goals", "train", "--json")
    assert shown.returncode == 0, shown.stderr
    report = json.loads(shown.stdout)
    assert report["goals"] == "train" and report["episodes"] == 3


def test_a_saved_policy_stands_in_as_the_agent_a_human_is_inspected_over(runs):
    """`human inspect --agent-run RUN`: the human over a run's saved policy. The expert's
    saved policy is the human's own expert: never taken over."""
    (expert,) = [run for run in runs if ".expert." in run.name]
    done = run_cli(
        "human", "inspect", "--task", "reach-v3", "--agent-run", str(expert), "--steps", "120",
        "--horizon", "60", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["agent"] == f"run {expert}" and report["steps"] == 120
    assert report["intervention_rate"] == 0.0
    other = run_cli("human", "inspect", "--task", "push-v3", "--agent-run", str(expert))
    assert other.returncode == 2 and "Traceback" not in other.stderr
    assert f"--agent-run {expert}: a run on reach-v3, not on push-v3" in flat(other.stderr)
