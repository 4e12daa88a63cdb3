"""PVP-TD3 (Proxy Value Propagation) and PVP-reweight (a human:agent ratio on its data), in
the three published forms of its update (`form:`).

Reward-free TD3 with two replay buffers. A step in human control (a takeover, its first step
included) goes to the human buffer, every other step to the agent buffer; both the agent's
proposal a_n and the executed action a_b are stored. Per update, with y = gamma * (1 - done) *
min_j Q'_j(s', clip(pi'(s') + clip(N(0, 0.2), +-0.5), +-1)), PV_j = (Q_j(s, a_b) - 1)^2 +
(Q_j(s, a_n) + 1)^2 per row, I the form's intervention flag and means over the batch of B rows:

    reference  PVPTD3.train in metadriverse/pvp (main, cace7d1, pvp/pvp_td3.py), with its env's
               flags (pvp/experiments/metadrive/human_in_the_loop_env.py): I = takeover and not
               takeover_start; td = 0.5 * mean[(1 - start) (Q_j - y)^2];
               proxy = mean(I) * mean[PV_j] (mse_loss's mean reduction: agent rows included)
    paper      the NeurIPS 2023 paper's J^TD + J^PV: I = takeover; td = mean[(Q_j - y)^2];
               proxy = sum[I PV_j] / sum[I] (the expectation over the human buffer)
    pvp4real   PVPTD3.train in metadriverse/pvp4real (main, 157c006, pvp/pvp_td3.py), with its
               env's flags: I = takeover; td = mean[(Q_j - y)^2]; proxy = mean[I PV_j]; and the
               actor's masked BC term sum[I ||pi(s) - a_b||^2 / dim(a)] / (sum[I] + 1e-5)

    critic = sum_j (td + proxy_coef * proxy)
    actor  = -q_coef * mean Q_1(s, pi(s)) + bc_coef * masked BC, every `policy_delay` update
             attempts, then Polyak (tau) targets (q_coef 1; 0 is PVP4Real's only_bc_loss)

The defaults are the settings every shipped suite runs, chosen by suites/pvp-forms.yaml
(docs/algorithms.md, "Choosing the shipped settings"): `form: pvp4real` with `bc_coef` 20.
`bc_coef` defaults to the form's: 20 for pvp4real (its launch line's `bc_loss_weight` is 1.0),
0 for the others, whose sources have no BC term; set on another form it adds PVP4Real's term
over that form's I. Batches: when both buffers hold more than a batch, the human share of the batch
is r / (1 + r) for the ratio r in force (1 for `pvp`: 50/50); when only one does, the whole
batch comes from it; when neither does, the update is skipped (its attempt still counts for
the policy delay, as in both sources while a buffer holds a row). With `apply: loss` batches
stay 50/50 and each row's TD, PV and BC terms are weighed 2r / (1 + r) (human rows) or
2 / (1 + r) (agent rows). What differs from each source (the stored next observation,
readiness, `action_reg`, ...) is listed in docs/algorithms.md, "What differs from the
sources".

Why a lean TD3 core and not a subclass of SB3's TD3: one update here runs a second critic
pass (Q of the proposals), two buffers and per-sample masks; SB3's training loop pays per
operation overheads (separate critics, per-parameter Polyak, buffer sampling through
numpy copies) that dominate at batch 128 on one core. The twin critic here is one batched
network and the target update one fused op; `make perf` measures the result against stock
SB3 TD3.
"""

import contextlib
from typing import Literal

import numpy as np
import torch
from pydantic import Field, model_validator

from benchsuite.algorithms.base import CPU, Algorithm, AlgorithmConfig, TrainingSession
from benchsuite.algorithms.buffers import ReplayBuffer
from benchsuite.algorithms.networks import TwinCritic, act_with, mlp_policy
from benchsuite.algorithms.ratios import FixedRatio, Ratio, RatioConfig
from benchsuite.registry import ALGORITHMS

DIAGNOSTICS = ("q_human", "q_agent", "td_loss", "proxy_loss", "bc_loss", "ratio")
LOG_FIELDS = ("human_share", *DIAGNOSTICS)

Form = Literal["reference", "paper", "pvp4real"]
FORM_BC_COEF = {"reference": 0.0, "paper": 0.0, "pvp4real": 20.0}
FORM_TD_SCALE = {"reference": 0.5, "paper": 1.0, "pvp4real": 1.0}
BC_EPSILON = 1e-5  # PVP4Real's guard in the masked BC mean


