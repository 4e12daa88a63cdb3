"""PVP-TD3 and PVP-reweight: the critic loss by hand, buffer routing, batch composition, and
learning-free checks of an update, the training log, save/load and divergence on reach-v3."""

import copy
import math

import gymnasium as gym
import numpy as np
import pytest
import torch

from benchsuite.algorithms.buffers import ReplayBuffer
from benchsuite.algorithms.pvp import LOG_FIELDS, PVP, PVPConfig, PVPReweight, PVPReweightConfig
from benchsuite.budget import Budget
from benchsuite.control import Transition
from benchsuite.humans import make_human
from benchsuite.training import Session, TrainingDiverged

BOX_1D = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)


# --------------------------------------------------------------------------- critic loss by hand
# obs_dim 1, act_dim 1, hidden [2]. A critic layer is x @ w + b with x = [s, a]; w[i][k] is the
# weight from input i (0: s, 1: a) to hidden unit k.
CRITIC = [
    {"w0": [[1.0, -1.0], [0.5, 2.0]], "b0": [0.0, 0.5], "w1": [1.0, 0.5], "b1": 0.1},
    {"w0": [[-0.5, 1.0], [1.0, -1.0]], "b0": [0.2, 0.0], "w1": [2.0, -1.0], "b1": 0.0},
]
CRITIC_TARGET = [
    {"w0": [[0.5, -0.5], [1.0, 1.0]], "b0": [0.0, 0.1], "w1": [1.0, 1.0], "b1": 0.0},
    {"w0": [[1.0, 0.0], [0.0, 1.0]], "b0": [-0.2, 0.0], "w1": [0.5, 0.5], "b1": 0.3},
]
# actor target: Linear(1, 2) -> ReLU -> Linear(2, 1) -> tanh
ACTOR_TARGET = {"w0": [1.0, -1.0], "b0": [0.0, 0.0], "w1": [0.5, -0.5], "b1": 0.1}

# Rows 0-1 are human rows (n_human = 2), rows 2-3 agent rows. Row 0 is a takeover start (its
# TD term is masked), row 1 is an episode's last step (done: its target is 0).
BATCH = {
    "obs": [0.5, -1.0, 1.0, 0.0],
    "next_obs": [1.0, 0.5, -0.5, 2.0],
    "proposal": [-0.5, 0.5, 0.2, -0.3],
    "executed_action": [0.8, -0.2, 0.2, -0.3],
    "done": [0.0, 1.0, 0.0, 0.0],
    "takeover": [1.0, 1.0, 0.0, 0.0],
    "takeover_start": [1.0, 0.0, 0.0, 0.0],
}
N_HUMAN = 2
GAMMA = 0.9
PROXY_COEF = 0.5


def relu(x: float) -> float:
    return x if x > 0.0 else 0.0


def q_by_hand(p: dict, s: float, a: float) -> float:
    h0 = relu(s * p["w0"][0][0] + a * p["w0"][1][0] + p["b0"][0])
    h1 = relu(s * p["w0"][0][1] + a * p["w0"][1][1] + p["b0"][1])
    return p["b1"] + h0 * p["w1"][0] + h1 * p["w1"][1]


def pi_target_by_hand(s: float) -> float:
    p = ACTOR_TARGET
    h0 = relu(s * p["w0"][0] + p["b0"][0])
    h1 = relu(s * p["w0"][1] + p["b0"][1])
    return math.tanh(p["b1"] + h0 * p["w1"][0] + h1 * p["w1"][1])


def _set_critic(critic, params: list[dict]) -> None:
    with torch.no_grad():
        critic.weights[0].copy_(torch.tensor([p["w0"] for p in params]))  # (2, 2, 2)
        critic.biases[0].copy_(torch.tensor([[p["b0"]] for p in params]))  # (2, 1, 2)
        critic.weights[1].copy_(torch.tensor([[[w] for w in p["w1"]] for p in params]))  # (2, 2, 1)
        critic.biases[1].copy_(torch.tensor([[[p["b1"]]] for p in params]))  # (2, 1, 1)


