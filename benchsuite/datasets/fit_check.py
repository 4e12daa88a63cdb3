"""Checking a fit: `replay` runs a simulated human over a dataset's recorded states and
proposals (open loop: the states are the recorded ones), and `fit_holds` compares the
person's figures with the replay's, each difference with a bootstrap interval over episodes."""

import numpy as np

from benchsuite.datasets.judge import (
    decision_flags,
    episode_index,
    judged_steps,
    reaction_delays,
    takeover_runs,
)
from benchsuite.datasets.store import Dataset
from benchsuite.humans.simulated import (
    SimulatedHuman,
    SimulatedHumanConfig,
    on_task,
)
from benchsuite.tasks import Task


def replay(dataset: Dataset, task: Task, config: SimulatedHumanConfig, seed: int = 0) -> dict:
    """Judged step arrays (as `judged_steps` gives) of a simulated human with `config` over the
    dataset's recorded states and agent proposals, step by step: an open-loop replay (the
    states are the recorded ones, whatever this human does)."""
    human = SimulatedHuman(config, task, seed)
    obs, proposals, t = dataset["obs"], dataset["proposal"], dataset["t"]
    n = len(dataset)
    takeover, agent_violation, violation = (np.zeros(n, dtype=bool) for _ in range(3))
    for i in range(n):
        if t[i] == 0:
            human.reset()
        decided = human.step(obs[i], proposals[i])
        takeover[i], agent_violation[i] = decided.takeover, decided.agent_violation
        violation[i] = decided.action_violation if decided.takeover else decided.agent_violation
    return {
        "takeover": takeover,
        "agent_violation": agent_violation,
        "violation": violation,
        "t": np.asarray(t, dtype=int),
        "episode_end": dataset["episode_end"].astype(bool),
        "rule": human.config.rule,
        "threshold": human.config.threshold,
    }


COMPARED = (
    "intervention_rate",
    "takeover_rate",
    "epsilon_hat",
    "kappa_hat",
    "false_alarm_hat",
    "takeover_length_mean",
    "reaction_delay_mean",
    "epsilon_hat_drift",
    "kappa_hat_drift",
)
"""The figures `fit_holds` compares: ratios of sums over episodes; the two drifts are the
figure over the run's second half of steps minus the figure over its first half."""

DRIFTS = ("epsilon_hat_drift", "kappa_hat_drift")
HALVES = ("epsilon_hat_early", "kappa_hat_early", "epsilon_hat_late", "kappa_hat_late")
RATIOS = (*(name for name in COMPARED if name not in DRIFTS), *HALVES)
"""The ratios of `episode_counts`, in its column order: the COMPARED figures but the drifts,
then epsilon-hat and kappa-hat over the first (early) and the second (late) half of the run."""


def episode_counts(steps: dict, delay: int) -> np.ndarray:
    """Per episode, the numerator and denominator of each of the RATIOS (columns in pairs, in
    RATIOS' order), so that a figure over any multiset of episodes is a ratio of sums
    (`compared_figures`)."""
    takeover, t, agent_violation = steps["takeover"], steps["t"], steps["agent_violation"]
    decision, step_in = decision_flags(takeover, t, delay)
    runs = takeover_runs(takeover, t)
    delays = reaction_delays(takeover, agent_violation, t)
    episode = episode_index(t)
    episodes = int(episode.max()) + 1 if len(t) else 0
    run_episode = episode[runs["start"]]
    defined = ~np.isnan(delays)
    late = np.arange(len(t)) >= len(t) / 2

    def per_episode(values, at=episode) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        return np.bincount(at, weights=values, minlength=episodes)

    ones = np.ones(len(t))
    starts = np.isin(np.arange(len(t)), runs["start"])
    error, human = steps["violation"] & takeover, takeover
    miss, undesired = decision & agent_violation & ~step_in, decision & agent_violation
    compliant = decision & ~agent_violation
    run_ones = np.ones(len(run_episode))
    early = ~late
    pairs = {  # each ratio's numerator and denominator per episode
        "intervention_rate": (per_episode(takeover), per_episode(ones)),
        "takeover_rate": (per_episode(starts), per_episode(ones)),
        "epsilon_hat": (per_episode(error), per_episode(human)),
        "kappa_hat": (per_episode(miss), per_episode(undesired)),
        "false_alarm_hat": (per_episode(compliant & step_in), per_episode(compliant)),
        "takeover_length_mean": (
            per_episode(runs["length"], run_episode),
            per_episode(run_ones, run_episode),
        ),
        "reaction_delay_mean": (
            per_episode(np.where(defined, delays, 0.0), run_episode),
            per_episode(defined, run_episode),
        ),
        "epsilon_hat_early": (per_episode(error & early), per_episode(human & early)),
        "kappa_hat_early": (per_episode(miss & early), per_episode(undesired & early)),
        "epsilon_hat_late": (per_episode(error & late), per_episode(human & late)),
        "kappa_hat_late": (per_episode(miss & late), per_episode(undesired & late)),
    }
    columns = [column for name in RATIOS for column in pairs[name]]
    return np.stack(columns, axis=1)


