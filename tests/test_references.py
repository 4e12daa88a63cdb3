"""The references that see no human: the scripted expert alone and stock SB3 TD3, each inside
a Session on the bare reach-v3 env."""

import numpy as np

from benchsuite.algorithms.references import ExpertConfig, ExpertReference, TD3Config, TD3Reference
from benchsuite.budget import Budget
from benchsuite.registry import ALGORITHMS
from benchsuite.training import Session

TD3_TINY = {"hidden": [32, 32], "batch_size": 32, "learning_starts": 100, "buffer_size": 1000}


def test_references_are_registered_and_need_no_human():
    assert ALGORITHMS.get("expert") is ExpertReference
    assert ALGORITHMS.get("td3") is TD3Reference
    assert not ExpertReference.uses_human and not TD3Reference.uses_human


def test_the_expert_alone_solves_reach(reach):
    task, spaces = reach
    algo = ExpertReference(ExpertConfig(), *spaces, seed=0)
    session = Session(task, None, Budget(env_steps=500, eval_every=500, eval_episodes=3), 0, algo)
    algo.learn(session)
    result = session.result()
    assert session.env_steps == result.env_steps == 500
    assert session.human_steps == 0
    assert [point.env_steps for point in result.curve] == [0, 500]
    for point in result.curve:
        assert point.success == 1.0
        assert point.human_steps is None and point.intervention_rate is None
    assert result.compliance is None
    assert result.episodes and all(episode["success"] for episode in result.episodes)
    action = algo.act(session.obs)
    assert action.shape == (4,) and np.abs(action).max() <= 1.0


def test_td3_trains_inside_the_session(reach):
    task, spaces = reach
    algo = TD3Reference(TD3Config(**TD3_TINY), *spaces, seed=0)
    budget = Budget(env_steps=300, eval_every=300, eval_episodes=1, horizon=50)
    session = Session(task, None, budget, 0, algo)
    algo.learn(session)
    result = session.result()
    assert session.env_steps == result.env_steps == 300
    assert algo.model.num_timesteps == 300
    assert algo.model._n_updates > 0  # gradient steps after learning_starts
    assert [point.env_steps for point in result.curve] == [0, 300]
    # the session's episodes are SB3's: 300 steps at horizon 50
    assert [episode["env_steps"] for episode in result.episodes] == [50, 100, 150, 200, 250, 300]
    assert result.compliance is None
    # SB3's gradient steps are timed as the run's updates, and its own train method is back
    assert result.time_s["updates"] > 0 and result.time_s["human"] == 0
    assert "train" not in vars(algo.model)


def test_td3_save_writes_a_zip_that_loads_into_a_fresh_instance(reach, tmp_path):
    task, spaces = reach
    config = TD3Config(**TD3_TINY)
    algo = TD3Reference(config, *spaces, seed=0)
    session = Session(
        task, None, Budget(env_steps=150, eval_every=150, eval_episodes=1, horizon=50), 0, algo
    )
    algo.learn(session)
    file = algo.save(tmp_path / "policy")
    assert file == tmp_path / "policy.zip" and file.exists()
    fresh = TD3Reference(config, *spaces, seed=1)
    obs = np.random.default_rng(0).uniform(-1.0, 1.0, (5, spaces[0].shape[0])).astype(np.float32)
    assert not np.allclose(fresh.act(obs[0]), algo.act(obs[0]))
    fresh.load(tmp_path / "policy")
    for o in obs:
        np.testing.assert_array_equal(fresh.act(o), algo.act(o))
