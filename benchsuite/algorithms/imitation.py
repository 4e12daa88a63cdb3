"""Imitation learners from human data: behaviour cloning (`bc`), HG-DAgger (`hg_dagger`) and
Sirius-style weighted BC (`sirius`). They share one MLP policy trained by weighted regression
on (state, action) rows; they differ in which rows they gather and how each row weighs.

- bc: the simulated human in full control (with its epsilon) for `demo_steps` steps; its
  human budget is those steps, so a suite compares it with the intervention methods at equal
  human effort. It refits after each `eval_every` chunk, so its curve shows success against
  human steps.
- hg_dagger (Kelly et al., 2019): optional BC warm start on `initial_demo_steps`; then the
  agent acts and the human gates it through SharedControl; only the human-controlled
  (state, human action) pairs are aggregated, and the agent is refit on the aggregate every
  `refit_every` env steps. Agent-controlled steps are never trained on. Refits are
  incremental: the policy and its optimiser carry over, and a refit takes
  `updates_per_new_row` gradient steps per row that it trains on added since the last fit
  (none when none was added); the first fit, from scratch, takes `updates_per_fit`.
- sirius (Liu et al., RSS 2023): the same data stream as hg_dagger, but every row is kept,
  labelled demo, intervention, pre-intervention (the `pre_window` agent steps before a takeover
  start in the same episode) or rollout, and weighted so that each class takes its target share
  of the loss mass: weight = target share / observed share, uniform sampling. Targets (the
  paper's): intervention 0.5, pre-intervention 0.002, demos their natural share, rollouts the rest.
  It trains on every row; its refits take `updates_per_fit` each by default: incremental
  refits at 0.5 steps per new row (about as many steps a run as hg_dagger's) learned less.
"""

import math

import numpy as np
import torch
from pydantic import Field

from benchsuite.algorithms.base import CPU, Algorithm, AlgorithmConfig, TrainingSession
from benchsuite.algorithms.networks import act_with, mlp_policy
from benchsuite.registry import ALGORITHMS

DEMO, INTERVENTION, PRE_INTERVENTION, ROLLOUT = range(4)


class ImitationConfig(AlgorithmConfig):
    hidden: list[int] = Field(default_factory=lambda: [256, 256], description="MLP widths")
    learning_rate: float = Field(1e-3, gt=0.0, description="Adam's step size")
    batch_size: int = Field(256, ge=1, description="rows per gradient step")
    updates_per_fit: int = Field(
        1000,
        ge=1,
        description="gradient steps per fit (hg_dagger, sirius: of the first fit, from scratch)",
    )


class BCConfig(ImitationConfig):
    algo: str = "bc"
    demo_steps: int = Field(2000, ge=1, description="human budget: demonstration steps")
    demo_until_success: bool = Field(
        True, description="a demonstration ends once it solved the task (more goals per budget)"
    )


class HGDAggerConfig(ImitationConfig):
    algo: str = "hg_dagger"
    initial_demo_steps: int = Field(0, ge=0, description="BC warm start (human steps)")
    demo_until_success: bool = Field(True, description="as bc's, for the warm start")
    refit_every: int = Field(500, ge=1, description="env steps between refits")
    updates_per_new_row: float | None = Field(
        2.0,
        gt=0.0,
        description="gradient steps per trained row (here: human row) added since the last "
        "fit, at each refit after the first (None: updates_per_fit at every refit, a full "
        "refit)",
    )


class SiriusConfig(HGDAggerConfig):
    algo: str = "sirius"
    updates_per_new_row: float | None = Field(
        None,
        gt=0.0,
        description="gradient steps per trained row (here: every row) added since the last "
        "fit, at each refit after the first (None: updates_per_fit at every refit; 0.5 "
        "learned less in suites/imitation-refits.yaml)",
    )
    intervention_share: float = Field(
        0.5, gt=0.0, lt=1.0, description="the intervention rows' share of the sampling weight"
    )
    pre_intervention_share: float = Field(
        0.002,
        ge=0.0,
        lt=1.0,
        description="the pre-intervention rows' share of the sampling weight",
    )
    pre_window: int = Field(15, ge=0, description="agent steps before a takeover start")