def compared_figures(sums: np.ndarray) -> np.ndarray:
    """The COMPARED figures (last axis) from summed `episode_counts`; NaN where undefined."""
    numerators, denominators = sums[..., 0::2], sums[..., 1::2]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = np.where(denominators > 0, numerators / np.maximum(denominators, 1e-300), np.nan)
    ratio = {name: ratios[..., column] for column, name in enumerate(RATIOS)}
    drifts = {
        f"{name}_drift": ratio[f"{name}_late"] - ratio[f"{name}_early"]
        for name in ("epsilon_hat", "kappa_hat")
    }
    return np.stack([{**ratio, **drifts}[name] for name in COMPARED], axis=-1)


def fit_holds(
    dataset: Dataset,
    task: Task,
    config: SimulatedHumanConfig,
    seed: int | None = None,
    level: float = 0.95,
    resamples: int = 4000,
) -> dict:
    """Whether a simulated human with `config` (a fit) reproduces the person's figures: it is
    replayed over the recorded states and proposals (`replay`), both are judged alike (the
    rule of `config`, its delay read), and for each COMPARED figure the difference (fitted
    minus person) gets a percentile bootstrap interval over episodes, both resampled
    together (they share the states). `level` holds for all figures at once (Bonferroni):
    `within` when the interval holds 0. A figure neither side has (no takeovers) is None.
    `seed` (the replayed human's draws and the resampling) None: one past the dataset's own
    seed, never the seed a simulated human collected it with: replaying that human's config
    with its own seed would repeat its draws and agree by construction."""
    if seed is None:
        seed = int(dataset.metadata.get("seed") or 0) + 1
    config = on_task(config, task)
    person = judged_steps(dataset, task, config.rule, config.threshold)
    fitted = replay(dataset, task, config, seed)
    counts = {
        "person": episode_counts(person, config.delay),
        "fitted": episode_counts(fitted, config.delay),
    }
    episodes = len(counts["person"])
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(episodes, np.full(episodes, 1.0 / episodes), size=resamples)
    difference = compared_figures(weights @ counts["fitted"]) - compared_figures(
        weights @ counts["person"]
    )
    value = {side: compared_figures(part.sum(axis=0)) for side, part in counts.items()}
    tail = (1.0 - level) / len(COMPARED) / 2.0
    report: dict[str, dict[str, float | bool | None]] = {}
    for column, name in enumerate(COMPARED):
        mine, theirs = value["person"][column], value["fitted"][column]
        if np.isnan(mine) or np.isnan(theirs):
            report[name] = {
                "person": None,
                "fitted": None,
                "low": None,
                "high": None,
                "within": None,
            }
            continue
        draws = difference[:, column]
        low, high = np.quantile(draws[~np.isnan(draws)], [tail, 1.0 - tail])
        report[name] = {
            "person": float(mine),
            "fitted": float(theirs),
            "difference": float(theirs - mine),
            "low": float(low),
            "high": float(high),
            "within": bool(low <= 0.0 <= high),
        }
    return {
        "dataset": dataset.id,
        "task": task.name,
        "config": config.model_dump(mode="json"),
        "seed": seed,
        "episodes": episodes,
        "level": level,
        "figures": report,
        "holds": all(entry["within"] is not False for entry in report.values()),
    }
