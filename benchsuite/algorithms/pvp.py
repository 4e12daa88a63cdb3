"""PVP-TD3 (Proxy Value Propagation) and PVP-reweight (a human:agent ratio on its data).

Faithful to the reference implementation (see the anchors): reward-free TD3 with two replay
buffers. A step in human control goes to the human buffer, every other step to the agent
buffer; both the agent's proposal a_n and the executed action a_b are stored. Per update:

    target   = gamma * (1 - done) * min_j Q'_j(s', clip(pi'(s') + clip(N(0, 0.2), +-0.5), +-1))
    td       = 0.5 * mean_batch[ w * (1 - takeover_start) * (Q_j(s, a_b) - target)^2 ]
    proxy    = mean_batch[ w * I * ((Q_j(s, a_b) - 1)^2 + (Q_j(s, a_n) + 1)^2) ]
    critic   = sum_j (td + proxy_coef * proxy)
    actor    = -mean_batch Q_1(s, pi(s)) + bc_coef * mean_human ||pi(s) - a_b||^2 / dim(a),
               every `policy_delay` updates, then Polyak (tau) targets

with I the per-sample intervention mask (PVP4Real's form; the first release averaged the
proxy term over the whole batch times the intervention fraction) and w the per-sample weight
(1, except with `apply: loss`, which weighs the BC term's rows too). The BC term on the
human rows is the reference code's `add_bc_loss` / `bc_loss_weight` option, off by default
(`bc_coef: 0`, the paper's PVP); the shipped Meta-World suites turn it on (see
docs/algorithms.md, "Learning"). Batches: when both
buffers hold more than a batch, the human share of the batch is r / (1 + r) for the ratio r
in force (1 for `pvp`: 50/50); when only one does, the whole batch comes from it; when
neither does, the update is skipped. With `apply: loss` batches stay 50/50 and human samples
weigh 2r / (1 + r), agent samples 2 / (1 + r).

Why a lean TD3 core and not a subclass of SB3's TD3: one update here runs a second critic
pass (Q of the proposals), two buffers and per-sample masks; SB3's training loop pays per
operation overheads (separate critics, per-parameter Polyak, buffer sampling through
numpy copies) that dominate at batch 128 on one core. The twin critic here is one batched
network and the target update one fused op; `make perf` measures the result against stock
SB3 TD3.
"""

from typing import Literal

import numpy as np
import torch
from pydantic import Field

from benchsuite.algorithms.base import Algorithm, AlgorithmConfig
from benchsuite.algorithms.buffers import ReplayBuffer
from benchsuite.algorithms.networks import TwinCritic, mlp_policy
from benchsuite.algorithms.ratios import FixedRatio, Ratio, RatioConfig
from benchsuite.registry import ALGORITHMS

LOG_FIELDS = ("human_share", "q_human", "q_agent", "td_loss", "proxy_loss", "bc_loss", "ratio")


class PVPConfig(AlgorithmConfig):
    algo: Literal["pvp"] = "pvp"
    hidden: list[int] = Field(default_factory=lambda: [256, 256], description="MLP widths")
    learning_rate: float = Field(1e-4, gt=0.0)
    batch_size: int = Field(128, ge=2)
    gamma: float = Field(0.99, ge=0.0, lt=1.0)
    tau: float = Field(0.005, gt=0.0, le=1.0, description="Polyak factor of the targets")
    buffer_size: int = Field(50_000, ge=1, description="capacity of each of the two buffers")
    learning_starts: int = Field(100, ge=0, description="uniform random proposals before")
    policy_delay: int = Field(2, ge=1, description="critic updates per actor update")
    target_noise: float = Field(0.2, ge=0.0)
    target_noise_clip: float = Field(0.5, ge=0.0)
    proxy_coef: float = Field(1.0, ge=0.0, description="weight of the proxy-value loss")
    q_bound: float = Field(1.0, gt=0.0, description="proxy targets: +q_bound human, -q_bound agent")
    gradient_steps: int = Field(1, ge=1, description="updates per env step")
    action_reg: float = Field(
        1e-3, ge=0.0, description="penalty on the actor's pre-tanh output (0: the reference)"
    )
    bc_coef: float = Field(
        0.0, ge=0.0, description="weight of the actor's BC term on human samples (0: the paper)"
    )
    log_every: int = Field(100, ge=1, description="updates per row of the training log")


class PVPReweightConfig(PVPConfig):
    algo: Literal["pvp_reweight"] = "pvp_reweight"
    ratio: RatioConfig = Field(default_factory=FixedRatio)
    apply: Literal["sample", "loss"] = "sample"


