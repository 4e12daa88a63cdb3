"""Judging the person in a dataset of human interventions (fit.py fits a simulated human to
them, fit_check.py checks the fit).

`judge(dataset, task)` re-applies an intention rule C(s, a) (the dataset's human's, or a
given one) to every recorded step, from the stored observations, the agent's proposals
(`proposal`) and the executed actions, with the task's advisor as the simulated human
consults it. It reads nothing the collecting human computed but the `takeover` flags (who
was in control), so a dataset recorded from a person judges as one made by a simulated human.

The person's decisions are read off the takeover flags with a reaction delay d (estimated,
unless given): a takeover that starts at step s from agent control was decided at step s - d
(or at the first agent-controlled step before s, if the person reacted faster), the d - 1
steps between were the person's reaction time (no decision), and every other agent-controlled
step was a decision not to step in. For a simulated human with delay d these are its own
`decision` and `step_in` flags at every agent-controlled step; its decisions to keep control
once a takeover's minimum length is over are not counted (a person's release is measured
apart, by the takeover lengths). epsilon-hat, kappa-hat and the false-alarm rate are then
`benchsuite.metrics.compliance_figures` of those flags, in the simulated human's units.

Reaction delay of a takeover starting at s: s - f, where f is the first violating proposal
since the person last had control (or the episode began), up to s itself (a takeover decided
on its first step's proposal has delay 0). A proposal that happens to comply during the
reaction time does not restart the clock; an earlier violation the person let through
lengthens it (kappa > 0). Undefined when no proposal since then violated C (a false alarm).

`fit` (fit.py) turns the figures into a SimulatedHumanConfig; `fit_holds` (fit_check.py)
checks that a fitted human's replay reproduces them.
"""

import itertools
import math

import numpy as np

from benchsuite.datasets.store import Dataset
from benchsuite.errors import BadInput
from benchsuite.humans.rules import make_rule
from benchsuite.humans.simulated import (
    check_threshold,
    task_rule,
)
from benchsuite.metrics import compliance_figures
from benchsuite.tasks import Task

Z_DRIFT = 2.393980
"""The normal quantile of the drift intervals: 95% for the three trends at once (Bonferroni,
two-sided 0.05 / 3), so that a fatigue-free person shows a drift in 1 of 20 runs."""


# --- the rule's judgement of the recorded steps ----------------------------------------------


def dataset_rule(dataset: Dataset, task: Task) -> tuple[str, float | None]:
    """The intention rule (and threshold) of the dataset's human on `task`; the task's default
    where its metadata names none (a person's dataset need not)."""
    human = dataset.metadata.get("human") or {}
    return task_rule(human.get("rule"), task), human.get("threshold")


def judged_steps(
    dataset: Dataset, task: Task, rule: str | None = None, threshold: float | None = None
) -> dict:
    """The arrays `judge_steps` reads: C(s, proposal) and C(s, executed action) judged again at
    every step (`rule` None: the dataset's), with `takeover`, `t` and `episode_end`, and the
    `rule` and `threshold` they were judged with. A rule that cannot judge the task's actions,
    or a threshold out of its range, is bad input."""
    if rule is None:
        rule, recorded_threshold = dataset_rule(dataset, task)
        threshold = recorded_threshold if threshold is None else threshold
    if rule not in task.rules:
        raise BadInput(
            f"rule {rule!r} cannot judge the actions of {task.name}; rules: {', '.join(task.rules)}"
        )
    try:
        check_threshold(rule, threshold)
    except ValueError as error:
        raise BadInput(str(error)) from None
    judging, advisor = make_rule(rule, threshold), task.make_advisor()
    obs, proposals, executed = dataset["obs"], dataset["proposal"], dataset["actions"]
    agent_violation = np.zeros(len(dataset), dtype=bool)
    violation = np.zeros(len(dataset), dtype=bool)
    for i in range(len(dataset)):
        advice = advisor(obs[i])
        agent_violation[i] = judging.violates(proposals[i], advice)
        violation[i] = judging.violates(executed[i], advice)
    return {
        "takeover": dataset["takeover"].astype(bool),
        "agent_violation": agent_violation,
        "violation": violation,
        "t": dataset["t"].astype(int),
        "episode_end": dataset["episode_end"].astype(bool),
        "rule": rule,
        "threshold": threshold,
    }


# --- takeovers, reaction delays and decisions, from the flags ---------------------------------


def episode_index(t: np.ndarray) -> np.ndarray:
    """The episode (0, 1, ...) of each step: a new one starts wherever t is 0."""
    return np.cumsum(np.asarray(t) == 0) - 1


