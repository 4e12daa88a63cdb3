"""Datasets of human interventions: collection into Minari's format, reading back every field,
recorded humans in suites (the same human samples for every algorithm, the content hash in
the run's hash), the data-quality figures, and clear errors for missing or corrupt data."""

import json
import textwrap
from itertools import groupby
from pathlib import Path

import h5py
import minari
import numpy as np
import pytest
from conftest import run_cli

from benchsuite.algorithms.imitation import INTERVENTION
from benchsuite.budget import Budget
from benchsuite.config import load_suite
from benchsuite.datasets.quality import quality
from benchsuite.datasets.recipe import DatasetRecipe
from benchsuite.datasets.store import DATASETS_VARIABLE, read_dataset, write_dataset
from benchsuite.humans.rules import make_rule
from benchsuite.humans.simulated import SimulatedHumanConfig
from benchsuite.metrics import compliance_figures
from benchsuite.plan import plan
from benchsuite.recording import RECORD_FIELDS, stored_name
from benchsuite.registry import TASKS
from benchsuite.runner.collect import collect, made_by
from benchsuite.tasks import env_spec
from benchsuite.training import train

BUDGET = Budget(env_steps=400, eval_every=200, eval_episodes=2, horizon=100)
HUMAN = {"model": "simulated", "epsilon": 0.2, "kappa": 0.3}
RECIPE = DatasetRecipe(algorithm={"algo": "pvp"}, human=HUMAN, seed=3)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """A datasets folder holding reach-v3/pvp-test-v0 (PVP with an imperfect human)."""
    folder = tmp_path_factory.mktemp("datasets")
    collect("reach-v3", "pvp-test-v0", RECIPE, BUDGET, folder)
    return folder


def test_a_recipe_records_the_rule_its_human_uses_on_the_task():
    """A human that names no rule records the task's: the datasets made before rules had a
    per-task default (rule: direction) still match their recipes, with the same hashes."""
    made = made_by(DatasetRecipe(), Budget(env_steps=10_000, eval_every=2_000), "reach-v3")
    assert made["human"] == SimulatedHumanConfig(rule="direction").model_dump(mode="json")


def test_a_collected_dataset_reloads_with_every_field_and_its_metadata(tmp_path, root):
    task = TASKS.get("reach-v3")
    human = {**HUMAN, "epsilon": 0.1}
    budget = Budget(env_steps=430, eval_every=200, eval_episodes=2, horizon=100)  # a cut episode
    _, result = train(task, {"algo": "pvp"}, human, budget, 5, record_episodes=True)
    metadata = {
        "description": "test",
        "task": "reach-v3",
        "algorithm": {"algo": "pvp"},
        "human": human,
        "seed": 5,
        "budget": budget.__dict__,
        "compliance": result.compliance,
    }
    written = write_dataset(
        "reach-v3/check-v0", result.recorded, env_spec(task), metadata, tmp_path
    )
    recording = read_dataset("reach-v3/check-v0", tmp_path)
    assert np.array_equal(written["obs"], recording["obs"])
    episodes = result.recorded
    assert len(recording) == budget.env_steps == sum(len(episode) for episode in episodes)
    for name, stored in (("obs", "observations"), ("actions", "actions")):
        expected = np.concatenate([getattr(e, stored)[: len(e)] for e in episodes])
        assert np.array_equal(recording[name], expected.astype(recording[name].dtype))
    expected_next = np.concatenate([e.observations[1:] for e in episodes])
    assert np.array_equal(recording["next_obs"], expected_next)
    assert np.array_equal(recording["rewards"], np.concatenate([e.rewards for e in episodes]))
    for name in RECORD_FIELDS:
        expected = np.concatenate([e.infos[stored_name(name)][1:] for e in episodes])
        assert np.array_equal(recording[name], expected), name
    # The step record gives back the run's own compliance figures (eq. 2 to 7).
    figures = compliance_figures(recording.arrays)
    for key in (
        "human_steps",
        "takeovers",
        "episodes",
        "epsilon_hat",
        "kappa_hat",
        "violations_discounted",
    ):
        assert figures[key] == pytest.approx(result.compliance[key]), key
    assert recording.human_steps == result.compliance["human_steps"] > 0
    # Each episode keeps its goal: replaying it gives the recorded first observation.
    env = task.make_env(0, BUDGET.horizon)
    obs, _ = env.reset(options={"goal": recording.goals[1]})
    start = int(np.flatnonzero(recording["episode_end"])[0]) + 1
    assert np.allclose(obs, recording["obs"][start])
    # The metadata, and Minari's own reader and env recovery.
    assert recording.metadata["human"] == human
    assert recording.metadata["seed"] == 5
    assert len(recording.metadata["content_hash"]) == 64
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
        dataset = minari.load_dataset("reach-v3/check-v0")
        assert dataset.total_steps == budget.env_steps
        assert dataset.recover_environment().unwrapped.task_name == "reach-v3"