def _hand_built_pvp() -> PVP:
    config = PVPConfig(
        form="reference",
        hidden=[2],
        target_noise=0.0,
        gamma=GAMMA,
        proxy_coef=PROXY_COEF,
        q_bound=1.0,
        batch_size=4,
        buffer_size=8,
    )
    algo = PVP(config, BOX_1D, BOX_1D, seed=0)
    _set_critic(algo.critic, CRITIC)
    _set_critic(algo.critic_target, CRITIC_TARGET)
    first, last = algo.actor_target[0], algo.actor_target[2]
    with torch.no_grad():
        first.weight.copy_(torch.tensor([[w] for w in ACTOR_TARGET["w0"]]))
        first.bias.copy_(torch.tensor(ACTOR_TARGET["b0"]))
        last.weight.copy_(torch.tensor([ACTOR_TARGET["w1"]]))
        last.bias.copy_(torch.tensor([ACTOR_TARGET["b1"]]))
    return algo


def _batch() -> dict[str, torch.Tensor]:
    batch = {}
    for key, values in BATCH.items():
        shape = (-1, 1) if key in ("obs", "next_obs", "proposal", "executed_action") else (-1,)
        batch[key] = torch.tensor(values, dtype=torch.float32).reshape(shape)
    return batch


def _loss_by_hand(weights: list[float] | None, critics: list[dict] = CRITIC):
    """(loss, td, proxy, q_human, q_agent) of the default form (the PVP code's), written out
    row by row and critic by critic: I = takeover and not takeover_start, the TD term masked
    at takeover starts, the proxy term mean(I) times its mean over every row."""
    b = BATCH
    size = len(b["obs"])
    w = weights or [1.0] * size
    intervention = [
        t * (1.0 - start) for t, start in zip(b["takeover"], b["takeover_start"], strict=True)
    ]
    mean_intervention = sum(intervention) / size
    targets = []
    for i in range(size):
        s_next = b["next_obs"][i]
        a_next = pi_target_by_hand(s_next)  # no smoothing noise; tanh keeps it in [-1, 1]
        q_next = min(
            q_by_hand(CRITIC_TARGET[0], s_next, a_next), q_by_hand(CRITIC_TARGET[1], s_next, a_next)
        )
        targets.append(GAMMA * (1.0 - b["done"][i]) * q_next)
    td = 0.0
    proxy = 0.0
    for critic in critics:
        td_sum = 0.0
        proxy_sum = 0.0
        for i in range(size):
            q_b = q_by_hand(critic, b["obs"][i], b["executed_action"][i])
            q_n = q_by_hand(critic, b["obs"][i], b["proposal"][i])
            td_sum += w[i] * (1.0 - b["takeover_start"][i]) * (q_b - targets[i]) ** 2
            proxy_sum += w[i] * ((q_b - 1.0) ** 2 + (q_n + 1.0) ** 2)
        td += 0.5 * td_sum / size
        proxy += mean_intervention * proxy_sum / size
    q1 = critics[0]
    q_human = (
        sum(q_by_hand(q1, b["obs"][i], b["executed_action"][i]) for i in range(N_HUMAN)) / N_HUMAN
    )
    q_agent = sum(q_by_hand(q1, b["obs"][i], b["proposal"][i]) for i in range(N_HUMAN)) / N_HUMAN
    return td + PROXY_COEF * proxy, td, proxy, q_human, q_agent


