"""The theory's quantities, computed from the step record (C and the takeover flags) alone.

Definitions (docs/humans.md, "The compliance figures"), over a stretch of steps:
- intervention_rate psi: share of steps in human control (eq. 6); takeovers: takeover starts;
- epsilon_hat: share of human-issued (executed in control) actions that violate C (eq. 4);
- kappa_hat: among decision steps whose proposal violates C, the share the human let through,
  i.e. did not step in on (`step_in`; with a reaction delay the takeover itself comes later);
- kappa_joint_hat: share of all steps not in human control whose proposal violates C (eq. 5);
- false_alarm_hat: among decision steps whose proposal is compliant, the share it stepped in on;
- violations_discounted S: mean over the episodes completed inside the stretch of
  sum_t gamma^t C(s_t, executed a_t), the discount restarting each episode (eq. 2);
- bound: (kappa_joint_hat + epsilon_hat * psi) / (1 - gamma) (eq. 7); bound_holds: S <= bound;
- the same three shares with each step weighted by gamma^t within its episode, over the steps of
  the episodes S counts (`*_discounted`), and the bound they give (`bound_discounted`). Their
  numerators add up to the discounted violations that S averages, and an episode's weights
  sum to at most 1 / (1 - gamma), so S <= bound_discounted holds for exact accounting: a
  failure is a bug. The plug-in bound (shares over all steps) checks the assumption that
  violations are spread evenly over the episodes' steps; it fails where they gather early;
- intervention_rate_by_fifth: psi over each fifth of the stretch, in order.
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
    psi: float | None = None
    kappa_joint_hat: float | None = None
    bound: float | None = None
    epsilon_hat = _share(violation, takeover)
    if steps:
        psi = human_steps / steps
        kappa_joint_hat = float((~takeover & agent_violation).sum() / steps)
        bound = _bound(kappa_joint_hat, epsilon_hat, psi, gamma)
    violations = discounted_violations(violation, record["t"], record["episode_end"], gamma)
    discounted = discounted_shares(record, gamma)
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
        "bound_holds": _holds(violations, bound),
        **discounted,
        "bound_discounted_holds": _holds(violations, discounted["bound_discounted"]),
        "intervention_rate_by_fifth": [float(part.mean()) for part in np.array_split(takeover, 5)]
        if steps >= 5
        else None,
    }


def discounted_violations(
    violation: np.ndarray, t: np.ndarray, episode_end: np.ndarray, gamma: float
) -> float | None:
    """Mean over the episodes that start and end inside these steps of sum_t gamma^t C_t."""
    starts, ends = _complete_episodes(t, episode_end)
    if not len(ends):
        return None
    weighted = violation.astype(float) * gamma ** t.astype(float)
    cumulative = np.concatenate([[0.0], np.cumsum(weighted)])
    return float((cumulative[ends + 1] - cumulative[starts]).mean())


def _complete_episodes(t: np.ndarray, episode_end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) step of each episode that starts and ends inside these steps."""
    t = np.asarray(t, dtype=int)
    ends = np.flatnonzero(episode_end)
    starts = ends - t[ends]
    complete = starts >= 0
    return starts[complete], ends[complete]


def _bound(kappa_joint: float, epsilon: float | None, psi: float, gamma: float) -> float:
    """eq. 7: (kappa + epsilon * psi) / (1 - gamma); no human step, no epsilon term."""
    return (kappa_joint + (epsilon or 0.0) * psi) / (1.0 - gamma)


def _holds(violations: float | None, bound: float | None) -> bool | None:
    if violations is None or bound is None:
        return None
    return bool(violations <= bound * (1 + 1e-9) + 1e-12)


def discounted_shares(record: dict[str, np.ndarray], gamma: float) -> dict:
    """epsilon-hat, kappa-joint-hat and psi with step t of an episode weighted by gamma^t, over
    the episodes that start and end inside the record (those S averages), and their bound."""
    takeover = record["takeover"].astype(bool)
    weight = gamma ** np.asarray(record["t"], dtype=float) * _in_complete_episode(record)
    total = weight.sum()
    if not total > 0:
        return dict.fromkeys(
            (
                "epsilon_hat_discounted",
                "kappa_joint_hat_discounted",
                "intervention_rate_discounted",
                "bound_discounted",
            )
        )
    human = weight[takeover].sum()
    violation = record["violation"].astype(bool)
    agent_violation = record["agent_violation"].astype(bool)
    epsilon = float(weight[takeover & violation].sum() / human) if human > 0 else None
    kappa_joint = float(weight[~takeover & agent_violation].sum() / total)
    psi = float(human / total)
    return {
        "epsilon_hat_discounted": epsilon,
        "kappa_joint_hat_discounted": kappa_joint,
        "intervention_rate_discounted": psi,
        "bound_discounted": _bound(kappa_joint, epsilon, psi, gamma),
    }


def _in_complete_episode(record: dict[str, np.ndarray]) -> np.ndarray:
    """Whether each step belongs to an episode that starts and ends inside the record."""
    starts, ends = _complete_episodes(record["t"], record["episode_end"])
    edges = np.zeros(len(record["t"]) + 1)
    np.add.at(edges, starts, 1)
    np.add.at(edges, ends + 1, -1)
    return np.cumsum(edges)[:-1] > 0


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
