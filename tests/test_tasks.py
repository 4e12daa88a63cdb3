"""The 50 Meta-World tasks: envs, evaluation and training goals, horizon, success, experts."""

import json
import os
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from metaworld.env_dict import ALL_V3_ENVIRONMENTS
from metaworld.policies import ENV_POLICY_MAP

from benchsuite.budget import Budget
from benchsuite.evaluation import run_episode
from benchsuite.registry import TASKS
from benchsuite.tasks import Task
from benchsuite.tasks.metaworld import DEFAULT_HORIZON, MetaWorldTask
from benchsuite.training import train


@pytest.mark.parametrize("name", sorted(ALL_V3_ENVIRONMENTS))
def test_every_task_makes_resets_and_steps(name):
    task = TASKS.get(name)
    assert isinstance(task, Task) and task.name == name and task.family == "metaworld"
    env = task.make_env(seed=0)
    try:
        assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        obs, _ = env.reset()
        assert obs.shape == (39,)
        rng = np.random.default_rng(0)
        for _ in range(3):
            action = rng.uniform(-1.0, 1.0, 4).astype(np.float32)
            obs, reward, terminated, truncated, info = env.step(action)
            assert obs.shape == (39,)
            assert np.isfinite(obs).all() and np.isfinite(reward)
            assert not terminated and not truncated
            assert info["success"] in (0.0, 1.0)
            assert isinstance(info["is_success"], bool)
    finally:
        env.close()


# --- evaluation goals ---------------------------------------------------------------------------

EVAL_TASKS = ["reach-v3", "drawer-close-v3", "pick-place-v3"]


@pytest.mark.parametrize("name", EVAL_TASKS)
def test_eval_goals_are_distinct_and_prefix_stable(name):
    task = TASKS.get(name)
    ten = task.eval_goals(10)
    three = task.eval_goals(3)
    assert len(ten) == 10 and len(three) == 3
    for i in range(10):
        for j in range(i + 1, 10):
            assert not np.allclose(ten[i], ten[j]), (i, j)
    for a, b in zip(three, ten[:3], strict=True):
        np.testing.assert_array_equal(a, b)
    # Callers cannot corrupt the cached goals.
    with pytest.raises(ValueError):
        ten[0][0] = 123.0


