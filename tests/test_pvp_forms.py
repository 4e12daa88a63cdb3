"""PVP's three forms against independent transcriptions of their sources.

Each transcription below is written the way its source writes it (per critic, with
`F.mse_loss` and its reductions, on plain torch modules), not the way benchsuite computes it:
    reference  metadriverse/pvp, main cace7d1, pvp/pvp_td3.py (PVPTD3.train) with the flags of
               pvp/experiments/metadrive/human_in_the_loop_env.py
    pvp4real   metadriverse/pvp4real, main 157c006, pvp/pvp_td3.py (PVPTD3.train), its env
               pvp/experiments/metadrive/human_in_the_loop_env.py
    paper      the NeurIPS 2023 paper's J^TD + J^PV (expectations over both buffers and over the
               human buffer)
The critic loss, the actor loss and every gradient must agree to 1e-6 on fixed weights and a
literal batch of human rows (one a takeover start), agent rows and episode ends.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import nn
from torch.nn import functional as F

from benchsuite.algorithms.pvp import PVP, PVPConfig, PVPReweight, PVPReweightConfig
from benchsuite.control import Transition

OBS_DIM, ACT_DIM, HIDDEN = 3, 2, 5
OBS_BOX = gym.spaces.Box(-5.0, 5.0, (OBS_DIM,), np.float32)
ACT_BOX = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
GAMMA, PROXY_COEF, BOUND = 0.9, 0.7, 1.0

# Rows 0-2 came from the human buffer, rows 3-5 from the agent buffer. Row 0 is a takeover's
# first step; rows 2 and 5 end their episodes.
TAKEOVER = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
TAKEOVER_START = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
DONE = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0]
N_HUMAN = 3
OBS = [
    [0.5, -1.0, 0.2],
    [1.0, 0.0, -0.5],
    [-0.3, 0.8, 0.1],
    [0.0, 0.4, 1.2],
    [-1.1, -0.2, 0.3],
    [0.7, 0.7, -0.7],
]
NEXT_OBS = [
    [0.6, -0.9, 0.1],
    [0.9, 0.2, -0.4],
    [-0.2, 0.9, 0.0],
    [0.1, 0.5, 1.0],
    [-1.0, -0.1, 0.5],
    [0.8, 0.6, -0.9],
]
# the agent's proposals; on agent rows the executed action is the proposal
NOVICE = [[0.9, -0.4], [-0.6, 0.3], [0.2, 0.8], [0.1, -0.2], [-0.5, 0.5], [0.3, 0.3]]
BEHAVIOR = [[-0.2, 0.5], [0.4, -0.1], [-0.7, 0.0], [0.1, -0.2], [-0.5, 0.5], [0.3, 0.3]]


def _batch() -> dict[str, torch.Tensor]:
    columns = {
        "obs": OBS,
        "next_obs": NEXT_OBS,
        "proposal": NOVICE,
        "executed_action": BEHAVIOR,
        "done": DONE,
        "takeover": TAKEOVER,
        "takeover_start": TAKEOVER_START,
    }
    return {key: torch.tensor(value, dtype=torch.float32) for key, value in columns.items()}


def _built(form: str, bc_coef: float | None = None, q_coef: float = 1.0) -> PVP:
    config = PVPConfig(
        q_coef=q_coef,
        form=form,
        hidden=[HIDDEN],
        target_noise=0.0,
        gamma=GAMMA,
        proxy_coef=PROXY_COEF,
        q_bound=BOUND,
        batch_size=6,
        buffer_size=8,
        bc_coef=bc_coef,
    )
    algo = PVP(config, OBS_BOX, ACT_BOX, seed=0)
    generator = torch.Generator().manual_seed(7)
    with torch.no_grad():  # fixed weights, away from PyTorch's init so nothing is at zero
        for module in (algo.critic, algo.critic_target, algo.actor, algo.actor_target):
            for parameter in module.parameters():
                parameter.copy_(torch.randn(parameter.shape, generator=generator) * 0.6)
    return algo


# ------------------------------------------------------------------- the sources, transcribed
def _critics_of(twin) -> list[nn.Sequential]:
    """The twin critic as two plain MLPs on cat(s, a), as SB3's ContinuousCritic builds them."""
    critics = []
    for j in range(2):
        first, last = nn.Linear(OBS_DIM + ACT_DIM, HIDDEN), nn.Linear(HIDDEN, 1)
        with torch.no_grad():
            first.weight.copy_(twin.weights[0][j].T)
            first.bias.copy_(twin.biases[0][j, 0])
            last.weight.copy_(twin.weights[1][j].T)
            last.bias.copy_(twin.biases[1][j, 0])
        critics.append(nn.Sequential(first, nn.ReLU(), last))
    return critics