class PVPConfig(AlgorithmConfig):
    algo: str = "pvp"
    form: Form = Field(
        "pvp4real",
        description="which published update: the paper's equations, the PVP code's, PVP4Real's",
    )
    hidden: list[int] = Field(default_factory=lambda: [256, 256], description="MLP widths")
    learning_rate: float = Field(1e-4, gt=0.0, description="Adam's step size, actor and critic")
    batch_size: int = Field(128, ge=2, description="rows per update, both buffers together")
    gamma: float = Field(0.99, ge=0.0, lt=1.0, description="discount of the TD target")
    tau: float = Field(0.005, gt=0.0, le=1.0, description="Polyak factor of the targets")
    buffer_size: int = Field(50_000, ge=1, description="capacity of each of the two buffers")
    learning_starts: int = Field(100, ge=0, description="uniform random proposals before")
    policy_delay: int = Field(2, ge=1, description="critic update attempts per actor update")
    target_noise: float = Field(0.2, ge=0.0, description="std of the target policy's noise")
    target_noise_clip: float = Field(0.5, ge=0.0, description="clip of the target policy's noise")
    proxy_coef: float = Field(1.0, ge=0.0, description="weight of the proxy-value loss")
    q_bound: float = Field(1.0, gt=0.0, description="proxy targets: +q_bound human, -q_bound agent")
    gradient_steps: int = Field(1, ge=1, description="updates per env step")
    action_reg: float = Field(
        0.0, ge=0.0, description="penalty on the actor's pre-tanh output (in no source: 0)"
    )
    bc_coef: float | None = Field(
        None,
        ge=0.0,
        description="weight of the actor's masked BC term (default: the form's, 20 for pvp4real, "
        "0 for the others)",
    )
    q_coef: float = Field(
        1.0,
        ge=0.0,
        exclude_if=lambda value: value == 1.0,  # a run that keeps it keeps its id
        description="weight of -Q_1(s, pi(s)) in the actor's loss (0: the masked BC term alone, "
        "PVP4Real's only_bc_loss, which its scripts run as HG-DAgger and BC)",
    )
    next_obs: Literal["stored", "next_row"] = Field(
        "stored",
        exclude_if=lambda value: value == "stored",  # a run that keeps it keeps its id
        description="a row's s': its transition's own (stored), or the observation of the next "
        "row of its buffer (next_row: SB3's optimize_memory_usage, as in both sources)",
    )
    precision: Literal["float32", "bfloat16"] = Field(
        "float32",
        exclude_if=lambda value: value == "float32",  # a run that keeps it keeps its id
        description="the update's matrix products: float32, or bfloat16 (autocast; the weights, "
        "the optimiser and the losses stay float32)",
    )
    log_every: int = Field(100, ge=1, description="updates per row of the training log")

    def data_ratio(self) -> RatioConfig:
        """The human:agent ratio the learner weighs its data by: 1:1 (50/50 batches)."""
        return FixedRatio(human_to_agent=1.0)

    @property
    def weighs_loss(self) -> bool:
        """True: the ratio weighs each row's loss in 50/50 batches, not the batch's rows."""
        return False

    @property
    def fixed_human_to_agent(self) -> float | None:
        ratio = self.data_ratio()
        return ratio.human_to_agent if isinstance(ratio, FixedRatio) else None

    @model_validator(mode="after")
    def _form_defaults(self):
        if self.bc_coef is None:
            self.bc_coef = FORM_BC_COEF[self.form]
        if self.q_coef == 0.0 and self.bc_coef == 0.0:
            raise ValueError("q_coef 0 with bc_coef 0 leaves the actor nothing to learn from")
        return self


class PVPReweightConfig(PVPConfig):
    algo: str = "pvp_reweight"
    ratio: RatioConfig = Field(
        default_factory=FixedRatio,
        description="the human:agent ratio r: {mode: fixed | scheduled | adaptive, ...}",
    )
    apply: Literal["sample", "loss"] = Field(
        "sample",
        description="sample: a human share r / (1 + r) of each batch; loss: 50/50 batches, "
        "each row's loss weighed by 2r / (1 + r) or 2 / (1 + r)",
    )

    def data_ratio(self) -> RatioConfig:
        return self.ratio

    @property
    def weighs_loss(self) -> bool:
        return self.apply == "loss"


