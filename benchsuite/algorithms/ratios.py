"""The human:agent ratio of PVP-reweight: fixed, scheduled over training, or adaptive.

A ratio r means r parts human data to 1 part agent data: r = 2 puts two thirds of each batch
(or of the loss mass, with `apply: loss`) on human data; r = 1 is plain PVP.

- fixed:     r = human_to_agent.
- scheduled: r moves from `start` to `end` with training progress p in [0, 1]:
    linear       r = start + (end - start) * p
    cosine       r = end + (start - end) * (1 + cos(pi * p)) / 2
    exponential  r = start * (end / start) ** p            (geometric interpolation)
    step         r = start while p < step_at, then end
- adaptive:  r follows the run, always within [min, max]:
    intervention_rate  r = min + (max - min) * psi_w, with psi_w the share of human-controlled
                       steps among the last `window` env steps: as the human steps in less,
                       more weight goes to agent data.
    proxy_gap          r = max - (max - min) * clip(g / (2 * q_bound), 0, 1), with g an
                       exponential average (factor `smoothing` per update) of
                       mean Q(s, a_human) - mean Q(s, a_agent) over the human samples of each
                       batch. The proxy loss pulls that gap to 2 * q_bound; the better the
                       critic already separates the human's actions from the agent's, the less
                       the human data has left to teach and the more weight goes to agent data.
"""

import math
from collections import deque
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Positive = Annotated[float, Field(gt=0.0)]


class FixedRatio(BaseModel):
    model_config = ConfigDict(extra="forbid")
    mode: Literal["fixed"] = "fixed"
    human_to_agent: Positive = 2.0


class ScheduledRatio(BaseModel):
    model_config = ConfigDict(extra="forbid")
    mode: Literal["scheduled"] = "scheduled"
    start: Positive = 4.0
    end: Positive = 1.0
    shape: Literal["linear", "cosine", "exponential", "step"] = "linear"
    step_at: float = Field(0.5, gt=0.0, lt=1.0, description="progress of the `step` shape's switch")


class AdaptiveRatio(BaseModel):
    model_config = ConfigDict(extra="forbid")
    mode: Literal["adaptive"] = "adaptive"
    rule: Literal["intervention_rate", "proxy_gap"] = "intervention_rate"
    min: Positive = 1.0
    max: Positive = 4.0
    window: int = Field(1000, ge=1, description="env steps of intervention_rate's psi_w")
    smoothing: float = Field(0.99, ge=0.0, lt=1.0, description="EMA factor of proxy_gap")

    @model_validator(mode="after")
    def _ordered(self) -> "AdaptiveRatio":
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self


RatioConfig = Annotated[FixedRatio | ScheduledRatio | AdaptiveRatio, Field(discriminator="mode")]


def scheduled(config: ScheduledRatio, progress: float) -> float:
    p = min(1.0, max(0.0, progress))
    start, end = config.start, config.end
    if config.shape == "linear":
        return start + (end - start) * p
    if config.shape == "cosine":
        return end + (start - end) * (1.0 + math.cos(math.pi * p)) / 2.0
    if config.shape == "exponential":
        return start * (end / start) ** p
    return start if p < config.step_at else end


class Ratio:
    """The ratio in force; fed with each env step's takeover flag and each update's Q values."""

    def __init__(self, config: FixedRatio | ScheduledRatio | AdaptiveRatio, q_bound: float = 1.0):
        self.config = config
        self.q_bound = q_bound
        self._recent: deque[int] | None = (
            deque(maxlen=config.window) if isinstance(config, AdaptiveRatio) else None
        )
        self._human_recent = 0
        self.gap: float | None = None

    def observe_step(self, takeover: bool) -> None:
        if self._recent is None:
            return
        if len(self._recent) == self._recent.maxlen:
            self._human_recent -= self._recent[0]
        self._recent.append(int(takeover))
        self._human_recent += int(takeover)

    def observe_update(self, q_human: float, q_agent: float) -> None:
        assert isinstance(self.config, AdaptiveRatio), "called only when needs_q_values"
        gap = q_human - q_agent
        beta = self.config.smoothing
        self.gap = gap if self.gap is None else beta * self.gap + (1.0 - beta) * gap

    @property
    def psi_recent(self) -> float | None:
        return self._human_recent / len(self._recent) if self._recent else None

    def value(self, progress: float) -> float:
        config = self.config
        if isinstance(config, FixedRatio):
            return config.human_to_agent
        if isinstance(config, ScheduledRatio):
            return scheduled(config, progress)
        low, high = config.min, config.max
        if config.rule == "intervention_rate":
            psi = self.psi_recent
            return high if psi is None else low + (high - low) * psi
        quality = 0.0 if self.gap is None else min(1.0, max(0.0, self.gap / (2 * self.q_bound)))
        return high - (high - low) * quality

    @property
    def needs_q_values(self) -> bool:
        return isinstance(self.config, AdaptiveRatio) and self.config.rule == "proxy_gap"
