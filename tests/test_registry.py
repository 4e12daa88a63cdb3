"""The registry: decorators, `add`, lookups with close matches, and entry-point plugins from a
real installed distribution (tests/plugin_pkg, installed into a temporary directory)."""

import csv
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from metaworld.env_dict import ALL_V3_ENVIRONMENTS

from benchsuite.algorithms import Algorithm
from benchsuite.errors import BadInput, UnknownName
from benchsuite.registry import ALGORITHMS, HUMANS, TASKS, Registry

PLUGIN_SOURCE = Path(__file__).parent / "plugin_pkg"
PLUGIN_DIST = "benchsuite-example-plugin"


def _part(name: str) -> SimpleNamespace:
    return SimpleNamespace(name=name)


@pytest.fixture
def widgets() -> Registry:
    return Registry("widget", "benchsuite.test_widgets", lambda widget: widget.name)


def test_an_entry_states_its_name_and_the_decorator_and_add_file_it(widgets):
    @widgets.register
    class Gear:
        name = "gear"

    sprocket = _part("sprocket")
    widgets.add(sprocket)

    assert widgets.names() == ["gear", "sprocket"]
    assert widgets.get("gear") is Gear  # the decorator hands the class back unchanged
    assert widgets.get("sprocket") is sprocket
    assert "gear" in widgets and "cog" not in widgets
    assert list(widgets) == ["gear", "sprocket"]
    assert widgets.origin("gear") == "benchsuite"


def test_the_builtin_registries_read_each_name_where_it_is_stated():
    for name in ALGORITHMS:
        assert ALGORITHMS.get(name).Config.model_fields["algo"].default == name
    for name in HUMANS:
        assert HUMANS.get(name).Config.model_fields["model"].default == name
    assert all(TASKS.get(name).name == name for name in TASKS)


def test_same_object_twice_is_fine_a_different_one_raises(widgets):
    gear = _part("gear")
    widgets.add(gear)
    widgets.add(gear)
    assert widgets.get("gear") is gear

    with pytest.raises(ValueError, match="registered twice"):
        widgets.add(_part("gear"), origin="some-plugin")
    with pytest.raises(ValueError, match="registered twice"):

        @widgets.register
        class OtherGear:
            name = "gear"

    assert widgets.get("gear") is gear


def test_unknown_name_suggests_close_matches(widgets):
    for name in ("sprocket", "spring", "gear"):
        widgets.add(_part(name))

    with pytest.raises(UnknownName) as caught:
        widgets.get("sprokcet")
    error = caught.value
    assert isinstance(error, BadInput) and isinstance(error, KeyError)
    assert "did you mean" in str(error)
    assert "'sprocket'" in str(error)
    assert "gear" not in str(error)
    assert error.close[0] == "sprocket"
    assert str(error).startswith("unknown widget 'sprokcet'")  # not quoted as a KeyError


def test_unknown_name_without_close_match_lists_known_names(widgets):
    for name in ("sprocket", "spring", "gear"):
        widgets.add(_part(name))

    with pytest.raises(BadInput) as caught:
        widgets.get("zzzzzz")
    message = str(caught.value)
    assert "did you mean" not in message
    assert "known widgets: gear, spring, sprocket" in message


def test_unknown_name_in_an_empty_or_long_registry(widgets):
    with pytest.raises(UnknownName, match=r"none registered"):
        widgets.get("gear")

    for i in range(20):
        widgets.add(_part(f"part{i:02d}"))
    with pytest.raises(UnknownName) as caught:
        widgets.get("zzzzzz")
    message = str(caught.value)
    assert "part00" in message and "part11" in message and "part12" not in message
    assert message.endswith(", ...")


def test_builtin_tasks_are_the_50_metaworld_v3_tasks_and_metadrive_s_safe_driving():
    names = TASKS.names()
    assert len(names) == 52
    assert set(names) == {*ALL_V3_ENVIRONMENTS, "metadrive-safe-v0", "metadrive-safe-lidar-v0"}
    assert all(TASKS.origin(name) == "benchsuite" for name in names)
    assert TASKS.get("reach-v3").name == "reach-v3"
    with pytest.raises(UnknownName, match="did you mean 'reach-v3'"):
        TASKS.get("rech-v3")


# --- an entry-point plugin from a real installed distribution ---------------------------------


def _leftovers(source: Path) -> list[Path]:
    return [*source.glob("build"), *source.glob("**/*.egg-info"), *source.glob("dist")]


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory) -> Path:
    """Installs a copy of tests/plugin_pkg into a fresh directory; returns that directory."""
    before = _leftovers(PLUGIN_SOURCE)
    root = tmp_path_factory.mktemp("plugin")
    copy = root / "plugin_pkg"
    shutil.copytree(
        PLUGIN_SOURCE, copy, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    )
    site = root / "site"
    subprocess.run(
        [
            sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
            "--no-build-isolation", "--no-cache-dir", "--disable-pip-version-check",
            "--target", str(site), str(copy),
        ],
        check=True,
        capture_output=True,
        text=True,
    )  # fmt: skip
    assert _leftovers(PLUGIN_SOURCE) == before == []
    assert list(site.glob("benchsuite_example_plugin-*.dist-info"))
    return site


