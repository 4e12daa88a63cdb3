"""The simulated human: an expert with a tunable error rate (epsilon) and miss rate (kappa).

At every step the agent proposes an action; the human judges it with its intention rule C and
decides whether to step in (eq. 3 of the source paper):
- a proposal that violates C: the human steps in with probability 1 - kappa;
- a compliant proposal: it steps in with probability `false_alarm` (default 0).
In control, the human issues the expert's action, except with probability epsilon a mistake:
drawn from the chosen kind (uniform random action, expert plus Gaussian noise, no-op) until C
flags it, up to `mistake_tries` draws; a mistake that cannot be made to violate C in a state
is issued anyway and counted in `unrealised_mistakes`, so epsilon-hat shows the shortfall.

Takeover dynamics: a takeover lasts at least `takeover_steps`; with `release: after` the human
then decides afresh, with `release: compliant` it keeps control until the agent's proposals
were compliant for `release_compliant_steps` steps in a row. `delay` steps pass between the
decision to step in and the takeover (from agent control; a human already in control that
decides to keep it simply stays). The defaults (1 step, after, no delay) give a fresh
decision at every step: exactly eq. 3.

Fatigue (off by default): a workload L in [0, 1] rises by `rate` per human-controlled step and
falls by `recovery` per agent-controlled step; the human then errs and misses at
    epsilon_t = epsilon + (1 - epsilon) * epsilon_gain * L
    kappa_t = kappa + (1 - kappa) * kappa_gain * L
"""

from dataclasses import replace
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from benchsuite.errors import BadInput
from benchsuite.humans.base import Human, HumanStep
from benchsuite.humans.rules import make_rule
from benchsuite.registry import HUMANS, TASKS
from benchsuite.tasks import Advice, Advisor, Task
from benchsuite.tasks.checkpoint import file_hash


class FatigueConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    rate: float = Field(0.01, ge=0.0, le=1.0, description="workload added per human step")
    recovery: float = Field(0.005, ge=0.0, le=1.0, description="workload removed per idle step")
    epsilon_gain: float = Field(0.5, ge=0.0, le=1.0, description="share of 1 - epsilon at L = 1")
    kappa_gain: float = Field(0.5, ge=0.0, le=1.0, description="share of 1 - kappa at L = 1")


class ExpertCheckpoint(BaseModel):
    model_config = ConfigDict(extra="forbid")

    checkpoint: str = Field(description="path of a Stable-Baselines3 PPO file (model.save's zip)")
    content_hash: str | None = Field(
        None, pattern=r"^[0-9a-f]{64}$", description="the file's SHA-256 (set by planning)"
    )


class SimulatedHumanConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    model: Literal["simulated"] = "simulated"
    epsilon: float = Field(
        0.0, ge=0.0, le=1.0, description="probability an issued action is a mistake"
    )
    kappa: float = Field(
        0.0, ge=0.0, le=1.0, description="probability of missing an undesired proposal"
    )
    false_alarm: float = Field(
        0.0, ge=0.0, le=1.0, description="probability of stepping in on a fine one"
    )
    rule: Literal["direction", "gap_linf", "gap_l2", "density"] | None = Field(
        None, description="the intention rule C; None: the task's (direction on Meta-World)"
    )
    threshold: float | None = Field(None, description="the rule's threshold; None: its default")
    std_floor: list[float] | None = Field(
        None,
        min_length=1,
        exclude_if=lambda value: value is None,
        description="a floor on a Gaussian expert's std, per action dimension (one value: "
        "all), for the density rule and the drawn takeover action; None: the expert's own",
    )
    expert: ExpertCheckpoint | None = Field(
        None,
        exclude_if=lambda value: value is None,  # a run that uses none keeps its id
        description="the expert the human consults, {checkpoint: PATH}: an SB3 PPO policy; "
        "None: the task's own",
    )
    takeover_action: Literal["mean", "sample"] = Field(
        "mean",
        exclude_if=lambda value: value == "mean",
        description="what the human issues in control: the expert's action (its Gaussian's "
        "mean), or a draw from that Gaussian (PVP4Real's driver)",
    )
    gaussian_mean: Literal["clipped", "raw"] = Field(
        "clipped",
        exclude_if=lambda value: value == "clipped",
        description="where a Gaussian expert's density rule and drawn takeover action are "
        "centred: its mean clipped to the action box, or its raw mean (PVP4Real's driver); "
        "what the human issues is clipped to the box either way",
    )
    mistake: Literal["uniform", "noise", "noop"] = Field(
        "uniform",
        description="what a mistake is: a uniform random action, the expert's plus "
        "N(0, mistake_scale), or no motion",
    )
    mistake_scale: float = Field(0.5, gt=0.0, description="std of the `noise` mistake")
    mistake_tries: int = Field(50, ge=1, description="draws to find a mistake that violates C")
    takeover_steps: int = Field(1, ge=1, description="minimum length of a takeover")
    release: Literal["after", "compliant"] = Field(
        "after",
        description="after: decide afresh once the minimum length is over; compliant: keep "
        "control until the proposals were compliant release_compliant_steps times in a row",
    )
    release_compliant_steps: int = Field(3, ge=1, description="k of `release: compliant`")
    delay: int = Field(0, ge=0, description="steps from the decision to the takeover")
    fatigue: FatigueConfig | None = Field(
        None, description="{rate, recovery, epsilon_gain, kappa_gain}; None: no fatigue"
    )

    @model_validator(mode="after")
    def _threshold_in_range(self) -> "SimulatedHumanConfig":
        if self.rule is not None:  # else checked once the task's rule is known
            check_threshold(self.rule, self.threshold)
        return self


def check_threshold(rule: str, threshold: float | None) -> None:
    """A ValueError when `threshold` is out of `rule`'s range (None: the rule's default)."""
    if threshold is None:
        return
    if rule == "direction" and not -1.0 <= threshold < 1.0:
        raise ValueError(f"threshold of rule 'direction' is a cosine in [-1, 1), got {threshold}")
    if rule != "direction" and threshold <= 0.0:
        kind = "density" if rule == "density" else "distance"
        raise ValueError(f"threshold of rule {rule!r} is a {kind} > 0, got {threshold}")


def task_rule(rule: str | None, task: Task) -> str:
    """The rule a human uses on `task`: its own, or the task's default."""
    return rule or task.default_rule


def on_task(config: SimulatedHumanConfig, task: Task) -> SimulatedHumanConfig:
    """The config as it runs on `task`, the rule it uses written in. Bad input: a rule that
    cannot judge the task's actions, a threshold out of its range, an expert file that cannot
    advise on the task, a drawn takeover action or the density rule without a Gaussian
    expert."""
    rule = task_rule(config.rule, task)
    gaussian = config.expert is not None or task.gaussian_expert
    rules = list(task.rules)
    if config.expert is not None and "density" not in rules:
        rules.append("density")
    if rule not in rules:
        raise BadInput(
            f"rule {rule!r} cannot judge the actions of {task.name}; rules for "
            f"{task.family} tasks: {', '.join(rules)}"
        )
    try:
        check_threshold(rule, config.threshold)
    except ValueError as error:
        message = str(error)
        if config.rule is None:
            message += f" ({rule!r} is the default rule of {task.family} tasks)"
        raise BadInput(message) from None
    if config.std_floor is not None:
        if not gaussian:
            raise BadInput(
                f"std_floor floors a Gaussian expert's std; {task.name}'s own expert is "
                "scripted: name one with expert: {checkpoint: PATH}"
            )
        if min(config.std_floor) <= 0.0:
            raise BadInput(f"std_floor holds stds > 0, got {config.std_floor}")
    if config.gaussian_mean == "raw" and not gaussian:
        raise BadInput(
            f"gaussian_mean 'raw' centres a Gaussian expert's density; {task.name}'s own "
            "expert is scripted: name one with expert: {checkpoint: PATH}"
        )
    if config.takeover_action == "sample" and not gaussian:
        raise BadInput(
            f"takeover_action 'sample' draws from a Gaussian expert; {task.name}'s own expert "
            "is scripted: name one with expert: {checkpoint: PATH}, or use 'mean'"
        )
    if config.expert is not None:
        task.make_advisor(checkpoint_path(config.expert))  # reads the file, checks its inputs
    else:
        task.require_own_expert()
    return config.model_copy(update={"rule": rule})