@ALGORITHMS.register("pvp")
class PVP(Algorithm):
    """PVP-TD3: reward-free TD3 with a proxy value on human and agent actions (50/50 batches)."""

    Config = PVPConfig

    def __init__(self, config: PVPConfig, observation_space, action_space, seed: int):
        super().__init__(config, observation_space, action_space, seed)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)
        obs_dim, act_dim = observation_space.shape[0], action_space.shape[0]
        self.actor = mlp_policy(obs_dim, act_dim, config.hidden)
        self.critic = TwinCritic(obs_dim, act_dim, config.hidden)
        self.actor_target = mlp_policy(obs_dim, act_dim, config.hidden)
        self.critic_target = TwinCritic(obs_dim, act_dim, config.hidden)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        for target in (self.actor_target, self.critic_target):
            target.requires_grad_(False)
        self.actor_optimizer = torch.optim.Adam(
            self.actor.parameters(), lr=config.learning_rate, fused=True
        )
        self.critic_optimizer = torch.optim.Adam(
            self.critic.parameters(), lr=config.learning_rate, fused=True
        )
        self._online = [*self.actor.parameters(), *self.critic.parameters()]
        self._targets = [*self.actor_target.parameters(), *self.critic_target.parameters()]
        self.human_buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim)
        self.agent_buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim)
        self.ratio = Ratio(getattr(config, "ratio", FixedRatio(human_to_agent=1.0)), config.q_bound)
        self.weigh_loss = getattr(config, "apply", "sample") == "loss"
        self.updates = 0
        self.ratio_now = self.ratio.value(0.0)
        self._stats = torch.full((config.log_every, len(LOG_FIELDS)), float("nan"))

    def act(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.actor(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))[0].numpy()

    def curve_extras(self) -> dict:
        return {"ratio": self.ratio_now}

    def learn(self, session) -> None:
        cfg = self.config
        total = session.budget.env_steps
        low, high = self.action_space.low, self.action_space.high
        while session.running:
            if session.env_steps < cfg.learning_starts:
                proposal = self.rng.uniform(low, high).astype(np.float32)
            else:
                proposal = self.act(session.obs)
            step = session.step(proposal)
            self.store(step)
            if session.env_steps > cfg.learning_starts:
                for _ in range(cfg.gradient_steps):
                    updated = self.update(session.env_steps / total)
                    if updated and self.updates % cfg.log_every == 0:
                        session.log(**self._flush_stats())

    def preload(self, recording) -> None:
        """The dataset's human rows go to the human buffer, its agent rows to the agent's."""
        takeover = recording["takeover"]
        for buffer, rows in ((self.human_buffer, takeover), (self.agent_buffer, ~takeover)):
            buffer.extend(
                obs=recording["obs"][rows],
                next_obs=recording["next_obs"][rows],
                novice_action=recording["novice_action"][rows],
                behavior_action=recording["actions"][rows],
                done=recording["terminations"][rows],
                takeover=takeover[rows],
                takeover_start=recording["takeover_start"][rows],
            )

    def store(self, step) -> None:
        info = step.info
        buffer = self.human_buffer if info["takeover"] else self.agent_buffer
        buffer.add(
            obs=step.obs,
            next_obs=step.next_obs,
            novice_action=info["novice_action"],
            behavior_action=info["behavior_action"],
            done=step.terminated,
            takeover=info["takeover"],
            takeover_start=info["takeover_start"],
        )
        self.ratio.observe_step(info["takeover"])

    def batch_split(self, ratio: float) -> tuple[int, int]:
        """(human rows, agent rows) of the next batch."""
        size = self.config.batch_size
        human_ready = len(self.human_buffer) > size
        agent_ready = len(self.agent_buffer) > size
        if human_ready and agent_ready:
            n_human = size // 2 if self.weigh_loss else round(size * ratio / (1.0 + ratio))
            n_human = min(size - 1, max(1, n_human))
            return n_human, size - n_human
        if human_ready:
            return size, 0
        if agent_ready:
            return 0, size
        return 0, 0

    def sample(self, n_human: int, n_agent: int) -> dict[str, torch.Tensor]:
        parts = [
            buffer.sample(n, self.generator)
            for buffer, n in ((self.human_buffer, n_human), (self.agent_buffer, n_agent))
            if n > 0
        ]
        if len(parts) == 1:
            return parts[0]
        return {key: torch.cat([part[key] for part in parts]) for key in parts[0]}

    def sample_weights(self, n_human: int, n_agent: int, ratio: float) -> torch.Tensor | None:
        if not (self.weigh_loss and n_human and n_agent):
            return None
        return torch.cat(
            [
                torch.full((n_human,), 2.0 * ratio / (1.0 + ratio)),
                torch.full((n_agent,), 2.0 / (1.0 + ratio)),
            ]
        )

    def update(self, progress: float) -> bool:
        """One gradient step; False when skipped (neither buffer holds a batch yet)."""
        cfg = self.config
        ratio = self.ratio.value(progress)
        self.ratio_now = ratio
        n_human, n_agent = self.batch_split(ratio)
        if n_human + n_agent == 0:
            return False
        batch = self.sample(n_human, n_agent)
        weights = self.sample_weights(n_human, n_agent, ratio)
        critic_loss, td, proxy, q_human, q_agent = self.critic_loss(batch, n_human, weights)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        self.updates += 1
        bc = torch.tensor(float("nan"))
        if self.updates % cfg.policy_delay == 0:
            pre_tanh = self.actor[:-1](batch["obs"])
            actor_loss = -self.critic.q1(batch["obs"], torch.tanh(pre_tanh)).mean()
            actor_loss = actor_loss + cfg.action_reg * (pre_tanh**2).mean()
            if cfg.bc_coef and n_human:
                bc = self.bc_loss(torch.tanh(pre_tanh[:n_human]), batch, n_human, weights)
                actor_loss = actor_loss + cfg.bc_coef * bc
                bc = bc.detach()
            self.actor_optimizer.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_optimizer.step()
            with torch.no_grad():
                torch._foreach_lerp_(self._targets, self._online, cfg.tau)
        if self.ratio.needs_q_values and n_human:
            self.ratio.observe_update(float(q_human), float(q_agent))
        share = n_human / (n_human + n_agent)
        if weights is not None:
            share = float(weights[:n_human].sum() / weights.sum())
        row = (self.updates - 1) % cfg.log_every
        self._stats[row] = torch.stack(
            [torch.tensor(share), q_human, q_agent, td, proxy, bc, torch.tensor(ratio)]
        )
        return True

    def critic_loss(self, batch: dict, n_human: int, weights: torch.Tensor | None):
        """(loss, td, proxy, mean Q_1 of the human actions, mean Q_1 of the agent's proposals
        on the human samples), the last four detached."""
        cfg = self.config
        obs, behavior = batch["obs"], batch["behavior_action"]
        size = len(obs)
        with torch.no_grad():
            noise = torch.randn(behavior.shape, generator=self.generator) * cfg.target_noise
            noise = noise.clamp(-cfg.target_noise_clip, cfg.target_noise_clip)
            next_action = (self.actor_target(batch["next_obs"]) + noise).clamp(-1.0, 1.0)
            next_q = self.critic_target(batch["next_obs"], next_action).min(dim=0).values
            target = cfg.gamma * (1.0 - batch["done"]) * next_q
        # One critic pass over the executed actions of the batch and the proposals of its
        # human rows (the human rows come first in the batch).
        q = self.critic(
            torch.cat([obs, obs[:n_human]]),
            torch.cat([behavior, batch["novice_action"][:n_human]]),
        )
        q_behavior, q_novice = q[:, :size], q[:, size:]
        td_terms = (q_behavior - target) ** 2 * (1.0 - batch["takeover_start"])
        proxy_terms = torch.zeros_like(q_behavior)
        proxy_terms[:, :n_human] = (q_behavior[:, :n_human] - cfg.q_bound) ** 2 + (
            q_novice + cfg.q_bound
        ) ** 2
        if weights is not None:
            td_terms, proxy_terms = td_terms * weights, proxy_terms * weights
        td = 0.5 * td_terms.mean(dim=1).sum()
        proxy = proxy_terms.mean(dim=1).sum()
        loss = td + cfg.proxy_coef * proxy
        nan = torch.tensor(float("nan"))
        q_human = q_behavior[0, :n_human].mean().detach() if n_human else nan
        q_agent = q_novice[0].mean().detach() if n_human else nan
        return loss, td.detach(), proxy.detach(), q_human, q_agent

    @staticmethod
    def bc_loss(actions: torch.Tensor, batch: dict, n_human: int, weights: torch.Tensor | None):
        """Mean squared error of the actor's actions to the human's on the human rows."""
        errors = ((actions - batch["behavior_action"][:n_human]) ** 2).mean(dim=1)
        if weights is not None:
            errors = errors * weights[:n_human]
        return errors.mean()

    def _flush_stats(self) -> dict:
        means = torch.nanmean(self._stats, dim=0).tolist()
        self._stats.fill_(float("nan"))
        row = dict(zip(LOG_FIELDS, means, strict=True))
        for key in ("q_human", "q_agent", "bc_loss"):  # no human sample (or no BC): no figure
            if row[key] != row[key]:
                row[key] = None
        return row

    def policy_state(self) -> dict:
        return {"actor": self.actor.state_dict()}

    def load_policy_state(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])


@ALGORITHMS.register("pvp_reweight")
class PVPReweight(PVP):
    """PVP-TD3 whose batches (or losses) weigh human:agent data by a fixed, scheduled or
    adaptive ratio (the source paper's PVP_reweight at a fixed 2:1)."""

    Config = PVPReweightConfig