def _actor_of(policy) -> nn.Sequential:
    actor = nn.Sequential(
        nn.Linear(OBS_DIM, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, ACT_DIM), nn.Tanh()
    )
    actor.load_state_dict(policy.state_dict())
    return actor


def _transcribed(algo: PVP, form: str, bc_loss_weight: float, only_bc_loss: bool = False):
    """(critic loss, actor loss, critic modules, actor module) computed as the source does."""
    b = _batch()
    critics, actor = _critics_of(algo.critic), _actor_of(algo.actor)
    critic_targets, actor_target = _critics_of(algo.critic_target), _actor_of(algo.actor_target)
    obs, next_obs = b["obs"], b["next_obs"]
    actions_behavior, actions_novice = b["executed_action"], b["proposal"]
    dones = b["done"].reshape(-1, 1)
    takeover, takeover_start = b["takeover"].reshape(-1, 1), b["takeover_start"].reshape(-1, 1)
    with torch.no_grad():
        next_actions = actor_target(next_obs).clamp(-1, 1)  # the smoothing noise is 0 here
        next_q = torch.cat([c(torch.cat([next_obs, next_actions], 1)) for c in critic_targets], 1)
        next_q, _ = torch.min(next_q, dim=1, keepdim=True)
        target_q = 0.0 + (1 - dones) * GAMMA * next_q  # reward-free: r = 0
    q_behavior = [c(torch.cat([obs, actions_behavior], 1)) for c in critics]
    q_novice = [c(torch.cat([obs, actions_novice], 1)) for c in critics]
    critic_loss = []
    for qb, qn in zip(q_behavior, q_novice, strict=True):
        if form == "reference":
            # the env reports takeover = takeover and not takeover_start
            interventions = takeover * (1 - takeover_start)
            stop_td = 1 - takeover_start
            loss = 0.5 * F.mse_loss(stop_td * qb, stop_td * target_q)
            loss = loss + torch.mean(
                interventions * PROXY_COEF * F.mse_loss(qb, BOUND * torch.ones_like(qb))
            )
            loss = loss + torch.mean(
                interventions * PROXY_COEF * F.mse_loss(qn, -BOUND * torch.ones_like(qn))
            )
        elif form == "pvp4real":
            interventions = takeover
            loss = F.mse_loss(qb, target_q)
            loss = loss + torch.mean(
                interventions
                * PROXY_COEF
                * F.mse_loss(qb, BOUND * torch.ones_like(qb), reduction="none")
            )
            loss = loss + torch.mean(
                interventions
                * PROXY_COEF
                * F.mse_loss(qn, -BOUND * torch.ones_like(qb), reduction="none")
            )
        else:  # the paper: J^TD over both buffers + J^PV over the human buffer
            interventions = takeover
            human = takeover[:, 0] == 1
            j_td = ((qb - target_q) ** 2).mean()
            j_pv = ((qb[human] - BOUND) ** 2 + (qn[human] + BOUND) ** 2).mean()
            loss = j_td + PROXY_COEF * j_pv
        critic_loss.append(loss)
    critic_loss = sum(critic_loss)
    new_action = actor(obs)
    actor_loss = -critics[0](torch.cat([obs, new_action], 1)).mean()
    if bc_loss_weight:
        bc_loss = F.mse_loss(actions_behavior, new_action, reduction="none").mean(axis=-1)
        masked = (interventions.flatten() * bc_loss).sum() / (interventions.flatten().sum() + 1e-5)
        actor_loss = masked if only_bc_loss else actor_loss + masked * bc_loss_weight
    return critic_loss, actor_loss, critics, actor