def _run_with_plugin(site: Path | None, args: list[str]) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    paths = [str(site)] if site is not None else []
    paths += [path for path in env.get("PYTHONPATH", "").split(os.pathsep) if path]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=120, check=False
    )


def test_plugin_install_leaves_the_source_clean(plugin_site):
    assert _leftovers(PLUGIN_SOURCE) == []
    assert (plugin_site / "benchsuite_example_plugin" / "__init__.py").is_file()


def test_plugin_entries_are_listed_with_their_origin(plugin_site):
    result = _run_with_plugin(plugin_site, ["-m", "benchsuite.cli", "list", "--json"])
    assert result.returncode == 0, result.stderr
    listing = json.loads(result.stdout)
    entries = {
        kind: {entry["name"]: entry for entry in listing[kind]}
        for kind in ("algorithms", "humans", "tasks")
    }

    algorithm = entries["algorithms"]["example-algorithm"]
    assert algorithm["origin"] == PLUGIN_DIST
    assert algorithm["summary"].startswith("A linear policy fitted by ridge regression")
    human = entries["humans"]["example-human"]
    assert human["origin"] == PLUGIN_DIST
    assert human["summary"].startswith("A human who steps in, with the task's expert action")
    task = entries["tasks"]["point-reach"]
    assert task["origin"] == PLUGIN_DIST
    assert task["summary"] == "point-mass task, horizon 50"

    # The plugin's task comes on top of the 52 built-in ones, which keep their origin.
    assert len(entries["tasks"]) == 53
    assert entries["tasks"]["reach-v3"]["origin"] == "benchsuite"


def test_plugin_entries_are_not_seen_without_the_plugin():
    result = _run_with_plugin(None, ["-m", "benchsuite.cli", "list", "--json"])
    assert result.returncode == 0, result.stderr
    tasks = [entry["name"] for entry in json.loads(result.stdout)["tasks"]]
    assert "point-reach" not in tasks and len(tasks) == 52


PLUGIN_TASK_CHECK = textwrap.dedent(
    """
    import json

    import numpy as np

    from benchsuite.evaluation import evaluate, run_episode, success_rate
    from benchsuite.registry import TASKS
    from benchsuite.tasks import Task

    task = TASKS.get("point-reach")
    episodes = evaluate(task.make_expert(), task, 3)

    goals = task.eval_goals(5)
    env = task.make_env(seed=3)
    env.reset(seed=7)
    reseeded = [env.goal.tolist()] + [env.reset()[0][2:].tolist() for _ in range(2)]
    fresh = task.make_env(seed=7)
    from_seed = [fresh.reset()[0][2:].tolist() for _ in range(3)]
    obs, _ = env.reset(options={"goal": goals[1]})
    # An expert that stops short of the goal never succeeds.
    timid = run_episode(task.make_env(seed=0), lambda o: 0.0 * o[:2], goals[0])

    print(json.dumps({
        "is_task": isinstance(task, Task),
        "success_rate": success_rate(episodes),
        "steps_to_success": [e.steps_to_success for e in episodes],
        "prefix": all(np.array_equal(a, b) for a, b in zip(task.eval_goals(3), goals)),
        "distinct": len({tuple(g) for g in goals}) == 5,
        "reseeded_equals_fresh": np.allclose(reseeded, from_seed),
        "goal_option": np.allclose(obs[2:], goals[1]) and np.allclose(env.goal, goals[1]),
        "timid_success": timid.success,
    }))
    """
)


def test_plugin_task_evaluates_outside_metaworld(plugin_site):
    result = _run_with_plugin(plugin_site, ["-c", PLUGIN_TASK_CHECK])
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["is_task"]
    assert report["success_rate"] == 1.0
    assert all(1 <= steps <= 50 for steps in report["steps_to_success"])
    assert report["prefix"] and report["distinct"]
    assert report["reseeded_equals_fresh"]
    assert report["goal_option"]
    assert report["timid_success"] is False


PLUGIN_SUITE = textwrap.dedent(
    """\
    name: plugin
    seeds: 2
    budget: {env_steps: 400, eval_every: 200, eval_episodes: 5}
    tasks: [point-reach]
    humans:
      nudging: {model: example-human, kappa: 0.1}
    algorithms:
      linear: {algo: example-algorithm, refit_every: 25}
    """
)