class LabelledRows:
    """Rows of (obs, action, label), in the order of the env steps that made them."""

    def __init__(self):
        self.obs: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.labels: list[int] = []

    def add(self, obs, action, label: int) -> None:
        self.obs.append(np.asarray(obs, dtype=np.float32))
        self.actions.append(np.asarray(action, dtype=np.float32))
        self.labels.append(label)

    def mark_pre_intervention(self, window: int, episode_rows: int) -> None:
        """Relabels the agent rows among the last `window` rows of this episode."""
        for i in range(max(0, len(self.labels) - min(window, episode_rows)), len(self.labels)):
            if self.labels[i] == ROLLOUT:
                self.labels[i] = PRE_INTERVENTION

    def __len__(self) -> int:
        return len(self.labels)


class ImitationLearner(Algorithm):
    """An MLP policy fit by weighted regression onto the actions of its LabelledRows."""

    config: ImitationConfig
    preloads_datasets = True

    def __init__(
        self, config: ImitationConfig, observation_space, action_space, seed: int, device=CPU
    ):
        super().__init__(config, observation_space, action_space, seed, device)
        torch.manual_seed(seed)
        self.generator = torch.Generator().manual_seed(seed)  # on the CPU on every device
        obs_dim, act_dim = observation_space.shape[0], action_space.shape[0]
        self.policy = mlp_policy(obs_dim, act_dim, config.hidden).to(device)
        self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=config.learning_rate)
        self.data = LabelledRows()
        self.fits = 0
        self.fitted_rows = 0  # rows of the dataset at the last fit

    def act(self, obs: np.ndarray) -> np.ndarray:
        return act_with(self.policy, obs, self.device)

    def row_weights(self, labels: np.ndarray) -> np.ndarray:
        """Per-row loss weight; rows of weight 0 are left out."""
        return np.isin(labels, (DEMO, INTERVENTION)).astype(np.float32)

    def fit_updates(self) -> int:
        """Gradient steps of the next fit."""
        return self.config.updates_per_fit

    def fit(self, session) -> None:
        updates = self.fit_updates()
        if updates:
            with session.timing("updates"):
                self._fit(session, updates)

    def _fit(self, session, updates: int) -> None:
        labels = np.asarray(self.data.labels)
        weights = self.row_weights(labels)
        rows = np.flatnonzero(weights > 0)
        if len(rows) == 0:
            return
        obs = torch.from_numpy(np.stack(self.data.obs)[rows]).to(self.device)
        actions = torch.from_numpy(np.stack(self.data.actions)[rows]).to(self.device)
        row_weights = torch.from_numpy(weights[rows]).to(self.device)
        # all the fit's batch rows drawn at once (the same draws as one batch at a time) and
        # moved once; the loss summed in float64 on the device, as a Python float would be
        size = (updates, self.config.batch_size)
        indices = torch.randint(0, len(rows), size, generator=self.generator).to(self.device)
        total = torch.zeros((), dtype=torch.float64, device=self.device)
        for index in indices:
            error = ((self.policy(obs[index]) - actions[index]) ** 2).mean(dim=1)
            loss = (row_weights[index] * error).mean()
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            total += loss.detach()
        self.fits += 1
        self.fitted_rows = len(self.data)
        session.log(bc_loss=float(total) / updates, rows=float(len(rows)))

    def preload(self, dataset) -> None:
        """A dataset's rows in order: human-controlled ones as interventions, the others as
        rollouts (which only Sirius trains on, with its pre-intervention window)."""
        episode_rows = 0
        for row in range(len(dataset)):
            self.aggregate(
                dataset["obs"][row],
                dataset["actions"][row],
                dataset["takeover"][row],
                dataset["takeover_start"][row],
                episode_rows,
            )
            episode_rows = 0 if dataset["episode_end"][row] else episode_rows + 1

    def aggregate(self, obs, action, takeover: bool, takeover_start: bool, episode_rows: int):
        """Adds one step of shared control: an intervention row, or a rollout row."""
        if takeover_start:
            self.on_takeover_start(episode_rows)
        self.data.add(obs, action, INTERVENTION if takeover else ROLLOUT)

    def on_takeover_start(self, episode_rows: int) -> None:
        """Called before the row where a takeover starts (`episode_rows` rows into its episode)."""

    def fit_preloaded(self, session) -> None:
        """Fits a preloaded dataset before any online data comes in."""
        if len(self.data):
            self.fit(session)

    def collect_demonstrations(
        self, session, steps: int, refit_every: int | None, until_success: bool
    ) -> None:
        """The human in full control for `steps` steps, refitting every `refit_every` rows;
        with `until_success` each demonstration ends once it solved the task."""
        fitted = True
        for done in range(1, steps + 1):
            if not session.running or session.human_steps_left == 0:
                break
            step = session.step(None)
            self.data.add(step.obs, step.info["executed_action"], DEMO)
            fitted = False
            if until_success and step.info["is_success"]:
                session.end_episode()
            if refit_every and done % refit_every == 0:
                self.fit(session)
                fitted = True
        if not fitted:
            self.fit(session)

    def policy_state(self) -> dict:
        return {"policy": self.policy.state_dict()}

    def load_policy_state(self, state: dict) -> None:
        self.policy.load_state_dict(state["policy"])