def test_the_hand_built_networks_compute_what_the_arithmetic_says():
    algo = _hand_built_pvp()
    # Q_1(s=0.5, a=0.8): h0 = relu(0.5*1 + 0.8*0.5 + 0) = 0.9, h1 = relu(-0.5 + 1.6 + 0.5) = 1.6,
    # q = 0.1 + 0.9*1 + 1.6*0.5 = 1.8. Q_2 there: h0 = relu(-0.25 + 0.8 + 0.2) = 0.75,
    # h1 = relu(0.5 - 0.8) = 0 (ReLU cuts), q = 0.75*2 = 1.5.
    assert q_by_hand(CRITIC[0], 0.5, 0.8) == pytest.approx(1.8)
    assert q_by_hand(CRITIC[1], 0.5, 0.8) == pytest.approx(1.5)
    q = algo.critic(torch.tensor([[0.5]]), torch.tensor([[0.8]]))
    assert q.shape == (2, 1)
    assert q[:, 0].tolist() == pytest.approx([1.8, 1.5])
    # pi'(1.0) = tanh(0.1 + 1*0.5) = tanh(0.6)
    assert float(algo.actor_target(torch.tensor([[1.0]]))) == pytest.approx(math.tanh(0.6))
    # the literals make the min over the target critics pick each critic somewhere
    picks = set()
    for s_next in BATCH["next_obs"]:
        a_next = pi_target_by_hand(s_next)
        q0, q1 = (q_by_hand(p, s_next, a_next) for p in CRITIC_TARGET)
        picks.add(q0 < q1)
    assert picks == {True, False}


@pytest.mark.parametrize("weights", [None, [1.5, 1.5, 0.5, 0.5]], ids=["unweighted", "apply-loss"])
def test_critic_loss_matches_the_hand_computed_value(weights):
    algo = _hand_built_pvp()
    w = None if weights is None else torch.tensor(weights)
    loss, td, proxy, q_human, q_agent = algo.critic_loss(_batch(), N_HUMAN, weights=w)
    expected = _loss_by_hand(weights)
    assert float(loss.detach()) == pytest.approx(expected[0], rel=1e-5)
    assert float(td) == pytest.approx(expected[1], rel=1e-5)
    assert float(proxy) == pytest.approx(expected[2], rel=1e-5)
    assert float(q_human) == pytest.approx(expected[3], rel=1e-5)
    assert float(q_agent) == pytest.approx(expected[4], rel=1e-5)
    assert loss.requires_grad and not td.requires_grad and not proxy.requires_grad
    assert expected[1] > 0 and expected[2] > 0  # neither part is trivially zero


def _critic_entries():
    """(critic j, key, index in the hand dict, index in the stacked torch parameter)."""
    for j in range(2):
        for i in range(2):
            for k in range(2):
                yield j, "w0", (i, k), ("weights", 0, (j, i, k))
        for k in range(2):
            yield j, "b0", (k,), ("biases", 0, (j, 0, k))
            yield j, "w1", (k,), ("weights", 1, (j, k, 0))
        yield j, "b1", (), ("biases", 1, (j, 0, 0))


def _perturbed(j: int, key: str, index: tuple, h: float) -> list[dict]:
    critics = copy.deepcopy(CRITIC)
    if not index:
        critics[j][key] += h
    elif len(index) == 1:
        critics[j][key][index[0]] += h
    else:
        critics[j][key][index[0]][index[1]] += h
    return critics


@pytest.mark.parametrize("weights", [None, [1.5, 1.5, 0.5, 0.5]], ids=["unweighted", "apply-loss"])
def test_critic_gradients_match_finite_differences_of_the_hand_loss(weights):
    algo = _hand_built_pvp()
    w = None if weights is None else torch.tensor(weights)
    loss = algo.critic_loss(_batch(), N_HUMAN, weights=w)[0]
    loss.backward()
    h = 1e-6
    for j, key, index, (kind, layer, at) in _critic_entries():
        slope = (
            _loss_by_hand(weights, _perturbed(j, key, index, h))[0]
            - _loss_by_hand(weights, _perturbed(j, key, index, -h))[0]
        ) / (2 * h)
        grad = getattr(algo.critic, kind)[layer].grad[at]
        assert float(grad) == pytest.approx(slope, rel=1e-4, abs=1e-5), (j, key, index)
    # the targets get no gradient
    assert all(p.grad is None for p in algo.critic_target.parameters())
    assert all(p.grad is None for p in algo.actor_target.parameters())


