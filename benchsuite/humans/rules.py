"""Intention rules: the compliance indicator C(s, a) of the source paper (eq. 1).

A rule compares an action with the expert's (clipped) action in the same state and says whether
the action violates the human's intention (True = C is 1). Rules judge the intention of a
motion, not its style: the default `direction` rule accepts an agent that moves the hand the
expert's way at its own speed (a slow expert), and flags one that moves elsewhere.

Meta-World actions are (dx, dy, dz, gripper) in [-1, 1]^4.
"""

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np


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

    def violates(self, action: np.ndarray, expert: np.ndarray) -> bool:
        a, e = action[:3], expert[:3]
        gap = float(np.linalg.norm(a - e))
        if gap > self.tolerance:
            norms = float(np.linalg.norm(a) * np.linalg.norm(e))
            cosine = float(a @ e) / norms if norms > 0.0 else 0.0
            if cosine < self.threshold:
                return True
        grip = float(expert[3])
        return abs(grip) >= self.gripper_deadband and float(action[3]) * grip <= 0.0


@dataclass(frozen=True)
class GapRule:
    """C = 1 when the action is farther than `threshold` from the expert's (L2 or L-inf norm)."""

    threshold: float = 0.25
    norm: Literal["l2", "linf"] = "linf"

    def violates(self, action: np.ndarray, expert: np.ndarray) -> bool:
        order = np.inf if self.norm == "linf" else 2
        return float(np.linalg.norm(action - expert, ord=order)) > self.threshold


RULES: dict[str, DirectionRule | GapRule] = {
    "direction": DirectionRule(),
    "gap_linf": GapRule(threshold=0.25, norm="linf"),
    "gap_l2": GapRule(threshold=0.5, norm="l2"),
}
"""The rules users choose by name, with their default thresholds."""


def make_rule(name: str, threshold: float | None = None) -> DirectionRule | GapRule:
    rule = RULES[name]
    return rule if threshold is None else replace(rule, threshold=threshold)
