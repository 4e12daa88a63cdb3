"""MetaDrive's safe driving task (the `metadrive` extra): the env, its offline start, the PPO
expert, the simulated driver's epsilon and kappa, and a tiny PVP run through the runner."""

import csv
import importlib.metadata
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import flat, run_cli

from benchsuite.config import load_suite
from benchsuite.errors import BadInput
from benchsuite.evaluation import evaluate, evaluation_env, run_episode
from benchsuite.inspection import inspect_human
from benchsuite.registry import TASKS
from benchsuite.tasks.metadrive import EVAL_START, TRAINING_SCENARIOS
from benchsuite.tasks.metadrive.env import WITHOUT_VEHICLES

TASK = TASKS.get("metadrive-safe-v0")
needs_metadrive = pytest.mark.skipif(
    TASK.unavailable() is not None, reason=f"{TASK.unavailable()} (make install installs it)"
)


def _python(code: str) -> subprocess.CompletedProcess:
    """`code` in a fresh interpreter (MetaDrive allows one engine per process)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@needs_metadrive
def test_the_task_makes_steps_and_evaluates():
    env = TASK.make_env(seed=3, horizon=30)
    assert env.observation_space.shape == (275,) and env.action_space.shape == (2,)
    try:
        obs, info = env.reset(seed=3)
        first_scenario = env.goal
        assert first_scenario in TRAINING_SCENARIOS and info["scenario"] == first_scenario
        assert obs.shape == (275,) and env.observation_space.contains(obs)
        trace, terminated, truncated = [obs], False, False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.3]))
            trace.append(obs)
            assert isinstance(reward, float) and {"success", "is_success", "cost"} <= set(info)
        assert truncated and len(trace) == 31  # straight ahead, slowly: the horizon ends it
        assert info["total_cost"] == 0.0 and not info["is_success"]
        # the same seed replays the same scenario, step for step
        again, _ = env.reset(seed=3)
        assert env.goal == first_scenario and np.array_equal(again, trace[0])
        assert np.array_equal(env.step(np.array([0.0, 0.3]))[0], trace[1])
        env.reset(options={"goal": EVAL_START + 7})
        assert env.goal == EVAL_START + 7
    finally:
        env.close()
    assert TASK.eval_goals(3) == [1000, 1001, 1002]
    assert not set(TASK.eval_goals(50)) & set(TRAINING_SCENARIOS)  # held out
    episodes = evaluate(lambda obs: np.array([0.0, 1.0]), TASK, 2, horizon=40)
    assert [e.length for e in episodes] == [40, 40]  # full throttle, straight: not yet off road
    # a run reuses one evaluation env (one simulator process): each evaluation's seeded reset
    # starts a new engine in it, which replays a new process's episodes bit for bit
    steer = lambda obs: np.array([np.tanh(obs[:20].sum() - 10.0), 0.8])  # noqa: E731
    fresh = evaluate(steer, TASK, 2, horizon=40)
    env = evaluation_env(TASK, horizon=40)
    try:
        env.reset(seed=5)
        reused = [evaluate(steer, TASK, 2, 40, env=env) for _ in range(2)]
    finally:
        env.close()
    assert reused[0] == reused[1] == fresh
    with pytest.raises(ValueError, match="expected a MetaDrive seed in range"):
        TASK.make_env(0).reset(options={"goal": 5})


@needs_metadrive
def test_it_runs_offline_and_leaves_the_installed_package_untouched():
    done = _python(
        """
        import pathlib, socket, urllib.request
        import metadrive.engine.base_engine as engine
        def refuse(*args, **kwargs):
            raise RuntimeError("network access")
        socket.socket.connect = urllib.request.urlretrieve = engine.pull_asset = refuse
        import metadrive
        assets = pathlib.Path(metadrive.__file__).parent / "assets"
        before = assets.exists()
        from benchsuite.registry import TASKS
        from benchsuite.tasks.metadrive.simulator import make_simulator
        simulator = make_simulator(TASKS.get("metadrive-safe-v0").config)
        obs, _ = simulator.reset(seed=100)
        for _ in range(5):
            simulator.step([0.0, 0.5])
        simulator.close()
        print(obs.shape, before == assets.exists())
        """
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[-2] == "(275,) True"


@needs_metadrive
def test_the_expert_is_metadrive_s_own_ppo_expert():
    """advise(obs) from the stored observation equals MetaDrive's expert(vehicle) (clipped to
    the action box), which reads the running simulator."""
    done = _python(
        """
        import numpy as np
        from metadrive.examples.ppo_expert.numpy_expert import expert
        from benchsuite.registry import TASKS
        from benchsuite.tasks.metadrive.expert import advise
        from benchsuite.tasks.metadrive.simulator import make_simulator
        simulator = make_simulator(TASKS.get("metadrive-safe-v0").config)
        obs, _ = simulator.reset(seed=1000)
        gaps = []
        for _ in range(100):
            advice = advise(obs)
            theirs = np.clip(expert(simulator.agent, deterministic=True), -1, 1)
            gaps.append(np.abs(advice.action - theirs).max())
            obs = simulator.step(advice.action)[0]
        simulator.close()
        print(max(gaps))
        """
    )
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.split("\n")[-2]) < 1e-5


@needs_metadrive
def test_the_expert_drives_a_scenario_to_its_destination():
    env = TASK.make_env(seed=0)
    try:
        episode = run_episode(env, TASK.make_expert(), goal=EVAL_START + 1)  # a clean drive
    finally:
        env.close()
    assert episode.success and episode.cost == 0.0
    assert 200 < episode.steps_to_success == episode.length < 1500


@needs_metadrive
@pytest.mark.parametrize(("epsilon", "kappa"), [(0.0, 0.0), (0.2, 0.3)])
def test_the_simulated_driver_s_epsilon_hat_and_kappa_hat_match_its_settings(epsilon, kappa):
    report = inspect_human(
        TASK, {"epsilon": epsilon, "kappa": kappa}, agent="random", steps=1500, horizon=300
    )
    assert report["human"]["rule"] == "density"  # the PVP reference's trigger, by default
    assert report["human"]["threshold"] is None  # density 0.05
    # a uniform random proposal is below the expert's density 0.05 nearly always
    assert report["intervention_rate"] == pytest.approx((1 - kappa) * 0.99, abs=0.05)
    assert report["epsilon_hat"] == pytest.approx(epsilon, abs=0.04)
    assert report["kappa_hat"] == pytest.approx(kappa, abs=0.05)
    assert report["unrealised_mistakes"] == 0


@needs_metadrive
def test_a_tiny_pvp_run_completes_with_the_cost_beside_the_violations(tmp_path):
    suite = {
        "name": "md",
        "seeds": 1,
        "budget": {"env_steps": 300, "eval_every": 150, "eval_episodes": 1, "horizon": 100},
        "tasks": ["metadrive-safe-v0"],
        "humans": {"imperfect": {"model": "simulated", "epsilon": 0.05, "kappa": 0.1}},
        "algorithms": {"pvp": {"algo": "pvp"}},
    }
    path = tmp_path / "md.yaml"
    path.write_text(yaml.safe_dump(suite))
    done = run_cli("run", str(path), "--results", str(tmp_path / "results"), "--workers", "1")
    assert done.returncode == 0, done.stdout + done.stderr
    (run,) = (p for p in (tmp_path / "results" / "md").iterdir() if p.is_dir())
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "done" and summary["env_steps"] == 300
    assert yaml.safe_load((run / "spec.yaml").read_text())["human"]["rule"] == "density"
    assert summary["human_steps"] > 0 and summary["violations_discounted"] is not None
    curve = list(csv.DictReader((run / "curve.csv").open()))
    assert summary["eval_cost"] == float(curve[-1]["cost"])
    assert summary["train_cost"] is not None
    report = run_cli("report", str(tmp_path / "results" / "md"))
    assert report.returncode == 0, report.stderr
    lines = (tmp_path / "results" / "md" / "report" / "report.md").read_text().splitlines()
    header = next(line for line in lines if line.startswith("| algorithm"))
    assert "| S | eq.7 held | eq.7 held (discounted) | cost (train) | cost (eval) |" in header


@needs_metadrive
def test_the_lidar_task_observes_the_values_without_the_nearest_vehicles():
    """metadrive-safe-lidar-v0 (PVP4Real's observation) plays the same scenario as
    metadrive-safe-v0 and observes its 275 values less the 16 of the nearest vehicles."""
    lidar = TASKS.get("metadrive-safe-lidar-v0")
    full_env, lidar_env = TASK.make_env(seed=0), lidar.make_env(seed=0)
    assert lidar_env.observation_space.shape == (len(WITHOUT_VEHICLES),) == (259,)
    try:
        full, _ = full_env.reset(seed=0, options={"goal": EVAL_START})
        seen, _ = lidar_env.reset(seed=0, options={"goal": EVAL_START})
        for _ in range(30):
            np.testing.assert_allclose(seen, full[WITHOUT_VEHICLES], atol=1e-6)
            full = full_env.step(np.array([0.1, 0.6]))[0]
            seen = lidar_env.step(np.array([0.1, 0.6]))[0]
    finally:
        full_env.close()
        lidar_env.close()


def _refused(tmp_path, task: str, human: str) -> tuple[Path, str]:
    """A one-task suite with that human, validated: it must be a file error (exit 2, no
    traceback); its path and the error's text."""
    path = tmp_path / "bad.yaml"
    path.write_text(
        "name: bad\nseeds: 1\nbudget: {env_steps: 10, eval_every: 5, eval_episodes: 1}\n"
        f"tasks: [{task}]\nhumans:\n  h: {human}\nalgorithms:\n  pvp: {{algo: pvp}}\n"
    )
    done = run_cli("validate", str(path))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    return path, flat(done.stderr)


@needs_metadrive
def test_the_lidar_task_s_human_needs_an_expert_that_reads_its_observation(tmp_path):
    path, error = _refused(tmp_path, "metadrive-safe-lidar-v0", "{model: simulated}")
    assert (
        f"{path}:6: humans.h: metadrive-safe-lidar-v0 observes 259 values; MetaDrive's expert "
        "reads 275: give the human an expert that reads 259 (expert: {checkpoint: PATH})" in error
    )


@needs_metadrive
def test_a_rule_that_cannot_judge_driving_is_a_file_error(tmp_path):
    path, error = _refused(tmp_path, "metadrive-safe-v0", "{model: simulated, rule: direction}")
    assert (
        f"{path}:6: humans.h: rule 'direction' cannot judge the actions of metadrive-safe-v0; "
        "rules for metadrive tasks: density, gap_linf, gap_l2" in error
    )


def test_without_the_extra_the_task_says_how_to_install_it(monkeypatch, tmp_path):
    def not_installed(name: str):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", not_installed)
    hint = (
        "task metadrive-safe-v0 needs MetaDrive, which is not installed: "
        "pip install 'benchsuite[metadrive]'"
    )
    assert TASK.unavailable() == hint
    with pytest.raises(BadInput, match=re.escape(hint)):
        TASK.make_env(0)
    with pytest.raises(BadInput, match=re.escape(hint)):
        load_suite("suites/metadrive.yaml")


@needs_metadrive
def test_the_shipped_suite_is_valid():
    assert run_cli("validate", str(Path("suites/metadrive.yaml"))).returncode == 0