def test_td_is_masked_at_takeover_starts_and_done_rows_bootstrap_nothing():
    algo = _hand_built_pvp()
    # only row 0 (a takeover start: TD masked, I = 0 in the PVP code's env): nothing to learn
    batch = {key: value[:1] for key, value in _batch().items()}
    _, td, proxy, _, _ = algo.critic_loss(batch, 1, weights=None)
    assert float(td) == 0.0
    assert float(proxy) == 0.0
    # only row 1 (done): the target is 0, td = 0.5 * sum_j Q_j(s, a_b)^2
    batch = {key: value[1:2] for key, value in _batch().items()}
    _, td, _, _, _ = algo.critic_loss(batch, 1, weights=None)
    s, a = BATCH["obs"][1], BATCH["executed_action"][1]
    assert float(td) == pytest.approx(0.5 * sum(q_by_hand(p, s, a) ** 2 for p in CRITIC), rel=1e-5)


def test_a_batch_without_human_rows_has_no_proxy_and_no_q_figures():
    algo = _hand_built_pvp()
    batch = {key: value[2:] for key, value in _batch().items()}
    _, td, proxy, q_human, q_agent = algo.critic_loss(batch, 0, weights=None)
    assert float(proxy) == 0.0
    assert float(td) > 0.0
    assert math.isnan(float(q_human)) and math.isnan(float(q_agent))


# --------------------------------------------------------------------------- buffers and batches
def _transition(obs, next_obs, proposal, executed, takeover, start, terminated=False) -> Transition:
    info = {
        "takeover": takeover,
        "takeover_start": start,
        "proposal": np.array([proposal], np.float32),
        "executed_action": np.array([executed], np.float32),
    }
    return Transition(
        np.array([obs], np.float32), np.array([next_obs], np.float32), 0.0, terminated, False, info
    )


def test_store_routes_human_steps_to_the_human_buffer_with_both_actions():
    algo = PVP(PVPConfig(hidden=[2], buffer_size=16), BOX_1D, BOX_1D, seed=0)
    steps = [
        _transition(0.1, 0.2, -0.5, -0.5, False, False),
        _transition(0.2, 0.3, 0.9, -0.4, True, True),
        _transition(0.3, 0.4, 0.8, -0.3, True, False),
        _transition(0.4, 0.5, 0.1, 0.1, False, False, terminated=True),
        _transition(0.5, 0.6, 0.7, -0.2, True, True),
    ]
    for step in steps:
        algo.store(step)
    human, agent = algo.human_buffer, algo.agent_buffer
    assert (len(human), len(agent)) == (3, 2)
    h, a = (
        {name: array[: len(buffer)].ravel().tolist() for name, array in buffer._arrays.items()}
        for buffer in (human, agent)
    )
    assert h["obs"] == pytest.approx([0.2, 0.3, 0.5])
    assert h["next_obs"] == pytest.approx([0.3, 0.4, 0.6])
    assert h["proposal"] == pytest.approx([0.9, 0.8, 0.7])  # the agent's proposals
    assert h["executed_action"] == pytest.approx([-0.4, -0.3, -0.2])  # what the human did
    assert h["takeover"] == [1.0, 1.0, 1.0]
    assert h["takeover_start"] == [1.0, 0.0, 1.0]
    assert a["obs"] == pytest.approx([0.1, 0.4])
    assert a["proposal"] == a["executed_action"] == pytest.approx([-0.5, 0.1])
    assert a["takeover"] == a["takeover_start"] == [0.0, 0.0]
    assert a["done"] == [0.0, 1.0]
    assert h["done"] == [0.0, 0.0, 0.0]


def test_store_feeds_the_adaptive_ratio_the_takeover_flags():
    config = PVPReweightConfig(
        hidden=[2], buffer_size=16, ratio={"mode": "adaptive", "window": 4, "min": 1, "max": 3}
    )
    algo = PVPReweight(config, BOX_1D, BOX_1D, seed=0)
    for takeover in (True, True, False, False, False, True):
        algo.store(_transition(0.0, 0.0, 0.0, 0.0, takeover, takeover))
    assert algo.ratio.psi_recent == pytest.approx(1 / 4)  # the last 4 flags: F, F, F, T
    assert algo.ratio.value(0.0) == pytest.approx(1 + 2 * 0.25)