@ALGORITHMS.register
class BehaviourCloning(ImitationLearner):
    """Behaviour cloning on demonstrations of the simulated human in full control."""

    Config = BCConfig
    config: BCConfig

    def learn(self, session: TrainingSession) -> None:
        cfg = self.config
        self.fit_preloaded(session)
        self.collect_demonstrations(
            session, cfg.demo_steps, session.budget.eval_every, cfg.demo_until_success
        )


@ALGORITHMS.register
class HGDAgger(ImitationLearner):
    """HG-DAgger: the human gates the agent; BC on the aggregated human-controlled steps."""

    Config = HGDAggerConfig
    config: HGDAggerConfig

    def fit_updates(self) -> int:
        per_row = self.config.updates_per_new_row
        if per_row is None or self.fits == 0:
            return self.config.updates_per_fit
        weights = self.row_weights(np.asarray(self.data.labels))
        new_rows = int(np.count_nonzero(weights[self.fitted_rows :] > 0))
        return math.ceil(round(per_row * new_rows, 9))  # 0.1 * 30 is 3 steps, not 4

    def learn(self, session: TrainingSession) -> None:
        cfg = self.config
        self.fit_preloaded(session)
        if cfg.initial_demo_steps:
            self.collect_demonstrations(
                session, cfg.initial_demo_steps, None, cfg.demo_until_success
            )
        since_fit = 0
        episode_rows = 0
        while session.running:
            step = session.step(self.act(session.obs))
            info = step.info
            self.aggregate(
                step.obs,
                info["executed_action"],
                info["takeover"],
                info["takeover_start"],
                episode_rows,
            )
            episode_rows = 0 if step.terminated or step.truncated else episode_rows + 1
            since_fit += 1
            if since_fit >= cfg.refit_every:
                self.fit(session)
                since_fit = 0
        if since_fit:  # the final policy learns from every step collected
            self.fit(session)


@ALGORITHMS.register
class Sirius(HGDAgger):
    """Sirius-style weighted BC on demos, interventions, pre-interventions and rollouts."""

    Config = SiriusConfig
    config: SiriusConfig

    def on_takeover_start(self, episode_rows: int) -> None:
        self.data.mark_pre_intervention(self.config.pre_window, episode_rows)

    def row_weights(self, labels: np.ndarray) -> np.ndarray:
        cfg = self.config
        observed = np.bincount(labels, minlength=4) / len(labels)
        target = np.zeros(4)
        target[DEMO] = observed[DEMO]
        target[INTERVENTION] = cfg.intervention_share if observed[INTERVENTION] else 0.0
        target[PRE_INTERVENTION] = cfg.pre_intervention_share if observed[PRE_INTERVENTION] else 0.0
        target[ROLLOUT] = max(0.0, 1.0 - target.sum()) if observed[ROLLOUT] else 0.0
        target /= target.sum()
        class_weight = np.divide(target, observed, out=np.zeros(4), where=observed > 0)
        return class_weight[labels].astype(np.float32)