def takeover_runs(takeover: np.ndarray, t: np.ndarray) -> dict[str, np.ndarray]:
    """The runs of consecutive human-controlled steps within episodes: `start` (index),
    `length`, and `cut` (the run reaches its episode's last recorded step: the episode, not
    the person, ended it)."""
    takeover, t = np.asarray(takeover, dtype=bool), np.asarray(t)
    first = t == 0
    previous = np.concatenate([[False], takeover[:-1]]) & ~first
    starts = np.flatnonzero(takeover & ~previous)
    last_of_episode = np.concatenate([first[1:], [True]])
    following = np.concatenate([takeover[1:], [False]]) & ~last_of_episode
    stops = np.flatnonzero(takeover & ~following)  # the last step of each run
    return {"start": starts, "length": stops - starts + 1, "cut": last_of_episode[stops]}


def reaction_delays(takeover: np.ndarray, agent_violation: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per takeover (in `takeover_runs` order): steps from the first violating proposal that
    the person was free to act on from agent control (since the step after it last handed
    back control, or the episode's start) to the takeover's start, the start's own proposal
    included; NaN where none of those proposals violated C."""
    takeover, agent_violation = np.asarray(takeover, bool), np.asarray(agent_violation, bool)
    free = free_steps(takeover, t)
    delays = []
    for start in takeover_runs(takeover, t)["start"]:
        first = start
        while first > 0 and t[first] > 0 and not takeover[first - 1]:
            first -= 1
        if not free[first] and first < start:  # the step it handed back control on
            first += 1
        violating = np.flatnonzero(agent_violation[first : start + 1])
        delays.append(float(start - first - violating[0]) if len(violating) else math.nan)
    return np.asarray(delays, dtype=float)


def free_steps(takeover: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The steps whose previous step was agent-controlled (or that start an episode): where
    the person decided whether to step in from agent control. The step on which the person
    handed control back is not one: that it is agent-controlled at all is the outcome of the
    person's decision there (to let go), so counting it would count the misses among those
    decisions and not the stays."""
    takeover, first = np.asarray(takeover, dtype=bool), np.asarray(t) == 0
    return first | ~np.concatenate([[False], takeover[:-1]])


def decision_flags(
    takeover: np.ndarray, t: np.ndarray, delay: int
) -> tuple[np.ndarray, np.ndarray]:
    """(decision, step_in) read off the takeover flags with reaction delay `delay`: each
    takeover from agent control was decided `delay` steps before its start (or at the first
    agent-controlled step before it, when the gap is shorter), the steps between are the
    reaction time, every other agent-controlled step after an agent-controlled one (or at
    an episode's start, `free_steps`) is a decision not to step in, except in an episode's
    last `delay` steps (a takeover decided there would come after the episode's end)."""
    takeover = np.asarray(takeover, dtype=bool)
    decision = ~takeover & free_steps(takeover, t)
    step_in = np.zeros(len(takeover), dtype=bool)
    for start in takeover_runs(takeover, t)["start"]:
        decided = start
        while decided > start - delay and decided > 0 and t[decided] > 0:
            if takeover[decided - 1]:
                break
            decided -= 1
        decision[decided + 1 : start + 1] = False
        decision[decided] = step_in[decided] = True
    # A decision to step in in an episode's last `delay` steps has no takeover to show for
    # it: whether the person decided there cannot be read.
    decision &= step_in | (steps_left(t) >= delay)
    return decision, step_in


def steps_left(t: np.ndarray) -> np.ndarray:
    """Steps from each step to the last recorded step of its episode (0 there)."""
    t = np.asarray(t)
    last = np.flatnonzero(np.concatenate([t[1:] == 0, [True]]))
    return last[episode_index(t)] - np.arange(len(t))


# --- drift over the run --------------------------------------------------------------------


def trend(outcomes: np.ndarray, positions: np.ndarray, z: float = Z_DRIFT) -> dict:
    """Linear trend of a 0/1 outcome over the run: the least-squares slope of the outcome on
    its position in the run (0 at the first step, 1 at the last), so the change of the rate
    from the run's start to its end, with a Wald interval; `detected` when the interval
    excludes 0. None figures where under 3 outcomes or no spread in positions."""
    y, x = np.asarray(outcomes, dtype=float), np.asarray(positions, dtype=float)
    spread = float(((x - x.mean()) ** 2).sum()) if len(x) else 0.0
    if len(y) < 3 or spread <= 0.0:
        return {"slope": None, "low": None, "high": None, "detected": False, "n": len(y)}
    slope = float(((x - x.mean()) * (y - y.mean())).sum() / spread)
    residual = y - y.mean() - slope * (x - x.mean())
    se = math.sqrt(float((residual**2).sum()) / (len(y) - 2) / spread)
    low, high = slope - z * se, slope + z * se
    return {"slope": slope, "low": low, "high": high, "detected": low > 0 or high < 0, "n": len(y)}


# --- the figures ---------------------------------------------------------------------------


def _mean(values: np.ndarray) -> float | None:
    return float(np.mean(values)) if len(values) else None


def _median(values: np.ndarray) -> float | None:
    return float(np.median(values)) if len(values) else None


def _distribution(values: np.ndarray) -> dict[int, int]:
    found, counts = np.unique(np.asarray(values, dtype=int), return_counts=True)
    return {int(value): int(count) for value, count in zip(found, counts, strict=True)}


def estimate_delay(delays: np.ndarray) -> int:
    """The reaction delay a simulated human gets: the most frequent defined delay (the
    smaller on a tie; 0 when none is defined). Without false alarms and with kappa under 1/2
    it is a simulated human's own delay: a miss only ever lengthens a takeover's delay."""
    defined = delays[~np.isnan(delays)].astype(int)
    if not len(defined):
        return 0
    return int(np.argmax(np.bincount(defined)))


def judge_steps(
    steps: dict, delay: int | None = None, windows: int = 5, gamma: float = 0.99
) -> dict:
    """The judge's figures of judged step arrays (`judged_steps`, or a replay's): see
    `judge`. `delay` None: estimated from the data (`estimate_delay`)."""
    if windows < 1:
        raise BadInput(f"windows must be at least 1, got {windows}")
    if delay is not None and delay < 0:
        raise BadInput(f"delay must be at least 0, got {delay}")
    takeover, t = steps["takeover"], steps["t"]
    runs = takeover_runs(takeover, t)
    delays = reaction_delays(takeover, steps["agent_violation"], t)
    delay = estimate_delay(delays) if delay is None else delay
    decision, step_in = decision_flags(takeover, t, delay)
    record = {
        "takeover": takeover,
        "takeover_start": np.isin(np.arange(len(takeover)), runs["start"]),
        "decision": decision,
        "step_in": step_in,
        "agent_violation": steps["agent_violation"],
        "violation": steps["violation"],
        "t": t,
        "episode_end": steps["episode_end"],
    }
    figures = _figures(record, runs, delays, gamma)
    bounds: list[int] = []
    if len(takeover):
        bounds = np.linspace(0, len(takeover), windows + 1).astype(int).tolist()
    per_window = []
    for lo, hi in itertools.pairwise(bounds):
        inside = (runs["start"] >= lo) & (runs["start"] < hi)
        part = {name: values[lo:hi] for name, values in record.items()}
        window_runs = {name: values[inside] for name, values in runs.items()}
        per_window.append(
            {"first_step": int(lo), **_figures(part, window_runs, delays[inside], gamma, False)}
        )
    position = np.arange(len(takeover)) / max(len(takeover) - 1, 1)
    agent_violation = record["agent_violation"]
    return {
        **figures,
        "delay_read": delay,
        "windows": per_window,
        "drift": {
            "epsilon_hat": trend(record["violation"][takeover], position[takeover]),
            "kappa_hat": trend(
                ~step_in[decision & agent_violation], position[decision & agent_violation]
            ),
            "false_alarm_hat": trend(
                step_in[decision & ~agent_violation], position[decision & ~agent_violation]
            ),
        },
    }


FIGURE_KEYS = (
    "steps",
    "human_steps",
    "intervention_rate",
    "takeovers",
    "epsilon_hat",
    "kappa_hat",
    "false_alarm_hat",
    "kappa_joint_hat",
    "violations_discounted",
    "episodes",
    "bound",
    "bound_holds",
)


def _figures(record: dict, runs: dict, delays: np.ndarray, gamma: float, full: bool = True) -> dict:
    compliance = compliance_figures(record, gamma)
    lengths = runs["length"]
    defined = delays[~np.isnan(delays)]
    figures = {key: compliance[key] for key in FIGURE_KEYS}
    figures.update(
        {
            "takeover_length_mean": _mean(lengths),
            "takeover_length_median": _median(lengths),
            "takeover_length_max": int(lengths.max()) if len(lengths) else None,
            "reaction_delay_mean": _mean(defined),
            "reaction_delay_median": _median(defined),
            "reaction_delay_undefined": int(np.isnan(delays).sum()),
        }
    )
    if full:
        figures["takeover_length_distribution"] = _distribution(lengths)
        figures["reaction_delay_distribution"] = _distribution(defined)
        figures["takeovers_cut_by_episode_end"] = int(runs["cut"].sum())
    return figures


def judge(
    dataset: Dataset,
    task: Task,
    rule: str | None = None,
    threshold: float | None = None,
    windows: int = 5,
    delay: int | None = None,
    gamma: float = 0.99,
) -> dict:
    """The person's figures in the units of a simulated human's (docs/humans.md, "Judging a
    person"): compliance_figures' (psi, epsilon-hat, kappa-hat, false-alarm rate, S, the
    bound), the takeover lengths and reaction delays, the same per each of `windows` equal
    stretches of steps, and a drift trend of epsilon-hat, kappa-hat and false alarms."""
    steps = judged_steps(dataset, task, rule, threshold)
    figures = judge_steps(steps, delay, windows, gamma)
    return {
        "dataset": dataset.id,
        "task": task.name,
        "rule": steps["rule"],
        "threshold": steps["threshold"],
        **figures,
    }