def _close(ours: torch.Tensor, theirs: torch.Tensor) -> None:
    torch.testing.assert_close(ours, theirs, rtol=1e-6, atol=1e-6)


# ------------------------------------------------------------------------------------ tests
CASES = [
    ("reference", None),
    ("paper", None),
    ("pvp4real", 1.0),  # its launch line's bc_loss_weight
    ("pvp4real", None),  # the shipped 20
    ("reference", 5.0),
    ("paper", 2.0),
]


@pytest.mark.parametrize(("form", "bc_coef"), CASES)
def test_each_form_computes_its_source_losses_and_gradients(form, bc_coef):
    algo = _built(form, bc_coef)
    weight = algo.config.bc_coef
    critic_loss, actor_loss, critics, actor = _transcribed(algo, form, weight)
    ours, *_ = algo.critic_loss(_batch(), N_HUMAN, weights=None)
    ours_actor, bc = algo.actor_loss(_batch(), weights=None)
    _close(ours, critic_loss)
    _close(ours_actor, actor_loss)
    assert (bc is None) == (weight == 0.0)

    ours.backward()
    critic_loss.backward()
    for j, critic in enumerate(critics):
        _close(algo.critic.weights[0].grad[j], critic[0].weight.grad.T)
        _close(algo.critic.biases[0].grad[j, 0], critic[0].bias.grad)
        _close(algo.critic.weights[1].grad[j], critic[2].weight.grad.T)
        _close(algo.critic.biases[1].grad[j, 0], critic[2].bias.grad)
    algo.critic.zero_grad()
    for critic in critics:
        critic.zero_grad()
    ours_actor.backward()
    actor_loss.backward()
    for mine, theirs in zip(algo.actor.parameters(), actor.parameters(), strict=True):
        _close(mine.grad, theirs.grad)


def test_q_coef_0_is_pvp4real_s_only_bc_loss_its_hg_dagger_and_bc():
    algo = _built("pvp4real", bc_coef=1.0, q_coef=0.0)
    _, actor_loss, _, actor = _transcribed(algo, "pvp4real", 1.0, only_bc_loss=True)
    ours, bc = algo.actor_loss(_batch(), weights=None)
    _close(ours, actor_loss)
    _close(ours, bc)
    ours.backward()
    actor_loss.backward()
    for mine, theirs in zip(algo.actor.parameters(), actor.parameters(), strict=True):
        _close(mine.grad, theirs.grad)
    with pytest.raises(ValueError, match="nothing to learn from"):
        PVPConfig(form="paper", q_coef=0.0)


def test_the_default_is_the_shipped_pvp_and_the_other_forms_have_no_bc_term():
    """`{algo: pvp}` is the PVP every shipped suite runs (docs/algorithms.md says why);
    PVP4Real's own launch line is `form: pvp4real, bc_coef: 1.0`."""
    assert (PVPConfig().form, PVPConfig().bc_coef) == ("pvp4real", 20.0)
    assert PVPConfig(form="paper").bc_coef == 0.0
    assert PVPConfig(form="reference").bc_coef == 0.0
    assert PVPConfig(form="pvp4real", bc_coef=0.0).bc_coef == 0.0
    assert PVPConfig().action_reg == 0.0


def test_the_three_forms_are_three_different_updates():
    losses = {
        form: float(_built(form).critic_loss(_batch(), N_HUMAN, None)[0].detach())
        for form in ("reference", "paper", "pvp4real")
    }
    assert len({round(value, 6) for value in losses.values()}) == 3


