"""The theory's quantities, computed from the step record (C and the takeover flags) alone.

Definitions (DESIGN.md, "The theory's quantities, exactly"), over a stretch of steps:
- intervention_rate psi: share of steps in human control (eq. 6); takeovers: takeover starts;
- epsilon_hat: share of human-issued (executed in control) actions that violate C (eq. 4);
- kappa_hat: among decision steps whose proposal violates C, the share the human let through,
  i.e. did not step in on (`step_in`; with a reaction delay the takeover itself comes later);
- kappa_joint_hat: share of all steps not in human control whose proposal violates C (eq. 5);
- false_alarm_hat: among decision steps whose proposal is compliant, the share it stepped in on;
- violations_discounted S: mean over the episodes completed inside the stretch of
  sum_t gamma^t C(s_t, executed a_t), the discount restarting each episode (eq. 2);
- bound: (kappa_joint_hat + epsilon_hat * psi) / (1 - gamma) (eq. 7); bound_holds: S <= bound.
A figure with nothing to count (epsilon_hat without human steps, S without a completed
episode) is None, never NaN.
"""

from dataclasses import dataclass, field

import numpy as np

from benchsuite.errors import BadInput

FLAGS = ("takeover", "takeover_start", "decision", "step_in", "agent_violation", "violation")


def _share(numerator: np.ndarray, denominator: np.ndarray) -> float | None:
    count = int(denominator.sum())
    return float((numerator & denominator).sum() / count) if count else None


def compliance_figures(record: dict[str, np.ndarray], gamma: float = 0.99) -> dict:
    """Figures of one stretch of steps. `record` holds bool arrays FLAGS, plus `t` (the step's
    index in its episode) and `episode_end` (the last step of a completed episode). `step_in`
    may be left out when the human has no reaction delay: it is then `takeover & decision`."""
    if not 0.0 <= gamma < 1.0:
        raise BadInput(f"gamma must be in [0, 1) (the bound divides by 1 - gamma), got {gamma}")
    takeover = record["takeover"].astype(bool)
    decision = record["decision"].astype(bool)
    step_in = np.asarray(record.get("step_in", takeover & decision)).astype(bool)
    agent_violation = record["agent_violation"].astype(bool)
    violation = record["violation"].astype(bool)
    steps = len(takeover)
    human_steps = int(takeover.sum())
    psi = human_steps / steps if steps else None
    epsilon_hat = _share(violation, takeover)
    kappa_joint_hat = float((~takeover & agent_violation).sum() / steps) if steps else None
    violations = discounted_violations(violation, record["t"], record["episode_end"], gamma)
    bound = None
    if steps:
        bound = (kappa_joint_hat + (epsilon_hat or 0.0) * psi) / (1.0 - gamma)
    return {
        "steps": steps,
        "human_steps": human_steps,
        "intervention_rate": psi,
        "takeovers": int(record["takeover_start"].astype(bool).sum()),
        "epsilon_hat": epsilon_hat,
        "kappa_hat": _share(~step_in, decision & agent_violation),
        "kappa_joint_hat": kappa_joint_hat,
        "false_alarm_hat": _share(step_in, decision & ~agent_violation),
        "violations_discounted": violations,
        "episodes": int(record["episode_end"].astype(bool).sum()),
        "gamma": gamma,
        "bound": bound,
        "bound_holds": None if violations is None else bool(violations <= bound + 1e-12),
    }


def discounted_violations(
    violation: np.ndarray, t: np.ndarray, episode_end: np.ndarray, gamma: float
) -> float | None:
    """Mean over the episodes that start and end inside these steps of sum_t gamma^t C_t."""
    ends = np.flatnonzero(episode_end)
    starts = ends - t[ends]
    complete = starts >= 0
    if not complete.any():
        return None
    weighted = violation.astype(float) * gamma ** t.astype(float)
    cumulative = np.concatenate([[0.0], np.cumsum(weighted)])
    sums = cumulative[ends[complete] + 1] - cumulative[starts[complete]]
    return float(sums.mean())


@dataclass
class ComplianceLog:
    """Accumulates the step record's flags of a SharedControl run, for figures of any stretch."""

    columns: dict[str, list] = field(
        default_factory=lambda: {name: [] for name in (*FLAGS, "t", "episode_end")}
    )

    def append(self, t: int, episode_end: bool, **flags: bool) -> None:
        self.columns["t"].append(t)
        self.columns["episode_end"].append(episode_end)
        for name in FLAGS:
            self.columns[name].append(flags[name])

    def mark_episode_end(self) -> None:
        """The last step ended its episode (an episode cut short by the learner)."""
        self.columns["episode_end"][-1] = True

    def __len__(self) -> int:
        return len(self.columns["t"])

    def arrays(self, start: int = 0, stop: int | None = None) -> dict[str, np.ndarray]:
        return {name: np.asarray(values[start:stop]) for name, values in self.columns.items()}

    def figures(self, start: int = 0, stop: int | None = None, gamma: float = 0.99) -> dict:
        return compliance_figures(self.arrays(start, stop), gamma)