def test_replay_buffer_overwrites_the_oldest_rows():
    buffer = ReplayBuffer(3, obs_dim=1, act_dim=1)
    for i in range(5):
        buffer.add(
            obs=[i],
            next_obs=[i],
            proposal=[i],
            executed_action=[i],
            done=0,
            takeover=0,
            takeover_start=0,
        )
    assert len(buffer) == 3
    assert buffer._arrays["obs"][:, 0].tolist() == [3.0, 4.0, 2.0]
    sample = buffer.sample(50, torch.Generator().manual_seed(0))
    assert set(sample["obs"][:, 0].tolist()) <= {2.0, 3.0, 4.0}


def test_next_row_gives_each_row_the_next_rows_observation_as_the_sources_buffers_do():
    """SB3's optimize_memory_usage, by hand: a row's s' is the observation of the next row of
    its buffer; the newest row keeps its own. Steps 0-6 at s = 0.1 * step, s' = s + 0.1: agent
    0-1, human 2-3, agent 4, human 5, agent 6 (in buffers of 3 rows: step 6 overwrites 0)."""
    takeovers = (False, False, True, True, False, True, False)
    config = PVPConfig(hidden=[2], buffer_size=3, next_obs="next_row")
    algo = PVP(config, BOX_1D, BOX_1D, seed=0)
    stored = PVP(config.model_copy(update={"next_obs": "stored"}), BOX_1D, BOX_1D, seed=0)
    for step, takeover in enumerate(takeovers):
        for learner in (algo, stored):
            learner.store(_transition(step / 10, step / 10 + 0.1, 0.0, 0.0, takeover, False))

    def rows(buffer) -> np.ndarray:
        return np.stack([buffer._arrays["obs"][:, 0], buffer._arrays["next_obs"][:, 0]], axis=1)

    np.testing.assert_allclose(rows(algo.human_buffer), [[0.2, 0.3], [0.3, 0.5], [0.5, 0.6]])
    np.testing.assert_allclose(rows(algo.agent_buffer), [[0.6, 0.7], [0.1, 0.4], [0.4, 0.6]])
    np.testing.assert_allclose(rows(stored.agent_buffer), [[0.6, 0.7], [0.1, 0.2], [0.4, 0.5]])
    assert "next_obs" not in stored.config.model_dump()  # the default keeps every run id


def _filled(algo: PVP, n_human: int, n_agent: int) -> PVP:
    for i in range(n_human):
        algo.store(_transition(i / n_human, 0.0, 0.5, -0.5, True, i % 10 == 0))
    for i in range(n_agent):
        algo.store(_transition(-i / n_agent, 0.0, 0.3, 0.3, False, False))
    return algo


def _pvp(config_cls=PVPConfig, **kwargs) -> PVP:
    cls = PVPReweight if config_cls is PVPReweightConfig else PVP
    config = config_cls(hidden=[4], batch_size=128, buffer_size=300, **kwargs)
    return cls(config, BOX_1D, BOX_1D, seed=0)


def test_a_bfloat16_update_is_the_float32_one_to_bfloat16_precision():
    """From the same weights and batch, `precision: bfloat16` gives the float32 update's
    critic loss to 1 in 1,000, and weights no further apart than two Adam steps of opposite
    sign on each of its two updates (4 learning rates); they stay float32. The default keeps
    every run id."""
    rng = np.random.default_rng(0)
    box = gym.spaces.Box(-1.0, 1.0, (8,), np.float32)
    learners = {
        precision: PVP(PVPConfig(hidden=[64, 64], batch_size=64, precision=precision), box, box, 0)
        for precision in ("float32", "bfloat16")
    }
    for _ in range(200):
        obs, proposal, executed = rng.uniform(-1, 1, (3, 8)).astype(np.float32)
        takeover = bool(rng.random() < 0.4)
        info = {"takeover": takeover, "takeover_start": takeover, "proposal": proposal}
        info["executed_action"] = executed if takeover else proposal
        for algo in learners.values():
            algo.store(Transition(obs, obs[::-1].copy(), 0.0, False, False, info))
    losses = {}
    for precision, algo in learners.items():
        algo.update(0.5), algo.update(0.5)  # the second moves the actor (policy delay 2)
        batch = algo.sample(*algo.batch_split(1.0))
        with algo._products():
            losses[precision] = float(algo.critic_loss(batch, 32, None)[0].detach())
    assert losses["bfloat16"] == pytest.approx(losses["float32"], rel=1e-3)
    for name, value in learners["float32"].actor.state_dict().items():
        low = learners["bfloat16"].actor.state_dict()[name]
        assert low.dtype == torch.float32
        assert torch.allclose(low, value, rtol=0.0, atol=4.01e-4), name
    assert "precision" not in learners["float32"].config.model_dump()


