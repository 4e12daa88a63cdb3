"""The imitation learners: BC's demonstrations, HG-DAgger's human-only rows, Sirius's class
weights and pre-intervention relabelling, and save/load of their policies."""

import numpy as np
import pytest

from benchsuite.algorithms.imitation import (
    DEMO,
    INTERVENTION,
    PRE_INTERVENTION,
    ROLLOUT,
    BCConfig,
    BehaviourCloning,
    HGDAgger,
    HGDAggerConfig,
    LabelledRows,
    Sirius,
    SiriusConfig,
)
from benchsuite.budget import Budget
from benchsuite.humans import make_human
from benchsuite.training import Session

TINY = {"hidden": [16], "batch_size": 16, "updates_per_fit": 5}


def _session(task, algo, steps: int, eval_every: int | None = None, seed: int = 0) -> Session:
    human = make_human({"model": "simulated"}, task, seed)
    budget = Budget(env_steps=steps, eval_every=eval_every or steps, eval_episodes=1, horizon=50)
    return Session(task, human, budget, seed, algo)


def _record_fits(algo, updates: list[int] | None = None) -> list[int]:
    """Wraps `algo.fit`: the dataset size at each refit (and, into `updates`, the gradient
    steps each one takes)."""
    sizes: list[int] = []
    fit = algo.fit

    def recording(session):
        sizes.append(len(algo.data))
        if updates is not None:
            updates.append(_steps_of(algo, lambda: fit(session)))
        else:
            fit(session)

    algo.fit = recording
    return sizes


def _learn_recording_fits(task, algo, steps: int):
    """(session, dataset size at each fit, gradient steps of each fit) of `algo.learn`."""
    updates: list[int] = []
    fits = _record_fits(algo, updates)
    session = _session(task, algo, steps=steps)
    algo.learn(session)
    return session, fits, updates


def _steps_of(algo, call) -> int:
    """The optimiser steps that `call()` takes."""
    steps = []
    hook = algo.optimizer.register_step_post_hook(lambda *_: steps.append(1))
    try:
        call()
    finally:
        hook.remove()
    return len(steps)


# --------------------------------------------------------------------------- bc
def test_bc_collects_exactly_demo_steps_human_steps(reach):
    task, spaces = reach
    algo = BehaviourCloning(BCConfig(demo_steps=60, **TINY), *spaces, seed=0)
    session = _session(task, algo, steps=100, eval_every=50)
    proposals = []
    step = session.step

    def recording(action):
        proposals.append(action)
        return step(action)

    session.step = recording
    fits = _record_fits(algo)
    algo.learn(session)
    assert proposals == [None] * 60  # the human in full control at every step
    assert session.env_steps == 60
    assert session.human_steps == 60
    assert len(algo.data) == 60
    assert algo.data.labels == [DEMO] * 60
    takeover = session.env.log.columns["takeover"]
    assert takeover == [True] * 60
    assert fits == [50, 60]  # a refit per eval_every chunk, and one at the end
    assert [row["rows"] for row in session.train_log] == [50.0, 60.0]
    assert all(np.isfinite(row["bc_loss"]) for row in session.train_log)
    time_s = session.result().time_s  # the refits are the run's updates; the human demonstrated
    assert time_s["updates"] > 0 and time_s["human"] > 0


def test_bc_demonstrations_end_an_episode_once_it_succeeded(reach):
    task, spaces = reach
    algo = BehaviourCloning(BCConfig(demo_steps=120, **TINY), *spaces, seed=0)
    session = _session(task, algo, steps=120)
    algo.learn(session)
    assert session.human_steps == 120
    # an episode the expert solved ends there, before the 50-step horizon; one it did not
    # solve runs to the horizon
    ends = [0] + [episode["env_steps"] for episode in session.episodes]
    lengths = np.diff(ends)
    assert any(episode["success"] for episode in session.episodes)
    for episode, length in zip(session.episodes, lengths, strict=True):
        assert (length < 50) == episode["success"], (episode, length)


# --------------------------------------------------------------------------- hg-dagger
def test_hg_dagger_row_weights_keep_only_human_rows():
    algo = HGDAgger(HGDAggerConfig(**TINY), *_spaces(), seed=0)
    labels = np.array([DEMO, ROLLOUT, INTERVENTION, PRE_INTERVENTION, ROLLOUT, INTERVENTION, DEMO])
    np.testing.assert_array_equal(algo.row_weights(labels), [1, 0, 1, 0, 0, 1, 1])