def checkpoint_path(expert: ExpertCheckpoint | None) -> Path | None:
    return None if expert is None else Path(expert.checkpoint)


def with_content_hash(config: SimulatedHumanConfig) -> SimulatedHumanConfig:
    """The config with its expert file's SHA-256 written in (one it already pins must match)."""
    if config.expert is None:
        return config
    path = Path(config.expert.checkpoint)
    actual = file_hash(path)
    pinned = config.expert.content_hash
    if pinned is not None and pinned != actual:
        raise BadInput(
            f"expert checkpoint {path} has content hash {actual[:12]}, not the {pinned[:12]} "
            "the suite pins"
        )
    expert = config.expert.model_copy(update={"content_hash": actual})
    return config.model_copy(update={"expert": expert})


def floored(advisor: Advisor, std_floor: list[float] | None) -> Advisor:
    """The advisor with its Gaussian's std raised to `std_floor` (None: as it is)."""
    if std_floor is None:
        return advisor
    floor = np.asarray(std_floor, dtype=np.float64)

    def advise(obs: np.ndarray) -> Advice:
        advice = advisor(obs)
        if advice.std is None:
            raise ValueError("std_floor needs an expert with a Gaussian policy")
        return replace(advice, std=np.maximum(advice.std, floor))

    return advise


def centred(advisor: Advisor, gaussian_mean: str) -> Advisor:
    """The advisor whose advice is centred where `gaussian_mean` says: on the expert's
    clipped action (as it is), or on its Gaussian's raw mean ("raw")."""
    if gaussian_mean == "clipped":
        return advisor

    def advise(obs: np.ndarray) -> Advice:
        advice = advisor(obs)
        return advice if advice.mean is None else replace(advice, action=advice.mean)

    return advise


HUMAN_STREAM = 1
"""The human's draws come from their own stream of the run's seed, apart from the learner's."""