@pytest.mark.parametrize(
    ("ratio", "split"),
    [(1.0, (64, 64)), (2.0, (85, 43)), (4.0, (102, 26)), (1000.0, (127, 1))],
)
def test_batch_split_gives_the_human_share_of_the_ratio(ratio, split):
    algo = _filled(_pvp(), 200, 200)
    assert algo.batch_split(ratio) == split
    assert split[0] == min(127, round(128 * ratio / (1 + ratio)))  # r / (1 + r) of 128
    n_human, n_agent = split
    batch = algo.sample(n_human, n_agent)
    assert len(batch["obs"]) == 128
    # the human rows come first
    assert batch["takeover"][:n_human].tolist() == [1.0] * n_human
    assert batch["takeover"][n_human:].tolist() == [0.0] * n_agent


def test_one_ready_buffer_fills_the_whole_batch_and_none_skips_the_update():
    # a buffer is ready when it holds more than a batch (the reference tests pos > batch_size)
    assert _filled(_pvp(), 200, 128).batch_split(2.0) == (128, 0)
    assert _filled(_pvp(), 128, 200).batch_split(2.0) == (0, 128)
    algo = _filled(_pvp(), 128, 128)
    assert algo.batch_split(2.0) == (0, 0)
    assert algo.update(0.5) is False
    assert algo.updates == 0
    algo.store(_transition(0.0, 0.0, 0.5, -0.5, True, False))  # 129 human rows: ready
    assert algo.batch_split(1.0) == (128, 0)
    assert algo.update(0.5) is True
    assert algo.updates == 1


@pytest.mark.parametrize("ratio", [2.0, 4.0])
def test_apply_loss_keeps_batches_50_50_and_weighs_the_samples(ratio):
    algo = _filled(
        _pvp(PVPReweightConfig, ratio={"mode": "fixed", "human_to_agent": ratio}, apply="loss"),
        200,
        200,
    )
    assert algo.batch_split(ratio) == (64, 64)
    weights = algo.sample_weights(64, 64, ratio)
    assert weights[:64].tolist() == pytest.approx([2 * ratio / (1 + ratio)] * 64)
    assert weights[64:].tolist() == pytest.approx([2 / (1 + ratio)] * 64)
    assert float(weights.mean()) == pytest.approx(1.0)
    # the human share of the loss mass is r / (1 + r), as in the logged figure
    assert float(weights[:64].sum() / weights.sum()) == pytest.approx(ratio / (1 + ratio))
    assert algo.update(0.5)
    assert float(algo._stats[0, LOG_FIELDS.index("human_share")]) == pytest.approx(
        ratio / (1 + ratio)
    )
    # one buffer only: the batch is one kind of data, no weights
    assert algo.sample_weights(128, 0, ratio) is None
    # apply: sample gives no weights
    assert _pvp(PVPReweightConfig).sample_weights(64, 64, 2.0) is None


def test_update_logs_the_share_of_the_batch_split():
    algo = _filled(
        _pvp(PVPReweightConfig, ratio={"mode": "fixed", "human_to_agent": 2.0}), 200, 200
    )
    assert algo.update(0.0)
    row = dict(zip(LOG_FIELDS, algo._stats[0].tolist(), strict=True))
    assert row["human_share"] == pytest.approx(85 / 128)
    assert row["ratio"] == 2.0
    # plain PVP: 50/50 batches at ratio 1
    algo = _filled(_pvp(), 200, 200)
    assert algo.update(0.0)
    assert float(algo._stats[0, 0]) == 0.5
    assert algo.curve_extras() == {"ratio": 1.0}