def test_the_plugin_trains_through_benchsuite_run(plugin_site, tmp_path):
    """All three plugin kinds together, as a user's suite runs them: the human takes over,
    the algorithm learns from its takeovers, the task evaluates the policy."""
    suite = tmp_path / "plugin.yaml"
    suite.write_text(PLUGIN_SUITE)
    args = ["-m", "benchsuite.cli", "run", str(suite), "--results", str(tmp_path), "--workers", "1"]
    result = _run_with_plugin(plugin_site, args)
    assert result.returncode == 0, result.stdout + result.stderr
    summaries = [json.loads(path.read_text()) for path in tmp_path.glob("plugin/*/summary.json")]
    assert len(summaries) == 2
    for summary in summaries:
        assert summary["status"] == "done" and summary["env_steps"] == 400
        assert summary["human_steps"] > 0 and summary["intervention_rate"] > 0
        curve = list(csv.DictReader((tmp_path / "plugin" / summary["run_id"] / "curve.csv").open()))
        assert float(curve[0]["success"]) == 0.0  # the zero policy stays at the origin
        assert summary["final_success"] >= 0.6  # learned from the takeovers
    listed = _run_with_plugin(
        plugin_site, ["-m", "benchsuite.cli", "list", "example-human", "--json"]
    )
    assert listed.returncode == 0, listed.stderr
    (entry,) = json.loads(listed.stdout)
    assert [field["key"] for field in entry["fields"]] == ["model", "kappa"]


def test_the_plugin_algorithm_trains_in_the_bench_by_set(plugin_site, tmp_path):
    """The recipe's last step (docs/algorithms.md, "Adding an algorithm"): the bench itself,
    its tasks and human, with the plugin's algorithm set in from the command line."""
    bench = Path(__file__).parent.parent / "suites" / "bench.yaml"
    sets = [
        "algorithms={mine: {algo: example-algorithm}}",
        "tasks=[reach-v3]",
        "seeds=1",
        "decide=null",
        "budget={env_steps: 200, eval_every: 200, eval_episodes: 2}",
    ]
    args = ["-m", "benchsuite.cli", "run", str(bench), "--results", str(tmp_path)]
    args += ["--workers", "1", *(part for value in sets for part in ("--set", value))]
    result = _run_with_plugin(plugin_site, args)
    assert result.returncode == 0, result.stdout + result.stderr
    (summary,) = [json.loads(path.read_text()) for path in tmp_path.glob("bench/*/summary.json")]
    assert (summary["status"], summary["algorithm_name"], summary["env_steps"]) == (
        "done",
        "example-algorithm",
        200,
    )
    assert summary["human_steps"] > 0  # the bench's human stepped in


@pytest.mark.parametrize("name", ALGORITHMS.names())
def test_every_algorithm_declares_what_it_can_do(name):
    """Its name stated once (the config's `algo`), a documented config whose defaults
    validate, and capabilities that match its code: `preloads_datasets` where it implements
    `preload`."""
    cls = ALGORITHMS.get(name)
    config = cls.Config()
    assert config.algo == name
    described = {key: field.description for key, field in cls.Config.model_fields.items()}
    assert all(described[key] for key in described if key != "algo"), described
    assert cls.preloads_datasets == (cls.preload is not Algorithm.preload)
    assert cls.uses_human or not cls.preloads_datasets


@pytest.mark.parametrize("name", HUMANS.names())
def test_every_human_states_its_name_once_and_documents_its_settings(name):
    cls = HUMANS.get(name)
    assert cls.Config.model_fields["model"].default == name
    described = {key: field.description for key, field in cls.Config.model_fields.items()}
    assert all(described[key] for key in described if key != "model"), described
    assert cls.Config.model_config.get("extra") == "forbid"  # a misspelt key is an error


@pytest.mark.parametrize("name", TASKS.names())
def test_every_task_keeps_the_env_contract(name):
    """Its name, Box spaces, seeded resets onto its evaluation goals, and each step's
    success flags (and cost, where it has one): tasks/base.py's contract."""
    task = TASKS.get(name)
    if task.unavailable():
        pytest.skip(task.unavailable())
    assert task.name == name and task.default_horizon > 0
    assert task.default_rule in task.rules
    env = task.make_env(seed=0, horizon=5)
    try:
        assert isinstance(env.observation_space, gym.spaces.Box)
        assert isinstance(env.action_space, gym.spaces.Box)
        goals = task.eval_goals(2)
        assert len(goals) == 2
        obs, _ = env.reset(seed=0, options={"goal": goals[1]})
        assert obs.shape == env.observation_space.shape and np.isfinite(obs).all()
        obs, _, _, _, info = env.step(env.action_space.sample())
        assert obs.shape == env.observation_space.shape and np.isfinite(obs).all()
        assert info["success"] in (0.0, 1.0, False, True)
        assert isinstance(info["is_success"], bool)
        assert ("cost" in info) == task.has_cost
    finally:
        env.close()