def test_collecting_a_recipe_twice_gives_the_same_content(tmp_path, root):
    again = collect("reach-v3", "pvp-test-v0", RECIPE, BUDGET, tmp_path)
    assert (
        again.metadata["content_hash"]
        == read_dataset("reach-v3/pvp-test-v0", root).metadata["content_hash"]
    )


def test_algorithms_trained_on_one_dataset_receive_identical_human_samples(root, monkeypatch):
    monkeypatch.setenv(DATASETS_VARIABLE, str(root))
    task = TASKS.get("reach-v3")
    recorded = {"model": "dataset", "dataset": "pvp-test-v0"}
    recording = read_dataset("reach-v3/pvp-test-v0", root)
    rows = recording["takeover"]
    human_obs, human_actions = recording["obs"][rows], recording["actions"][rows]
    pvp, pvp_result = train(task, {"algo": "pvp"}, recorded, BUDGET, 0)
    reweight, _ = train(
        task,
        {"algo": "pvp_reweight", "ratio": {"mode": "fixed", "human_to_agent": 3.0}},
        recorded,
        BUDGET,
        1,
    )
    bc, bc_result = train(task, {"algo": "bc"}, recorded, BUDGET, 0)
    for model in (pvp, reweight):
        buffer = model.human_buffer._arrays
        assert len(model.human_buffer) == rows.sum()  # no online human: no new human rows
        assert np.array_equal(buffer["obs"][: rows.sum()], human_obs.astype(np.float32))
        assert np.array_equal(buffer["executed_action"][: rows.sum()], human_actions)
        assert np.array_equal(buffer["proposal"][: rows.sum()], recording["proposal"][rows])
        assert len(model.agent_buffer) == (~rows).sum() + BUDGET.env_steps
    labels = np.asarray(bc.data.labels)
    assert np.array_equal(
        np.stack(bc.data.obs)[labels == INTERVENTION], human_obs.astype(np.float32)
    )
    assert np.array_equal(np.stack(bc.data.actions)[labels == INTERVENTION], human_actions)
    # The dataset's human steps are the runs' human effort; online nobody stepped in.
    assert pvp_result.dataset_human_steps == recording.human_steps
    assert pvp_result.compliance["human_steps"] == 0
    assert pvp_result.compliance["violations_discounted"] is not None  # the judge still judged
    assert bc_result.env_steps == 0  # no online human to demonstrate: BC fits the dataset only


def test_a_recorded_human_can_continue_online_as_a_simulated_human(root, monkeypatch):
    monkeypatch.setenv(DATASETS_VARIABLE, str(root))
    recorded = {"model": "dataset", "dataset": "pvp-test-v0", "online": {"epsilon": 0.0}}
    model, result = train(TASKS.get("reach-v3"), {"algo": "pvp"}, recorded, BUDGET, 0)
    assert result.compliance["human_steps"] > 0
    assert len(model.human_buffer) == result.dataset_human_steps + result.compliance["human_steps"]


def test_the_quality_figures_match_the_arrays(root):
    task = TASKS.get("reach-v3")
    recording = read_dataset("reach-v3/pvp-test-v0", root)
    figures = quality(recording, task, agreement_tolerance=0.1, coverage_radius=0.2)
    takeover, ends = recording["takeover"], recording["episode_end"]
    assert figures["steps"] == 400 and figures["episodes"] == int(ends.sum())
    assert figures["intervention_rate"] == pytest.approx(takeover.mean())
    assert figures["takeovers"] == int(recording["takeover_start"].sum())
    episodes = np.split(takeover, np.flatnonzero(ends)[:-1] + 1)
    lengths = [len(list(group)) for episode in episodes for flag, group in groupby(episode) if flag]
    assert figures["takeover_length_mean"] == pytest.approx(np.mean(lengths))
    assert figures["takeover_length_max"] == max(lengths)
    advisor, rule = task.make_advisor(), make_rule("direction")
    human_rows = np.flatnonzero(takeover)
    bad = [rule.violates(recording["actions"][i], advisor(recording["obs"][i])) for i in human_rows]
    assert figures["human_violation_share"] == pytest.approx(np.mean(bad))
    assert 0.1 < figures["human_violation_share"] < 0.35  # the human's epsilon is 0.2
    gaps = [
        np.abs(recording["actions"][i] - advisor(recording["obs"][i]).action).max()
        for i in human_rows
    ]
    assert figures["expert_agreement"] == pytest.approx(np.mean(np.array(gaps) <= 0.1))
    assert figures["agent_violation_share"] == pytest.approx(recording["agent_violation"].mean())
    assert figures["episode_success"] == pytest.approx(recording["is_success"][ends].mean())
    goals = np.array(recording.goals)
    reference = task.eval_goals(50)
    nearest = [min(np.linalg.norm(goal - played) for played in goals) for goal in reference]
    assert figures["goal_coverage"] == pytest.approx(np.mean(np.array(nearest) <= 0.2))
    assert figures["nearest_goal_mean"] == pytest.approx(np.mean(nearest))