def test_the_bc_term_is_pvp4reals_masked_mean_squared_error_to_the_human_actions():
    human_actions = torch.tensor([[0.8, 0.0], [-0.2, 1.0], [0.3, 0.3]])
    actions = torch.tensor([[0.5, 0.4], [-0.2, 0.0], [0.9, -0.9]])  # the actor's
    intervention = torch.tensor([1.0, 1.0, 0.0])
    # row errors: (0.3^2 + 0.4^2) / 2 = 0.125 and (0 + 1) / 2 = 0.5; the agent row is masked;
    # PVP4Real divides by sum(I) + 1e-5
    expected = (0.125 + 0.5) / (2 + 1e-5)
    assert float(PVP.bc_loss(actions, human_actions, intervention, None)) == pytest.approx(expected)
    weights = torch.tensor([2.0, 1.0, 0.5])
    weighted = (0.25 + 0.5) / (2 + 1e-5)
    assert float(PVP.bc_loss(actions, human_actions, intervention, weights)) == pytest.approx(
        weighted
    )


def test_bc_coef_pulls_the_actor_to_the_human_actions_and_logs_its_loss():
    def filled(**kwargs) -> PVP:  # no proxy loss: only the BC term knows the human's action
        algo = _pvp(learning_rate=1e-2, proxy_coef=0.0, **kwargs)
        for i in range(200):
            algo.store(_transition(i / 200, 0.0, -0.5, 0.9, True, i % 10 == 0))
            algo.store(_transition(-i / 200, 0.0, 0.3, 0.3, False, False))
        return algo

    def human_error(algo) -> float:
        obs = algo.human_buffer.sample(200, torch.Generator().manual_seed(1))["obs"]
        with torch.no_grad():
            return float(((algo.actor(obs) - 0.9) ** 2).mean())

    plain, algo = filled(bc_coef=0.0), filled(bc_coef=10.0)
    before = human_error(algo)
    assert before == human_error(plain)  # the same seed: the same start
    for _ in range(200):
        assert plain.update(0.0) and algo.update(0.0)
    assert human_error(algo) < before / 10
    assert human_error(algo) < human_error(plain) / 10
    assert plain._flush_stats()["bc_loss"] is None  # bc_coef 0: no BC term, no figure
    logged = algo._flush_stats()
    assert 0.0 < logged["bc_loss"] < before
    assert set(PVP.diagnostics) <= set(logged)  # what the report plots is what it logs


# --------------------------------------------------------------------------- on reach-v3
def _session(task, algo, steps: int, seed: int = 0) -> Session:
    human = make_human({"model": "simulated"}, task, seed)
    budget = Budget(env_steps=steps, eval_every=steps, eval_episodes=1, horizon=50)
    return Session(task, human, budget, seed, algo)


def _params(*modules) -> list[torch.Tensor]:
    return [p.detach().clone() for module in modules for p in module.parameters()]


def _same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_an_update_trains_the_critic_and_every_policy_delay_the_actor_and_targets(reach):
    task, (obs_space, act_space) = reach
    tau, delay = 0.1, 3
    config = PVPConfig(hidden=[16, 16], batch_size=8, policy_delay=delay, tau=tau, buffer_size=200)
    algo = PVP(config, obs_space, act_space, seed=0)
    session = _session(task, algo, 200)
    while len(algo.agent_buffer) <= 8:  # random proposals: the human takes most of them over
        algo.store(session.step(algo.rng.uniform(-1.0, 1.0, 4).astype(np.float32)))
    assert len(algo.human_buffer) > 8 and len(algo.agent_buffer) > 8
    targets = (algo.actor_target, algo.critic_target)
    for k in range(1, 2 * delay + 1):
        critic, actor, target = _params(algo.critic), _params(algo.actor), _params(*targets)
        assert algo.update(0.5) is True
        assert algo.updates == k
        assert not _same(critic, _params(algo.critic))
        if k % delay:
            assert _same(actor, _params(algo.actor))
            assert _same(target, _params(*targets))
        else:
            assert not _same(actor, _params(algo.actor))
            online = _params(algo.actor, algo.critic)
            for old, new, now in zip(target, _params(*targets), online, strict=True):
                torch.testing.assert_close(new, (1 - tau) * old + tau * now)


