"""SharedControl: the step record in `info`, what is executed, and a stock SB3 learner inside."""

import numpy as np
import pytest

from benchsuite.control import SharedControl
from benchsuite.humans import make_human
from benchsuite.inspection import stand_in_agent
from benchsuite.metrics import FLAGS
from benchsuite.registry import TASKS

RECORD_KEYS = {
    "takeover",
    "takeover_start",
    "decision",
    "proposal",
    "executed_action",
    "agent_violation",
    "violation",
    "human_error",
    "missed",
}


def _shared(spec, task="reach-v3", seed=0, horizon=100):
    task_obj = TASKS.get(task)
    human = make_human({"model": "simulated", **spec}, task_obj, seed)
    return task_obj, SharedControl(task_obj.make_env(seed, horizon), human)


def _rollout(spec, steps=600, agent="random", task="reach-v3", seed=0, horizon=100, **kwargs):
    """(env, observations, proposals, infos) of `steps` steps over a stand-in agent."""
    task_obj, env = _shared(spec, task, seed, horizon)
    policy = kwargs.get("policy") or stand_in_agent(agent, task_obj, None, seed)
    obs, _ = env.reset(seed=seed)
    observations, proposals, infos = [], [], []
    for _ in range(steps):
        action = policy(obs)
        observations.append(obs)
        proposals.append(np.array(action))
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return env, observations, proposals, infos


SPEC = {"epsilon": 0.2, "kappa": 0.3, "false_alarm": 0.1}


@pytest.fixture(scope="module")
def rollout():
    return _rollout(SPEC)


def test_every_step_carries_the_step_record(rollout):
    env, _, _, infos = rollout
    assert len(infos) == len(env.log) == 600
    for info in infos:
        assert info.keys() >= RECORD_KEYS
        for key in RECORD_KEYS - {"proposal", "executed_action"}:
            assert isinstance(info[key], bool), key
        assert info["proposal"].shape == info["executed_action"].shape == (4,)
        assert "is_success" in info  # the task's own info is kept
    # the log holds the same flags as the infos
    log = env.log.arrays()
    for name in FLAGS:
        assert log[name].tolist() == [info[name] for info in infos], name


def test_the_flags_are_consistent(rollout):
    _, _, _, infos = rollout
    for info in infos:
        takeover = info["takeover"]
        assert info["human_error"] == (takeover and info["violation"])
        assert info["missed"] == (not takeover and info["agent_violation"])
        if not takeover:
            assert info["violation"] == info["agent_violation"]
    # the run has all the cases
    assert any(info["human_error"] for info in infos)
    assert any(info["missed"] for info in infos)
    assert any(info["takeover"] and not info["violation"] for info in infos)


def test_the_human_s_action_is_executed_only_in_takeover(rollout):
    env, observations, _, infos = rollout
    expert = TASKS.get("reach-v3").make_expert()
    takeovers = 0
    for obs, info in zip(observations, infos, strict=True):
        proposal, executed = info["proposal"], info["executed_action"]
        if not info["takeover"]:
            assert np.array_equal(executed, proposal)
            continue
        takeovers += 1
        assert not np.array_equal(executed, proposal)
        if not info["violation"]:
            # a fine human action is the expert's (a mistake is a random action)
            assert np.allclose(executed, expert(obs))
    assert takeovers == env.log.figures()["human_steps"] > 100


def test_takeover_start_marks_the_first_step_of_each_takeover_run(rollout):
    env = rollout[0]
    log = env.log.arrays()
    takeover, start = log["takeover"], log["takeover_start"]
    previous = np.concatenate([[False], takeover[:-1]]) & (log["t"] > 0)
    assert np.array_equal(start, takeover & ~previous)
    assert start.sum() == env.log.figures()["takeovers"] > 10
    # a takeover in progress at an episode end does not carry over: a new episode's takeover
    # at t = 0 starts afresh
    episode_first = log["t"] == 0
    assert np.array_equal(start[episode_first], takeover[episode_first])


def test_proposals_outside_the_box_are_clipped():
    wild = np.array([2.0, -3.0, 0.5, 7.0], dtype=np.float32)
    env, _, _, infos = _rollout({"kappa": 1.0}, steps=5, policy=lambda obs: wild)
    for info in infos:
        assert info["proposal"].tolist() == [1.0, -1.0, 0.5, 1.0]
        assert info["executed_action"].tolist() == [1.0, -1.0, 0.5, 1.0]  # never taken over
        assert info["proposal"].dtype == env.action_space.dtype


def test_a_takeover_does_not_carry_over_a_reset():
    # takeovers of 50 steps in episodes of 20: each episode starts with a fresh decision
    env = _rollout({"takeover_steps": 50}, steps=200, horizon=20)[0]
    log = env.log.arrays()
    assert log["takeover"].sum() > 100
    assert log["decision"][log["t"] == 0].all()
    assert log["decision"].sum() < 40


def test_stock_sb3_td3_trains_inside_shared_control():
    import torch
    from stable_baselines3 import TD3

    torch.set_num_threads(1)
    _, env = _shared({"epsilon": 0.1, "kappa": 0.2}, horizon=100)
    model = TD3("MlpPolicy", env, learning_starts=50, seed=0, policy_kwargs={"net_arch": [64, 64]})
    model.learn(total_timesteps=300)
    assert len(env.log) == 300
    figures = env.log.figures()
    assert figures["human_steps"] > 0
    assert figures["episodes"] == 3  # SB3 reset at each truncation (horizon 100)
    assert 0.0 <= figures["kappa_hat"] <= 1.0
    env.close()


def test_the_curve_holds_the_training_episodes_success_with_the_human_beside_the_agent_s():
    from benchsuite.budget import Budget
    from benchsuite.records import RunSpec
    from benchsuite.runner.execute import run_summary
    from benchsuite.training import train

    budget = Budget(env_steps=400, eval_every=200, eval_episodes=1, horizon=50)
    _, result = train(TASKS.get("reach-v3"), {"algo": "bc"}, {"model": "simulated"}, budget, 0)
    ends = [0, 200, 400]
    for point, start, end in zip(result.curve[1:], ends, ends[1:], strict=False):
        ended = [e["success"] for e in result.episodes if start < e["env_steps"] <= end]
        assert ended and point.train_success == np.mean(ended)
    assert result.curve[0].train_success is None  # no episode has ended before training
    spec = RunSpec("t", "reach-v3", "bc", {"algo": "bc"}, "h", {"model": "simulated"}, 0, budget)
    summary = run_summary(spec, result)
    final = result.curve[-1]
    assert summary.train_success == final.train_success
    assert summary.dependence == final.train_success - final.success