def _suite(tmp_path: Path, recipe: bool = True, human: str = "pvp-test-v0") -> Path:
    datasets = (
        "datasets:\n  pvp-test-v0: {algorithm: {algo: pvp}, human: {epsilon: 0.2, kappa: 0.3}}\n"
        if recipe
        else ""
    )
    path = tmp_path / "shared.yaml"
    path.write_text(
        textwrap.dedent(f"""\
        name: shared
        seeds: 1
        budget: {{env_steps: 300, eval_every: 150, eval_episodes: 2, horizon: 100}}
        tasks: [reach-v3]
        humans:
          recorded: {{model: dataset, dataset: {human}}}
        algorithms:
          pvp: {{algo: pvp}}
          bc: {{algo: bc}}
        """)
        + datasets
    )
    return path


def test_a_suite_collects_its_missing_datasets_then_trains_every_algorithm_on_them(tmp_path):
    suite = _suite(tmp_path)
    done = run_cli("run", str(suite), "--workers", "2", "--results", str(tmp_path / "r"))
    assert done.returncode == 0, done.stderr + done.stdout
    assert "collected reach-v3/pvp-test-v0" in done.stdout
    recording = read_dataset("reach-v3/pvp-test-v0", tmp_path / "r" / "datasets")
    summaries = [
        json.loads(p.read_text()) for p in (tmp_path / "r" / "shared").glob("*/summary.json")
    ]
    assert {s["algorithm_label"] for s in summaries} == {"pvp", "bc"}
    for summary in summaries:
        assert summary["status"] == "done"
        assert summary["dataset_human_steps"] == recording.human_steps
        assert summary["human_steps"] == 0  # no online human
        assert summary["total_human_steps"] == recording.human_steps
    again = run_cli("run", str(suite), "--results", str(tmp_path / "r"))
    assert again.returncode == 0 and "0 to run" in again.stdout  # nothing collected or redone


def test_the_run_hash_covers_the_datasets_content(tmp_path, monkeypatch):
    monkeypatch.setenv(DATASETS_VARIABLE, str(tmp_path))
    suite = load_suite(_suite(tmp_path))
    collect("reach-v3", "pvp-test-v0", suite.datasets["pvp-test-v0"], BUDGET, tmp_path)
    first = {run.run_id for run in plan(suite)}
    assert first == {run.run_id for run in plan(suite)}
    other = suite.datasets["pvp-test-v0"].model_copy(update={"seed": 9})
    collect("reach-v3", "pvp-test-v0", other, BUDGET, tmp_path, force=True)
    assert first.isdisjoint(run.run_id for run in plan(suite))


def test_a_missing_dataset_is_a_clear_error(tmp_path):
    suite = _suite(tmp_path, recipe=False, human="absent-v0")
    for args in (
        ("run", str(suite), "--results", str(tmp_path)),
        ("dataset", "inspect", "reach-v3/absent-v0", "--results", str(tmp_path)),
    ):
        done = run_cli(*args)
        assert done.returncode == 2, done.stdout + done.stderr
        assert "absent-v0" in done.stderr and "Traceback" not in done.stderr
        assert "benchsuite collect" in " ".join(done.stderr.split())


def test_a_corrupt_dataset_is_a_clear_error(tmp_path, root):
    collect("reach-v3", "pvp-test-v0", RECIPE, BUDGET, tmp_path)
    data = tmp_path / "reach-v3" / "pvp-test-v0" / "data" / "main_data.hdf5"
    inspect = ("dataset", "inspect", "reach-v3/pvp-test-v0")
    with h5py.File(data, "a") as file:
        file["episode_0"]["rewards"][3] += 1.0
    changed = _cli_with_datasets(tmp_path, *inspect)
    assert changed.returncode == 2
    assert "corrupt" in changed.stderr and "Traceback" not in changed.stderr
    data.write_bytes(b"not hdf5")
    unreadable = _cli_with_datasets(tmp_path, *inspect)
    assert unreadable.returncode == 2 and "unreadable" in unreadable.stderr
    assert "Traceback" not in unreadable.stderr