def test_learn_logs_the_pvp_figures_and_the_curve_carries_the_ratio(reach):
    task, (obs_space, act_space) = reach
    config = PVPReweightConfig(
        hidden=[16, 16],
        batch_size=16,
        learning_starts=20,
        log_every=20,
        buffer_size=200,
        ratio={"mode": "scheduled", "start": 4.0, "end": 1.0, "shape": "linear"},
    )
    algo = PVPReweight(config, obs_space, act_space, seed=0)
    session = _session(task, algo, 150)
    algo.learn(session)
    result = session.result()
    assert session.env_steps == 150
    assert algo.updates == 150 - 20  # one gradient step per env step after learning_starts
    rows = result.train_log
    assert len(rows) == algo.updates // 20
    for row in rows:
        assert set(row) == {"env_steps", *LOG_FIELDS}
        assert 0.0 <= row["human_share"] <= 1.0
        assert row["td_loss"] >= 0.0 and row["proxy_loss"] >= 0.0
        assert 1.0 <= row["ratio"] <= 4.0
        assert all(value is None or math.isfinite(value) for value in row.values())
    assert any(row["q_human"] is not None for row in rows)
    ratios = [row["ratio"] for row in rows]
    assert ratios == sorted(ratios, reverse=True) and ratios[0] > ratios[-1]  # 4 -> 1
    assert algo.curve_extras() == {"ratio": pytest.approx(1.0)}  # progress 1 at the last step
    assert [point.env_steps for point in result.curve] == [0, 150]
    assert result.curve[0].extras["ratio"] == 4.0
    assert result.curve[-1].extras["ratio"] == pytest.approx(1.0)


def test_save_and_load_restore_the_policy(reach, tmp_path):
    task, (obs_space, act_space) = reach
    config = PVPConfig(hidden=[16, 16], batch_size=8, learning_starts=10, buffer_size=100)
    algo = PVP(config, obs_space, act_space, seed=0)
    algo.learn(_session(task, algo, 40))
    file = algo.save(tmp_path / "policy")
    assert file == tmp_path / "policy.pt" and file.exists()
    fresh = PVP(config, obs_space, act_space, seed=1)
    obs = np.random.default_rng(0).uniform(-1.0, 1.0, (5, obs_space.shape[0]))
    assert not np.allclose(fresh.act(obs[0]), algo.act(obs[0]))
    fresh.load(tmp_path / "policy")
    for o in obs:
        np.testing.assert_array_equal(fresh.act(o), algo.act(o))


def test_a_nan_loss_stops_the_run(reach):
    task, (obs_space, act_space) = reach
    config = PVPConfig(hidden=[8], batch_size=8, learning_starts=5, log_every=1, buffer_size=100)
    algo = PVP(config, obs_space, act_space, seed=0)
    with torch.no_grad():
        algo.critic.weights[-1].fill_(float("nan"))
    session = _session(task, algo, 100)
    with pytest.raises(TrainingDiverged, match="td_loss"):
        algo.learn(session)
    assert session.env_steps < 100


def test_session_log_refuses_non_finite_values(reach):
    task, (obs_space, act_space) = reach
    session = _session(task, PVP(PVPConfig(hidden=[4]), obs_space, act_space, seed=0), 10)
    session.log(td_loss=0.5, q_human=None)
    assert session.train_log == [{"env_steps": 0, "td_loss": 0.5, "q_human": None}]
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(TrainingDiverged, match="proxy_loss"):
            session.log(td_loss=0.5, proxy_loss=bad)
    assert len(session.train_log) == 1