@ALGORITHMS.register
class PVP(Algorithm):
    """PVP-TD3: reward-free TD3 with a proxy value on human and agent actions (50/50 batches)."""

    Config = PVPConfig
    config: PVPConfig
    preloads_datasets = True
    diagnostics = DIAGNOSTICS

    def __init__(self, config: PVPConfig, observation_space, action_space, seed: int, device=CPU):
        super().__init__(config, observation_space, action_space, seed, device)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)  # on the CPU on every device
        obs_dim, act_dim = observation_space.shape[0], action_space.shape[0]
        self.actor = mlp_policy(obs_dim, act_dim, config.hidden).to(device)
        self.critic = TwinCritic(obs_dim, act_dim, config.hidden).to(device)
        self.actor_target = mlp_policy(obs_dim, act_dim, config.hidden).to(device)
        self.critic_target = TwinCritic(obs_dim, act_dim, config.hidden).to(device)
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
        self._online: list[torch.Tensor] = [*self.actor.parameters(), *self.critic.parameters()]
        self._targets: list[torch.Tensor] = [
            *self.actor_target.parameters(),
            *self.critic_target.parameters(),
        ]
        next_row = config.next_obs == "next_row"
        self.human_buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim, next_row)
        self.agent_buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim, next_row)
        self.ratio = Ratio(config.data_ratio(), config.q_bound)
        self.weigh_loss = config.weighs_loss
        self.updates = 0  # gradient steps taken
        self.attempts = 0  # update calls, skipped ones included: the policy delay counts these
        self.ratio_now = self.ratio.value(0.0)
        self.low_precision = config.precision == "bfloat16"  # the update's products (perf flips it)
        self._nan = torch.tensor(float("nan"), device=device)
        self._stats = torch.full((config.log_every, len(LOG_FIELDS)), float("nan"), device=device)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return act_with(self.actor, obs, self.device)

    def curve_extras(self) -> dict:
        return {"ratio": self.ratio_now}

    def learn(self, session: TrainingSession) -> None:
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
                with session.timing("updates"):
                    for _ in range(cfg.gradient_steps):
                        if not self.update(session.env_steps / total):
                            break  # neither buffer holds a batch yet (the sources break too)
                        if self.updates % cfg.log_every == 0:
                            session.log(**self._flush_stats())

    def preload(self, dataset) -> None:
        """The dataset's human rows go to the human buffer, its agent rows to the agent's."""
        takeover = dataset["takeover"]
        for buffer, rows in ((self.human_buffer, takeover), (self.agent_buffer, ~takeover)):
            buffer.extend(
                obs=dataset["obs"][rows],
                next_obs=dataset["next_obs"][rows],
                proposal=dataset["proposal"][rows],
                executed_action=dataset["actions"][rows],
                done=dataset["terminations"][rows],
                takeover=takeover[rows],
                takeover_start=dataset["takeover_start"][rows],
            )

    def store(self, step) -> None:
        info = step.info
        buffer = self.human_buffer if info["takeover"] else self.agent_buffer
        buffer.add(
            obs=step.obs,
            next_obs=step.next_obs,
            proposal=info["proposal"],
            executed_action=info["executed_action"],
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
            share = 1.0 if self.weigh_loss else ratio  # loss: 50/50, as pvp splits an odd batch
            n_human = round(size * share / (1.0 + share))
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
            batch = parts[0]
        else:
            batch = {key: torch.cat([part[key] for part in parts]) for key in parts[0]}
        return {key: column.to(self.device) for key, column in batch.items()}

    def sample_weights(self, n_human: int, n_agent: int, ratio: float) -> torch.Tensor | None:
        if not (self.weigh_loss and n_human and n_agent):
            return None
        return torch.cat(
            [
                torch.full((n_human,), 2.0 * ratio / (1.0 + ratio), device=self.device),
                torch.full((n_agent,), 2.0 / (1.0 + ratio), device=self.device),
            ]
        )

    def update(self, progress: float) -> bool:
        """One gradient step; False when skipped (neither buffer holds a batch yet). Every
        call counts towards the policy delay, a skipped one too (`_n_updates` in the sources)."""
        cfg = self.config
        ratio = self.ratio.value(progress)
        self.ratio_now = ratio
        self.attempts += 1
        n_human, n_agent = self.batch_split(ratio)
        if n_human + n_agent == 0:
            return False
        batch = self.sample(n_human, n_agent)
        weights = self.sample_weights(n_human, n_agent, ratio)
        with self._products():
            critic_loss, td, proxy, q_human, q_agent = self.critic_loss(batch, n_human, weights)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()
        self.updates += 1
        bc = self._nan
        if self.attempts % cfg.policy_delay == 0:
            with self._products():
                actor_loss, bc_term = self.actor_loss(batch, weights)
            if bc_term is not None:
                bc = bc_term.detach()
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
        figures = torch.tensor([share, ratio], device=self.device)
        self._stats[row] = torch.stack([figures[0], q_human, q_agent, td, proxy, bc, figures[1]])
        return True

    def _products(self) -> contextlib.AbstractContextManager:
        """The context of the losses' forward passes: bfloat16 matrix products with
        `precision: bfloat16` (the network outputs are cast back to float32); in float32,
        nothing to enter on the training loop's path."""
        if not self.low_precision:
            return contextlib.nullcontext()
        return torch.autocast(self.device.type, torch.bfloat16)

    def intervention(self, batch: dict) -> torch.Tensor:
        """The form's I per row: the PVP code's env clears it on a takeover's first step."""
        if self.config.form == "reference":
            return batch["takeover"] * (1.0 - batch["takeover_start"])
        return batch["takeover"]

    def critic_loss(self, batch: dict, n_human: int, weights: torch.Tensor | None):
        """(loss, td, proxy, mean Q_1 of the human actions, mean Q_1 of the agent's proposals
        on the human rows), the last four detached; the human rows come first in the batch."""
        cfg = self.config
        obs, executed = batch["obs"], batch["executed_action"]
        size = len(obs)
        with torch.no_grad():
            noise = torch.randn(executed.shape, generator=self.generator).to(self.device)
            noise = noise * cfg.target_noise
            noise = noise.clamp(-cfg.target_noise_clip, cfg.target_noise_clip)
            next_action = (self.actor_target(batch["next_obs"]).float() + noise).clamp(-1.0, 1.0)
            next_q = self.critic_target(batch["next_obs"], next_action).float().min(dim=0).values
            target = cfg.gamma * (1.0 - batch["done"]) * next_q
        # one critic pass over the executed actions and the proposals of every row
        q = self.critic(torch.cat([obs, obs]), torch.cat([executed, batch["proposal"]])).float()
        q_executed, q_proposal = q[:, :size], q[:, size:]
        td_rows = (q_executed - target) ** 2
        if cfg.form == "reference":
            td_rows = td_rows * (1.0 - batch["takeover_start"])
        pv_rows = (q_executed - cfg.q_bound) ** 2 + (q_proposal + cfg.q_bound) ** 2
        if weights is not None:
            td_rows, pv_rows = td_rows * weights, pv_rows * weights
        intervention = self.intervention(batch)
        td = FORM_TD_SCALE[cfg.form] * td_rows.mean(dim=1).sum()
        if cfg.form == "reference":
            proxy = intervention.mean() * pv_rows.mean(dim=1).sum()
        elif cfg.form == "paper":
            proxy = (pv_rows * intervention).sum(dim=1).sum() / intervention.sum().clamp(min=1.0)
        else:
            proxy = (pv_rows * intervention).mean(dim=1).sum()
        loss = td + cfg.proxy_coef * proxy
        q_human = q_executed[0, :n_human].mean().detach() if n_human else self._nan
        q_agent = q_proposal[0, :n_human].mean().detach() if n_human else self._nan
        return loss, td.detach(), proxy.detach(), q_human, q_agent

    def actor_loss(self, batch: dict, weights: torch.Tensor | None):
        """(loss, the masked BC term or None when bc_coef is 0)."""
        cfg = self.config
        pre_tanh = self.actor[:-1](batch["obs"]).float()
        actions = torch.tanh(pre_tanh)
        q1 = self.critic.q1(batch["obs"], actions).float() if cfg.q_coef else None
        loss = -cfg.q_coef * q1.mean() if q1 is not None else 0.0
        if cfg.action_reg:
            loss = loss + cfg.action_reg * (pre_tanh**2).mean()
        if not cfg.bc_coef:
            return loss, None
        bc = self.bc_loss(actions, batch["executed_action"], self.intervention(batch), weights)
        return loss + cfg.bc_coef * bc, bc

    @staticmethod
    def bc_loss(
        actions: torch.Tensor,
        human_actions: torch.Tensor,
        intervention: torch.Tensor,
        weights: torch.Tensor | None,
    ) -> torch.Tensor:
        """PVP4Real's masked BC: the mean squared error to the executed actions over the rows
        with I = 1, sum[I e] / (sum[I] + 1e-5)."""
        errors = ((actions - human_actions) ** 2).mean(dim=1) * intervention
        if weights is not None:
            errors = errors * weights
        return errors.sum() / (intervention.sum() + BC_EPSILON)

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


@ALGORITHMS.register
class PVPReweight(PVP):
    """PVP-TD3 whose batches (or losses) weigh human:agent data by a fixed, scheduled or
    adaptive ratio (the source paper's PVP_reweight at a fixed 2:1)."""

    Config = PVPReweightConfig
    config: PVPReweightConfig
