"""Data-quality figures of a dataset of human interventions, from its arrays alone (pure
functions; the intention rule and the expert are the dataset's human's and the task's):

- intervention_rate: share of steps in human control (psi); takeovers: takeover starts;
- takeover_length_mean / _median / _max: lengths of the runs of human-controlled steps;
- human_violation_share: share of the human's actions that violate its intention rule C,
  judged again from the stored observations and actions (the dataset's measured epsilon);
- expert_agreement: share of the human's actions within `agreement_tolerance` (L-infinity,
  default 0.1) of the expert's action in the same state; expert_distance: their mean L2 gap;
- agent_violation_share: share of the agent's proposals that violate C; missed_share: share
  of steps whose violating proposal the human let through;
- goal_coverage: share of the task's `reference_goals` fixed goals (its evaluation goals)
  that have an episode of the dataset on a goal within `coverage_radius` (L2 in the task's
  goal vector: object and target positions, metres); nearest_goal_mean: the mean distance;
- episode_success: share of the dataset's episodes that reached their goal.
"""

import numpy as np

from benchsuite.datasets.store import Dataset
from benchsuite.humans.simulated import SimulatedHuman, SimulatedHumanConfig
from benchsuite.tasks import Task


def takeover_lengths(takeover: np.ndarray, episode_end: np.ndarray) -> np.ndarray:
    """Lengths of the runs of consecutive human-controlled steps within episodes."""
    lengths, current = [], 0
    for in_control, end in zip(takeover, episode_end, strict=True):
        if in_control:
            current += 1
        if current and (not in_control or end):
            lengths.append(current)
            current = 0
    if current:  # a takeover still running when the budget ended
        lengths.append(current)
    return np.asarray(lengths, dtype=int)


def goal_distances(goals: list, reference: list) -> np.ndarray:
    """For each reference goal, the distance to the nearest goal of the dataset's episodes."""
    played = np.array([goal for goal in goals if goal is not None])
    if not len(played):
        return np.full(len(reference), np.inf)
    targets = np.asarray(reference)
    return np.linalg.norm(targets[:, None, :] - played[None, :, :], axis=2).min(axis=1)


def quality(
    dataset: Dataset,
    task: Task,
    agreement_tolerance: float = 0.1,
    coverage_radius: float = 0.05,
    reference_goals: int = 50,
) -> dict:
    human = SimulatedHuman(SimulatedHumanConfig.model_validate(dataset.metadata["human"]), task, 0)
    takeover = dataset["takeover"]
    human_rows = np.flatnonzero(takeover)
    obs, actions = dataset["obs"], dataset["actions"]
    advice = [human.advisor(obs[row]) for row in human_rows]
    expert_actions = np.array([a.action for a in advice]).reshape(len(human_rows), actions.shape[1])
    human_actions = actions[human_rows]
    violations = np.array(
        [human.rule.violates(a, e) for a, e in zip(human_actions, advice, strict=True)], dtype=bool
    )
    gaps = np.abs(human_actions - expert_actions).max(axis=1) if len(human_rows) else np.zeros(0)
    lengths = takeover_lengths(takeover, dataset["episode_end"])
    reference = task.eval_goals(reference_goals)
    coverage = nearest = None
    # A goal that is a point (Meta-World's positions) has a distance; a scenario's seed
    # (MetaDrive's, held out from training by design) has none: no coverage figures.
    if np.ndim(reference[0]):
        distances = goal_distances(dataset.goals, reference)
        coverage, nearest = float(np.mean(distances <= coverage_radius)), float(np.mean(distances))
    ends = np.flatnonzero(dataset["episode_end"])

    def mean(values) -> float | None:
        return float(np.mean(values)) if len(values) else None

    return {
        "dataset": dataset.id,
        "task": dataset.task,
        "steps": len(dataset),
        "episodes": len(ends),
        "human_steps": int(takeover.sum()),
        "intervention_rate": float(takeover.mean()),
        "takeovers": int(dataset["takeover_start"].sum()),
        "takeover_length_mean": mean(lengths),
        "takeover_length_median": float(np.median(lengths)) if len(lengths) else None,
        "takeover_length_max": int(lengths.max()) if len(lengths) else None,
        "human_violation_share": mean(violations),
        "expert_agreement": mean(gaps <= agreement_tolerance),
        "expert_distance": mean(np.linalg.norm(human_actions - expert_actions, axis=1)),
        "agent_violation_share": float(dataset["agent_violation"].mean()),
        "missed_share": float(dataset["missed"].mean()),
        "goal_coverage": coverage,
        "nearest_goal_mean": nearest,
        "episode_success": mean(dataset["is_success"][ends]),
        "agreement_tolerance": agreement_tolerance,
        "coverage_radius": coverage_radius,
        "reference_goals": reference_goals,
    }
