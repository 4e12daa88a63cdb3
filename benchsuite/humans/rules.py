"""Intention rules: the compliance indicator C(s, a) of the source paper (eq. 1).

A rule compares an action with the expert's advice in the same state (humans consult the task's
advisor: `Task.make_advisor`) and says whether the action violates the human's intention
(True = C is 1). Rules judge the intention of a motion, not its style: the default Meta-World
rule `direction` accepts an agent that moves the hand the expert's way at its own speed (a
slow expert), and flags one that moves elsewhere.

Which rules fit a task is the task's `rules`: `direction` reads Meta-World's
(dx, dy, dz, gripper) actions, `density` needs an expert with a Gaussian policy (MetaDrive's, or
an SB3 PPO file named as the human's `expert`), the gap rules fit any action box.
"""

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from benchsuite.tasks import Advice


@dataclass(frozen=True)
class DirectionRule:
    """C = 1 when the hand moves off the expert's direction, or the gripper goes the wrong way.

    motion: violates iff cos(a[:3], e[:3]) < `threshold` and |a[:3] - e[:3]|_2 > `tolerance`
      (a motion close to the expert's in absolute terms is accepted whatever its direction, so
      that a nearly still expert does not make the cosine a coin toss);
    gripper: violates iff the expert's gripper command is decisive (|e[3]| >= `gripper_deadband`)
      and the action's gripper command has the other sign (or is 0).
    """

    threshold: float = 0.8
    tolerance: float = 0.3
    gripper_deadband: float = 0.5

    def violates(self, action: np.ndarray, advice: Advice) -> bool:
        a, e = action[:3], advice.action[:3]
        gap = float(np.linalg.norm(a - e))
        if gap > self.tolerance:
            norms = float(np.linalg.norm(a) * np.linalg.norm(e))
            cosine = float(a @ e) / norms if norms > 0.0 else 0.0
            if cosine < self.threshold:
                return True
        grip = float(advice.action[3])
        return abs(grip) >= self.gripper_deadband and float(action[3]) * grip <= 0.0


@dataclass(frozen=True)
class GapRule:
    """C = 1 when the action is farther than `threshold` from the expert's (L2 or L-inf norm)."""

    threshold: float = 0.25
    norm: Literal["l2", "linf"] = "linf"

    def violates(self, action: np.ndarray, advice: Advice) -> bool:
        order = np.inf if self.norm == "linf" else 2
        return float(np.linalg.norm(action - advice.action, ord=order)) > self.threshold


@dataclass(frozen=True)
class DensityRule:
    """C = 1 when the expert's Gaussian policy gives the action a density below `threshold`.

    PVP4Real's simulated driver on MetaDrive (its FakeHumanEnv): it takes over when the
    expert's action probability at the agent's action, exp(sum of the per-dimension Gaussian
    log-densities), falls below 1 - free_level = 0.05. The Gaussian is centred on the
    advice's action: by default the expert's mean clipped to the action box, where PVP4Real
    keeps the raw mean (a simulated human's `gaussian_mean: raw` gives it that). Where the
    mean leaves the box (braking harder than -1 before a crash) no action in the box would
    comply under the raw mean, not even the expert's own: the human would count as erring at
    every such step, and epsilon-hat would no longer measure its mistakes.
    """

    threshold: float = 0.05

    def violates(self, action: np.ndarray, advice: Advice) -> bool:
        if advice.std is None:
            raise ValueError("the density rule needs an expert with a Gaussian policy")
        return log_density(action, advice.action, advice.std) < math.log(self.threshold)


def log_density(action: np.ndarray, mean: np.ndarray, std: np.ndarray) -> float:
    """log of the diagonal Gaussian N(mean, std^2) at `action`."""
    z = (np.asarray(action, dtype=np.float64) - mean) / std
    return float(-0.5 * z @ z - np.log(std).sum() - 0.5 * len(z) * math.log(2.0 * math.pi))


Rule = DirectionRule | GapRule | DensityRule

RULES: dict[str, Rule] = {
    "direction": DirectionRule(),
    "gap_linf": GapRule(threshold=0.25, norm="linf"),
    "gap_l2": GapRule(threshold=0.5, norm="l2"),
    "density": DensityRule(),
}
"""The rules users choose by name, with their default thresholds."""


def make_rule(name: str, threshold: float | None = None) -> Rule:
    rule = RULES[name]
    return rule if threshold is None else replace(rule, threshold=threshold)