@HUMANS.register
class SimulatedHuman(Human[SimulatedHumanConfig]):
    """Scripted expert with tunable epsilon, kappa, false alarms, takeover dynamics and fatigue."""

    Config = SimulatedHumanConfig

    def __init__(self, config: SimulatedHumanConfig, task: Task, seed: int):
        self.config = config = on_task(config, task)
        self.rule = make_rule(task_rule(config.rule, task), config.threshold)
        advisor = task.make_advisor(checkpoint_path(config.expert))
        self.advisor = centred(floored(advisor, config.std_floor), config.gaussian_mean)
        self.rng = np.random.default_rng([seed, HUMAN_STREAM])
        self.workload = 0.0
        self.mistakes = 0
        self.unrealised_mistakes = 0
        self.reset()

    @classmethod
    def resolve(cls, config: SimulatedHumanConfig, task: str) -> SimulatedHumanConfig:
        """The config as it runs on `task`, its expert file's hash written in (planning hashes
        it)."""
        return with_content_hash(on_task(config, TASKS.get(task)))

    @classmethod
    def simulated_specs(cls, spec: dict) -> list[tuple[tuple[str, ...], dict]]:
        return [((), spec)]

    def reset(self) -> None:
        """A new episode: no takeover in progress (workload carries over)."""
        self._in_control = False
        self._control_left = 0
        self._compliant_streak = 0
        self._pending: int | None = None

    def violates(self, obs: np.ndarray, action: np.ndarray) -> bool:
        return self.rule.violates(action, self.advisor(obs))

    @property
    def epsilon_now(self) -> float:
        return self._fatigued(self.config.epsilon, "epsilon_gain")

    @property
    def kappa_now(self) -> float:
        return self._fatigued(self.config.kappa, "kappa_gain")

    def step(self, obs: np.ndarray, proposal: np.ndarray | None) -> HumanStep:
        """Judges the agent's proposal and decides; `proposal` None puts the human in full
        control (a demonstration): it acts, with its epsilon, and no decision is made."""
        advice = self.advisor(obs)
        if proposal is None:
            issued = self._issue(advice)
            self._update_workload(True)
            return HumanStep(True, False, False, issued, False, self.rule.violates(issued, advice))
        agent_violation = self.rule.violates(proposal, advice)
        takeover, decision, step_in = self._gate(agent_violation)
        action: np.ndarray | None = None
        action_violation = False
        if takeover:
            action = self._issue(advice)
            action_violation = self.rule.violates(action, advice)
        self._update_workload(takeover)
        return HumanStep(takeover, decision, step_in, action, agent_violation, action_violation)

    def _gate(self, agent_violation: bool) -> tuple[bool, bool, bool]:
        """(takeover, decision, step_in) for this step, advancing the takeover state."""
        cfg = self.config
        if self._in_control and self._holds_control():
            self._control_left -= 1
            self._compliant_streak = 0 if agent_violation else self._compliant_streak + 1
            return True, False, False
        was_in_control, self._in_control = self._in_control, False
        if self._pending is not None:
            self._pending -= 1
            if self._pending > 0:
                return False, False, False
            self._pending = None
            self._start_takeover(agent_violation)
            return True, False, False
        step_in = self.rng.random() < (1.0 - self.kappa_now if agent_violation else cfg.false_alarm)
        if not step_in:
            return False, True, False
        if cfg.delay > 0 and not was_in_control:  # already in control: it simply stays
            self._pending = cfg.delay
            return False, True, True
        self._start_takeover(agent_violation)
        return True, True, True

    def _holds_control(self) -> bool:
        if self._control_left > 0:
            return True
        return (
            self.config.release == "compliant"
            and self._compliant_streak < self.config.release_compliant_steps
        )

    def _start_takeover(self, agent_violation: bool) -> None:
        self._in_control = True
        self._control_left = self.config.takeover_steps - 1
        self._compliant_streak = 0 if agent_violation else 1

    def _issue(self, advice: Advice) -> np.ndarray:
        if self.rng.random() >= self.epsilon_now:
            return self._expert_action(advice)
        self.mistakes += 1
        tries = 1 if self.config.mistake == "noop" else self.config.mistake_tries
        for _ in range(tries):
            mistake = self._draw_mistake(advice.action)
            if self.rule.violates(mistake, advice):
                return mistake
        self.unrealised_mistakes += 1
        return mistake

    def _expert_action(self, advice: Advice) -> np.ndarray:
        """The expert's action, or with `takeover_action: sample` a draw from its Gaussian
        (centred on that action, clipped to the action box)."""
        if self.config.takeover_action == "mean":
            return np.clip(advice.action, -1.0, 1.0).astype(np.float32)
        return advice.draw(self.rng)

    def _draw_mistake(self, expert: np.ndarray) -> np.ndarray:
        kind = self.config.mistake
        if kind == "uniform":
            return self.rng.uniform(-1.0, 1.0, size=expert.shape).astype(np.float32)
        if kind == "noise":
            noise = self.rng.normal(0.0, self.config.mistake_scale, size=expert.shape)
            return np.clip(expert + noise, -1.0, 1.0).astype(np.float32)
        return np.zeros_like(expert)

    def _fatigued(self, base: float, gain: str) -> float:
        fatigue = self.config.fatigue
        if fatigue is None:
            return base
        return base + (1.0 - base) * getattr(fatigue, gain) * self.workload

    def _update_workload(self, takeover: bool) -> None:
        fatigue = self.config.fatigue
        if fatigue is None:
            return
        change = fatigue.rate if takeover else -fatigue.recovery
        self.workload = min(1.0, max(0.0, self.workload + change))