def test_the_reference_masks_the_takeover_start_rows_td_but_its_proxy_term_pulls_it_in_a_batch():
    """Alone, the reference's takeover start row adds nothing to the critic's loss; in a mixed
    batch its TD term stays masked, but mean(I) * mean[PV] (mean over every row) pulls its
    Q-values too: moving its proposal moves the proxy term and not the TD term."""
    algo = _built("reference")
    alone = {key: value[:1] for key, value in _batch().items()}  # the takeover start alone
    loss, td, proxy, _, _ = algo.critic_loss(alone, 1, weights=None)
    assert float(td) == 0.0 and float(proxy) == 0.0 and float(loss.detach()) == 0.0
    for form in ("paper", "pvp4real"):  # their env flags that row as an intervention
        _, td, proxy, _, _ = _built(form).critic_loss(alone, 1, weights=None)
        assert float(td) > 0.0 and float(proxy) > 0.0
    batch = _batch()
    moved = {**batch, "proposal": batch["proposal"].clone()}
    moved["proposal"][0] += 0.5
    _, td, proxy, _, _ = algo.critic_loss(batch, N_HUMAN, weights=None)
    _, td_moved, proxy_moved, _, _ = algo.critic_loss(moved, N_HUMAN, weights=None)
    assert float(td_moved) == float(td) and float(proxy_moved) != float(proxy)


# ------------------------------------------------------------- PVP-reweight at 1:1 is its form
def _transition(rng, takeover: bool, start: bool) -> Transition:
    proposal = rng.uniform(-1, 1, ACT_DIM).astype(np.float32)
    executed = rng.uniform(-1, 1, ACT_DIM).astype(np.float32) if takeover else proposal
    info = {
        "takeover": takeover,
        "takeover_start": start,
        "proposal": proposal,
        "executed_action": executed,
    }
    obs = rng.uniform(-1, 1, OBS_DIM).astype(np.float32)
    next_obs = rng.uniform(-1, 1, OBS_DIM).astype(np.float32)
    return Transition(obs, next_obs, 0.0, bool(rng.random() < 0.05), False, info)


def _trained(algo: PVP, updates: int = 12) -> list[torch.Tensor]:
    rng = np.random.default_rng(3)
    for i in range(60):
        algo.store(_transition(rng, takeover=i % 2 == 0, start=i % 10 == 0))
    for _ in range(updates):
        assert algo.update(0.5)
    return [p.detach().clone() for p in (*algo.actor.parameters(), *algo.critic.parameters())]


@pytest.mark.parametrize("form", ["reference", "paper", "pvp4real"])
@pytest.mark.parametrize("apply", ["sample", "loss"])
@pytest.mark.parametrize("batch_size", [16, 15])  # an odd batch splits alike
def test_pvp_reweight_at_one_to_one_is_its_form_bitwise(form, apply, batch_size):
    common = {"form": form, "hidden": [8], "batch_size": batch_size, "buffer_size": 64}
    plain = _trained(PVP(PVPConfig(**common), OBS_BOX, ACT_BOX, seed=4))
    config = PVPReweightConfig(
        **common, ratio={"mode": "fixed", "human_to_agent": 1.0}, apply=apply
    )
    reweighted = _trained(PVPReweight(config, OBS_BOX, ACT_BOX, seed=4))
    assert all(torch.equal(a, b) for a, b in zip(plain, reweighted, strict=True))
    # and at 2:1 it is not
    config = PVPReweightConfig(
        **common, ratio={"mode": "fixed", "human_to_agent": 2.0}, apply=apply
    )
    other = _trained(PVPReweight(config, OBS_BOX, ACT_BOX, seed=4))
    assert not all(torch.equal(a, b) for a, b in zip(plain, other, strict=True))


def test_a_skipped_update_counts_towards_the_policy_delay_as_in_the_sources():
    algo = PVP(PVPConfig(hidden=[4], batch_size=16, buffer_size=64), OBS_BOX, ACT_BOX, seed=0)
    assert algo.update(0.0) is False  # nothing stored: skipped, but counted
    assert (algo.attempts, algo.updates) == (1, 0)
    rng = np.random.default_rng(0)
    for i in range(40):
        algo.store(_transition(rng, takeover=i % 2 == 0, start=False))
    actor = [p.detach().clone() for p in algo.actor.parameters()]
    assert algo.update(0.0)  # attempt 2: the actor's turn (policy_delay 2)
    assert not all(torch.equal(a, p) for a, p in zip(actor, algo.actor.parameters(), strict=True))