def test_hg_dagger_trains_on_exactly_the_takeover_steps_and_demos(reach):
    task, spaces = reach
    config = HGDAggerConfig(initial_demo_steps=20, refit_every=30, **TINY)
    algo = HGDAgger(config, *spaces, seed=0)
    session, fits, updates = _learn_recording_fits(task, algo, 145)
    assert session.result().time_s["updates"] > 0
    takeover = np.array(session.env.log.columns["takeover"])
    labels = np.array(algo.data.labels)
    assert len(labels) == len(takeover) == session.env_steps == 145  # one row per env step
    assert (labels[:20] == DEMO).all()
    novice = slice(20, None)
    assert takeover[novice].any() and not takeover[novice].all()  # the human gated the novice
    np.testing.assert_array_equal(labels[novice] == INTERVENTION, takeover[novice])
    used = algo.row_weights(labels) > 0
    np.testing.assert_array_equal(used, takeover)  # demos are takeover steps too
    # every refit used the human-controlled rows so far, and only those; the first (from
    # scratch) took updates_per_fit, each later one 2 steps per new human row
    assert fits == [20, 50, 80, 110, 140, 145]  # the last on the rows after the last refit
    new_rows = np.diff([0, *fits])
    human_rows = [int(takeover[n - new : n].sum()) for n, new in zip(fits, new_rows, strict=True)]
    assert updates == [TINY["updates_per_fit"], *(2 * h for h in human_rows[1:])]
    assert 0 in updates  # a chunk without a takeover adds nothing to learn: no refit
    fitted = [n for n, steps in zip(fits, updates, strict=True) if steps]
    assert [row["rows"] for row in session.train_log] == [float(takeover[:n].sum()) for n in fitted]
    # the rows hold the executed (human) actions
    behaviour = np.stack(algo.data.actions)
    assert behaviour.shape == (145, 4)
    assert np.abs(behaviour).max() <= 1.0


# --------------------------------------------------------------------------- sirius
def _spaces():
    import gymnasium as gym

    return gym.spaces.Box(-1.0, 1.0, (3,), np.float32), gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def _shares(weights: np.ndarray, labels: np.ndarray) -> dict[int, float]:
    return {c: float(weights[labels == c].sum() / weights.sum()) for c in np.unique(labels)}


def _labels(**counts: int) -> np.ndarray:
    classes = {
        "demo": DEMO,
        "intervention": INTERVENTION,
        "pre": PRE_INTERVENTION,
        "rollout": ROLLOUT,
    }
    labels = np.concatenate([np.full(n, classes[name]) for name, n in counts.items()])
    return np.random.default_rng(0).permutation(labels)


@pytest.mark.parametrize(
    ("counts", "shares"),
    [
        # all four classes: demos keep their natural share (10%), interventions 50%,
        # pre-interventions 0.2%, rollouts the rest
        (
            {"demo": 10, "intervention": 20, "pre": 15, "rollout": 55},
            {DEMO: 0.10, INTERVENTION: 0.5, PRE_INTERVENTION: 0.002, ROLLOUT: 0.398},
        ),
        # interventions rarer than their target: upweighted to 50%
        (
            {"demo": 30, "intervention": 5, "pre": 40, "rollout": 125},
            {DEMO: 0.15, INTERVENTION: 0.5, PRE_INTERVENTION: 0.002, ROLLOUT: 0.348},
        ),
        # no pre-interventions and no demos: interventions and rollouts share half and half
        ({"intervention": 70, "rollout": 30}, {INTERVENTION: 0.5, ROLLOUT: 0.5}),
    ],
)
def test_sirius_weights_give_each_class_its_target_share(counts, shares):
    algo = Sirius(SiriusConfig(**TINY), *_spaces(), seed=0)
    labels = _labels(**counts)
    weights = algo.row_weights(labels)
    assert weights.shape == labels.shape and (weights > 0).all()
    got = _shares(weights, labels)
    assert got.keys() == shares.keys()
    for label, share in shares.items():
        assert got[label] == pytest.approx(share), label
    # weight = target share / observed share: the mean weight is 1, rows of a class weigh alike
    assert weights.mean() == pytest.approx(1.0)
    for label in shares:
        assert len(set(weights[labels == label].tolist())) == 1


def test_sirius_weights_follow_the_configured_shares():
    config = SiriusConfig(intervention_share=0.3, pre_intervention_share=0.0, **TINY)
    algo = Sirius(config, *_spaces(), seed=0)
    labels = _labels(demo=20, intervention=10, pre=10, rollout=60)
    weights = algo.row_weights(labels)
    got = _shares(weights, labels)
    assert got[DEMO] == pytest.approx(0.2)
    assert got[INTERVENTION] == pytest.approx(0.3)
    assert got[PRE_INTERVENTION] == 0.0  # weight 0: left out of the fit
    assert got[ROLLOUT] == pytest.approx(0.5)


def _dataset(labels: list[int]) -> LabelledRows:
    data = LabelledRows()
    for i, label in enumerate(labels):
        data.add([float(i)], [0.0], label)
    return data