def test_eval_goals_are_the_same_in_another_process():
    script = textwrap.dedent(
        f"""
        import json
        from benchsuite.registry import TASKS
        print(json.dumps({{
            name: [g.tolist() for g in TASKS.get(name).eval_goals(10)] for name in {EVAL_TASKS!r}
        }}))
        """
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONHASHSEED": "123"}
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    theirs = json.loads(result.stdout.strip().splitlines()[-1])
    for name in EVAL_TASKS:
        ours = [g.tolist() for g in TASKS.get(name).eval_goals(10)]
        assert theirs[name] == ours, name  # exact: JSON round-trips floats


def test_a_meta_world_env_starts_no_process():
    """glfw's library search starts a Python per candidate; one hit by a Ctrl-C prints its
    traceback into the command's output (tests/test_runner.py's interrupted command)."""
    script = textwrap.dedent(
        """
        import subprocess

        def refuse(args, *rest, **options):
            raise AssertionError(f"a process started: {args[:2]}")

        subprocess.Popen = refuse
        from benchsuite.registry import TASKS
        TASKS.get("reach-v3").make_env(0, None).reset()
        """
    )
    env = {key: value for key, value in os.environ.items() if key != "PYGLFW_LIBRARY"}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("name", EVAL_TASKS)
def test_eval_goals_do_not_depend_on_the_training_seed(name):
    task = TASKS.get(name)
    goal = task.eval_goals(2)[1]
    first = []
    for seed in (0, 1):
        env = task.make_env(seed=seed)
        env.reset()  # a training episode first, from this seed's own goals
        obs, _ = env.reset(options={"goal": goal})
        np.testing.assert_array_equal(env.goal, goal)
        first.append(obs)
        env.close()
    np.testing.assert_array_equal(first[0], first[1])


# --- training goals -----------------------------------------------------------------------------


def _episode_goals(env, episodes: int = 4) -> list[np.ndarray]:
    goals = []
    for _ in range(episodes):
        env.reset()
        goals.append(env.goal)
    return goals


@pytest.mark.parametrize("name", ["reach-v3", "drawer-close-v3"])
def test_training_goals_follow_the_seed(name):
    task = TASKS.get(name)
    same_a = _episode_goals(task.make_env(seed=7))
    same_b = _episode_goals(task.make_env(seed=7))
    other = _episode_goals(task.make_env(seed=8))

    for a, b in zip(same_a, same_b, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not any(np.allclose(a, b) for a, b in zip(same_a, other, strict=True))
    # A training episode's goal varies from episode to episode.
    assert not np.allclose(same_a[0], same_a[1])

    # reset(seed=) reseeds the env's goal sampler: an env built with another seed then
    # draws the goals of seed 7.
    env = task.make_env(seed=3)
    env.reset()
    env.reset(seed=7)
    reseeded = [env.goal, *_episode_goals(env, 3)]
    for a, b in zip(reseeded, same_a, strict=True):
        np.testing.assert_array_equal(a, b)
    # Training goals are not the evaluation goals.
    assert not any(np.allclose(a, b) for a in same_a for b in task.eval_goals(10))


# --- horizon ------------------------------------------------------------------------------------


def _steps_until_done(env) -> int:
    env.reset()
    for step in range(1, 10_000):
        _, _, terminated, truncated, _ = env.step(np.zeros(4, dtype=np.float32))
        assert not terminated
        if truncated:
            return step
    raise AssertionError("never truncated")


def test_horizon_is_configurable_and_defaults_to_500():
    task = TASKS.get("reach-v3")
    assert task.default_horizon == DEFAULT_HORIZON == 500
    assert _steps_until_done(task.make_env(seed=0, horizon=20)) == 20
    assert _steps_until_done(task.make_env(seed=0)) == 500


# --- success at any step counts -----------------------------------------------------------------


class _Recorder(gym.Wrapper):
    """Keeps every step's info."""

    def reset(self, **kwargs):
        self.infos = []
        return self.env.reset(**kwargs)

    def step(self, action):
        result = self.env.step(action)
        self.infos.append(result[-1])
        return result


def test_success_at_any_step_counts_even_when_it_is_lost():
    task = TASKS.get("reach-v3")
    env = _Recorder(task.make_env(seed=0, horizon=200))
    expert = task.make_expert()
    away = None

    def expert_then_push_away(obs):
        # The expert until the task is solved, then full speed away from the goal.
        nonlocal away
        if away is None and env.infos and env.infos[-1]["success"]:
            hand, goal = obs[:3], obs[-3:]
            away = np.append(np.clip(8.0 * (hand - goal), -1.0, 1.0), 0.0).astype(np.float32)
        return expert(obs) if away is None else away

    episode = run_episode(env, expert_then_push_away, task.eval_goals(1)[0])

    success = [info["success"] for info in env.infos]
    sticky = [info["is_success"] for info in env.infos]
    first = success.index(1.0)
    assert away is not None
    assert success[-1] == 0.0  # pushed away: the final step is not a success
    assert 0.0 in success[first:]
    assert sticky[:first] == [False] * first
    assert all(sticky[first:])
    assert episode.success is True
    assert episode.steps_to_success == first + 1
    assert episode.length == 200


def test_an_evaluation_until_success_has_the_same_success_and_stops_at_it():
    from benchsuite.evaluation import evaluate

    task = TASKS.get("pick-place-v3")
    expert = task.make_expert()

    full = evaluate(expert, task, 4, horizon=200)
    short = evaluate(expert, task, 4, horizon=200, until_success=True)
    assert [e.success for e in short] == [e.success for e in full] == [True] * 4
    for a, b in zip(full, short, strict=True):
        assert b.length == b.steps_to_success == a.steps_to_success < a.length == 200
        assert b.episode_return < a.episode_return  # the return up to the first success
    random_agent = evaluate(lambda obs: np.zeros(4, np.float32), task, 2, 50, until_success=True)
    assert [e.length for e in random_agent] == [50, 50]  # no success: the full horizon


def test_the_final_evaluation_plays_its_own_number_of_goals(monkeypatch):
    """final_eval_episodes: the curve's points play eval_episodes goals, the final point its
    own count, also where a run ends before its budget (bc, after its demonstrations); the
    default leaves it out of the recorded budget (run ids unchanged)."""
    from benchsuite import training

    played = []

    def counting(policy, task, episodes, *args, **kwargs):
        played.append(episodes)
        return evaluate(policy, task, episodes, *args, **kwargs)

    evaluate = training.evaluate
    monkeypatch.setattr(training, "evaluate", counting)
    budget = Budget(env_steps=40, eval_every=20, eval_episodes=1, final_eval_episodes=3, horizon=10)
    _, result = train(TASKS.get("reach-v3"), {"algo": "expert"}, {}, budget, 0)
    assert played == [1, 1, 3] and [p.env_steps for p in result.curve] == [0, 20, 40]
    played.clear()
    bc = {"algo": "bc", "demo_steps": 20, "updates_per_fit": 2, "hidden": [8]}
    _, result = train(TASKS.get("reach-v3"), bc, {}, budget, 0)
    assert played == [1, 3] and [p.env_steps for p in result.curve] == [0, 20]
    assert "final_eval_episodes" not in Budget(env_steps=40, eval_every=20).recorded()
    assert budget.recorded()["final_eval_episodes"] == 3


def test_one_evaluation_env_reused_gives_what_fresh_envs_give():
    """A run keeps one evaluation env for all its evaluations; each evaluation starts it with
    a seeded reset, so a reused env plays what a fresh one plays, bit for bit, and what an
    evaluation played before the reuse (unseeded resets in a new env)."""
    from benchsuite.evaluation import evaluate, evaluation_env, run_episode

    task = TASKS.get("push-v3")
    rng = np.random.default_rng(0)
    weights = rng.normal(size=(39, 4)).astype(np.float32)
    policy = lambda obs: np.tanh(obs.astype(np.float32) @ weights)  # noqa: E731
    env = evaluation_env(task, horizon=60)
    try:
        env.reset(seed=7)  # the env has played other episodes before
        env.step(np.ones(4, np.float32))
        reused = [evaluate(policy, task, 3, 60, env=env) for _ in range(2)]
    finally:
        env.close()
    fresh = evaluate(policy, task, 3, 60)
    assert reused[0] == reused[1] == fresh
    before = evaluation_env(task, horizon=60)
    try:
        assert [run_episode(before, policy, goal) for goal in task.eval_goals(3)] == fresh
    finally:
        before.close()


# --- experts ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["drawer-close-v3", "reach-v3"])
def test_expert_actions_stay_in_the_box_as_float32(name):
    task = TASKS.get(name)
    expert = task.make_expert()
    raw_policy = ENV_POLICY_MAP[name]()
    env = task.make_env(seed=0, horizon=100)
    obs, _ = env.reset(options={"goal": task.eval_goals(1)[0]})
    raw_max = 0.0
    for _ in range(100):
        raw_max = max(raw_max, float(np.abs(raw_policy.get_action(obs)).max()))
        action = expert(obs)
        assert action.dtype == np.float32 and action.shape == (4,)
        assert env.action_space.contains(action)
        obs, _, _, truncated, _ = env.step(action)
        if truncated:
            break
    if name == "drawer-close-v3":
        assert raw_max > 1.0  # the raw Meta-World policy leaves the box here; ours does not


class _CostPerStep(gym.Wrapper):
    """A cost at every step: how fast the hand is told to move along x."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "cost": abs(float(action[0]))}


class _ReachWithCost(MetaWorldTask):
    has_cost = True

    def make_env(self, seed, horizon=None):
        return _CostPerStep(super().make_env(seed, horizon))


def test_a_task_s_safety_cost_is_summed_over_training_and_each_evaluation():
    """MetaDrive's cost is one such: the plumbing, checked on a costly reach-v3."""
    task = _ReachWithCost("reach-v3")
    budget = Budget(env_steps=120, eval_every=60, eval_episodes=2, horizon=30)
    algorithm, result = train(task, {"algo": "expert"}, None, budget, seed=0)
    env = task.make_env(0, 30)
    costs = []
    for goal in task.eval_goals(2):  # the expert alone, replayed: its evaluation cost
        obs, _ = env.reset(options={"goal": goal})
        total = 0.0
        for _ in range(30):
            obs, _, _, _, info = env.step(algorithm.act(obs))
            total += info["cost"]
        costs.append(total)
    assert result.curve[-1].cost == pytest.approx(np.mean(costs)) and max(costs) > 0
    assert 0 < result.train_cost <= 120  # |action| <= 1
    plain = train(TASKS.get("reach-v3"), {"algo": "expert"}, None, budget, seed=0)[1]
    assert plain.train_cost is None and "cost" not in plain.curve[-1].row()