def _cli_with_datasets(folder: Path, *args: str):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(DATASETS_VARIABLE, str(folder))
        return run_cli(*args)


def test_bad_dataset_entries_in_a_suite_name_file_line_and_field(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        textwrap.dedent("""\
        name: bad
        seeds: 1
        budget: {env_steps: 300, eval_every: 150}
        tasks: [reach-v3]
        humans:
          recorded: {model: dataset, dataset: no_version}
        algorithms:
          pvp: {algo: pvp}
        datasets:
          pvp-v0: {algorithm: {algo: pvq}, human: {epsilon: 2.0}}
          td3-v0: {algorithm: {algo: td3}}
        """)
    )
    done = run_cli("validate", str(path))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    text = " ".join(done.stderr.split())
    assert f"{path}:6: humans.recorded.dataset" in text
    assert f"{path}:10: datasets.pvp-v0.algorithm.algo: unknown algorithm 'pvq'" in text
    assert "datasets.pvp-v0.human.epsilon" in text
    assert f"{path}:11: datasets.td3-v0.algorithm: td3 uses no human" in text


def test_an_existing_dataset_made_by_another_recipe_or_a_pinned_hash_that_differs_is_an_error(
    tmp_path,
):
    suite = _suite(tmp_path)
    other = DatasetRecipe(algorithm={"algo": "pvp"}, human={"epsilon": 0.2, "kappa": 0.3}, seed=4)
    budget = Budget(env_steps=300, eval_every=150, eval_episodes=2, horizon=100)
    collect("reach-v3", "pvp-test-v0", other, budget, tmp_path / "datasets")
    done = run_cli("run", str(suite), "--results", str(tmp_path))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "made by another recipe" in done.stderr and "seed" in done.stderr
    pinned = suite.read_text().replace(
        "dataset: pvp-test-v0}", "dataset: pvp-test-v0, content_hash: " + "ab" * 32 + "}"
    )
    suite.write_text(pinned.split("datasets:")[0])  # no recipe: the dataset as it is
    done = run_cli("run", str(suite), "--results", str(tmp_path))
    assert done.returncode == 2 and "the suite pins" in done.stderr, done.stderr


def test_the_collect_and_dataset_commands(tmp_path):
    collect_args = [
        "collect",
        "--task",
        "reach-v3",
        "--name",
        "cli-v0",
        "--human",
        "{epsilon: 0.1, kappa: 0.2}",
        "--env-steps",
        "300",
        "--eval-every",
        "150",
        "--eval-episodes",
        "2",
        "--horizon",
        "100",
        "--results",
        str(tmp_path),
    ]
    done = run_cli(*collect_args)
    assert done.returncode == 0, done.stderr
    assert "data quality of reach-v3/cli-v0" in done.stdout and "goal_coverage" in done.stdout
    listed = json.loads(run_cli("dataset", "list", "--results", str(tmp_path), "--json").stdout)
    assert listed["reach-v3/cli-v0"]["human"]["epsilon"] == 0.1
    inspected = run_cli(
        "dataset", "inspect", "reach-v3/cli-v0", "--results", str(tmp_path), "--json"
    )
    report = json.loads(inspected.stdout)
    assert report["quality"]["steps"] == 300
    assert report["collection"]["bound_holds"] in (True, False)
    again = run_cli(*collect_args)
    assert again.returncode == 2 and "already exists" in again.stderr
    negative = run_cli("dataset", "inspect", "reach-v3/cli-v0", "--radius", "-1")
    assert negative.returncode == 2 and "--radius: must be a number above 0" in negative.stderr
    for flag, value, message in (
        ("--human", "{epsilon: 3}", "collect.human.epsilon"),
        ("--name", "no_version", "expected words and dashes, then -vN"),
        ("--algorithm", "{algo: td3}", "td3 uses no human"),
    ):
        args = [*collect_args, "--algorithm", "{algo: pvp}"]
        args[args.index(flag) + 1] = value
        bad = run_cli(*args)
        assert bad.returncode == 2 and message in " ".join(bad.stderr.split()), bad.stderr
        assert "Traceback" not in bad.stderr