def test_mark_pre_intervention_relabels_agent_rows_of_this_episode_only():
    R, H, P, D = ROLLOUT, INTERVENTION, PRE_INTERVENTION, DEMO  # H: human (intervention)
    # the previous episode: 6 rollout rows; this one: 3 rows so far, then a takeover starts
    data = _dataset([R] * 6 + [R, R, R])
    data.mark_pre_intervention(window=5, episode_rows=3)
    assert data.labels == [R] * 6 + [P, P, P]  # 5 rows back would reach the previous episode
    # the takeover lasts 2 steps, the agent acts 2 steps, a second takeover starts
    for label in (H, H, R, R):
        data.add([0.0], [0.0], label)
    data.mark_pre_intervention(window=5, episode_rows=7)
    # the last 5 rows: P, H, H, R, R -> the intervention rows stay, the agent rows turn P
    assert data.labels == [R] * 6 + [P, P, P, H, H, P, P]
    # the window is counted in rows, agent or not; demos are never relabelled
    data = _dataset([D, D, R, R, R, R])
    data.mark_pre_intervention(window=3, episode_rows=6)
    assert data.labels == [D, D, R, P, P, P]
    data = _dataset([R, D, R])
    data.mark_pre_intervention(window=10, episode_rows=3)
    assert data.labels == [P, D, P]
    # a takeover at an episode's first step, or a zero window: nothing to relabel
    data = _dataset([R, R])
    data.mark_pre_intervention(window=5, episode_rows=0)
    data.mark_pre_intervention(window=0, episode_rows=2)
    assert data.labels == [R, R]


def _expected_sirius_labels(log: dict, demos: int, window: int) -> list[int]:
    """The labels a Sirius run should end with, from the step log alone."""
    takeover, start, end = (
        np.asarray(log[key]) for key in ("takeover", "takeover_start", "episode_end")
    )
    labels = [DEMO] * demos + [INTERVENTION if t else ROLLOUT for t in takeover[demos:]]
    episode_start = demos
    for t in range(demos, len(takeover)):
        if start[t]:
            for r in range(max(episode_start, t - window), t):
                if labels[r] == ROLLOUT:
                    labels[r] = PRE_INTERVENTION
        if end[t]:
            episode_start = t + 1
    return labels


def test_sirius_run_labels_the_pre_intervention_rows(reach):
    task, spaces = reach
    window = 10
    # with every refit at updates_per_fit (the form before 2026-12-17), this run holds a
    # takeover at an episode's first step (checked below)
    config = SiriusConfig(
        initial_demo_steps=15, refit_every=50, pre_window=window, updates_per_new_row=None, **TINY
    )
    algo = Sirius(config, *spaces, seed=0)
    session, fits, updates = _learn_recording_fits(task, algo, 150)
    log = session.env.log.columns
    labels = algo.data.labels
    assert labels == _expected_sirius_labels(log, demos=15, window=window)
    present = set(labels)
    assert present == {DEMO, INTERVENTION, PRE_INTERVENTION, ROLLOUT}
    # every pre-intervention row is an agent step shortly before a takeover start
    takeover, start = np.asarray(log["takeover"]), np.asarray(log["takeover_start"])
    for r in np.flatnonzero(np.asarray(labels) == PRE_INTERVENTION):
        assert not takeover[r]
        assert start[r + 1 : r + 1 + window].any()
    # a takeover at an episode's first step leaves the agent rows that ended the previous
    # episode as rollouts (the run has such a case)
    end = np.asarray(log["episode_end"])
    crossings = [t for t in np.flatnonzero(start) if t > 15 and end[t - 1]]
    assert any(labels[t - 1] == ROLLOUT for t in crossings)
    # Sirius keeps every row: each refit used the whole dataset
    # after the demos, every refit_every env steps, and once more on the last rows
    assert fits == [15, 65, 115, 150]
    assert updates == [TINY["updates_per_fit"]] * 4
    assert [row["rows"] for row in session.train_log] == [float(n) for n in fits]


def test_sirius_refits_take_half_a_step_per_new_row(reach):
    task, spaces = reach
    config = SiriusConfig(initial_demo_steps=15, refit_every=50, updates_per_new_row=0.5, **TINY)
    algo = Sirius(config, *spaces, seed=0)
    session, fits, updates = _learn_recording_fits(task, algo, 151)
    # Sirius trains on every row, rollouts included: each refit after the first takes
    # ceil(0.5 x the rows added since the last fit), the final one on the last row too
    assert fits == [15, 65, 115, 151]
    assert updates == [TINY["updates_per_fit"], 25, 25, 18]
    assert [row["rows"] for row in session.train_log] == [float(n) for n in fits]


# --------------------------------------------------------------------------- save / load
@pytest.mark.parametrize(
    ("cls", "config"),
    [
        (BehaviourCloning, BCConfig(demo_steps=30, **TINY)),
        (HGDAgger, HGDAggerConfig(initial_demo_steps=10, refit_every=20, **TINY)),
        (Sirius, SiriusConfig(initial_demo_steps=10, refit_every=20, **TINY)),
    ],
    ids=["bc", "hg_dagger", "sirius"],
)
def test_save_and_load_restore_the_policy(reach, tmp_path, cls, config):
    task, spaces = reach
    algo = cls(config, *spaces, seed=0)
    algo.learn(_session(task, algo, steps=40))
    assert algo.fits >= 1
    file = algo.save(tmp_path / "policy")
    assert file == tmp_path / "policy.pt" and file.exists()
    fresh = cls(config, *spaces, seed=1)
    obs = np.random.default_rng(0).uniform(-1.0, 1.0, (5, spaces[0].shape[0]))
    assert not np.allclose(fresh.act(obs[0]), algo.act(obs[0]))
    fresh.load(tmp_path / "policy")
    for o in obs:
        np.testing.assert_array_equal(fresh.act(o), algo.act(o))
