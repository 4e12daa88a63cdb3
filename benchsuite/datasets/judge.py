"""Judging the person in a dataset of human interventions, and fitting a simulated human to them.

`judge(recording, task)` re-applies an intention rule C(s, a) (the dataset's human's, or a
given one) to every recorded step, from the stored observations, the agent's proposals
(`novice_action`) and the executed actions, with the task's advisor as the simulated human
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

`fit` turns the figures into a SimulatedHumanConfig, `replay` runs a simulated human over the
recorded states and proposals (open loop: the states are the recorded ones), and `fit_holds`
compares the person's figures with a fitted human's replay, each with a bootstrap interval
over episodes.
"""

import itertools
import math

import numpy as np

from benchsuite.datasets.store import Recording
from benchsuite.errors import BadInput
from benchsuite.humans.rules import make_rule
from benchsuite.humans.simulated import (
    FatigueConfig,
    SimulatedHuman,
    SimulatedHumanConfig,
    check_threshold,
    on_task,
    task_rule,
)
from benchsuite.metrics import compliance_figures
from benchsuite.tasks import Task

Z_DRIFT = 2.393980
"""The normal quantile of the drift intervals: 95% for the three trends at once (Bonferroni,
two-sided 0.05 / 3), so that a fatigue-free person shows a drift in 1 of 20 runs."""


# --- the rule's judgement of the recorded steps ----------------------------------------------


def dataset_rule(recording: Recording, task: Task) -> tuple[str, float | None]:
    """The intention rule (and threshold) of the dataset's human on `task`; the task's default
    where its metadata names none (a person's dataset need not)."""
    human = recording.metadata.get("human") or {}
    return task_rule(human.get("rule"), task), human.get("threshold")


def judged_steps(
    recording: Recording, task: Task, rule: str | None = None, threshold: float | None = None
) -> dict:
    """The arrays `judge_steps` reads: C(s, proposal) and C(s, executed action) judged again at
    every step (`rule` None: the dataset's), with `takeover`, `t` and `episode_end`, and the
    `rule` and `threshold` they were judged with. A rule that cannot judge the task's actions,
    or a threshold out of its range, is bad input."""
    if rule is None:
        rule, recorded_threshold = dataset_rule(recording, task)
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
    obs, proposals, executed = recording["obs"], recording["novice_action"], recording["actions"]
    agent_violation = np.zeros(len(recording), dtype=bool)
    violation = np.zeros(len(recording), dtype=bool)
    for i in range(len(recording)):
        advice = advisor(obs[i])
        agent_violation[i] = judging.violates(proposals[i], advice)
        violation[i] = judging.violates(executed[i], advice)
    return {
        "takeover": recording["takeover"].astype(bool),
        "agent_violation": agent_violation,
        "violation": violation,
        "t": recording["t"].astype(int),
        "episode_end": recording["episode_end"].astype(bool),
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
    recording: Recording,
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
    steps = judged_steps(recording, task, rule, threshold)
    figures = judge_steps(steps, delay, windows, gamma)
    return {
        "dataset": recording.id,
        "task": task.name,
        "rule": steps["rule"],
        "threshold": steps["threshold"],
        **figures,
    }


# --- fitting a simulated human --------------------------------------------------------------


def release_reading(steps: dict, share: float = 0.95, chance: float = 0.5) -> tuple[str, int]:
    """(release, release_compliant_steps) from how the takeovers the person ended end: with
    `compliant`, the last k proposals of every such takeover comply. k is the largest count
    that at least `share` of them end on, and `compliant` is read only where that is no
    accident: a takeover would end on k compliant proposals by chance (the agent's rate of
    compliance while the person is in control, to the k) at most `chance` of the time."""
    takeover, agent_violation = steps["takeover"], steps["agent_violation"]
    runs = takeover_runs(takeover, steps["t"])
    ended = ~runs["cut"]
    if not ended.any() or not takeover.any():
        return "after", 3
    counted = []
    for start, length in zip(runs["start"][ended], runs["length"][ended], strict=True):
        proposals = agent_violation[start : start + length][::-1]
        counted.append(int(np.argmax(proposals)) if proposals.any() else length)
    streaks = np.asarray(counted)
    k = 0
    while (streaks >= k + 1).mean() >= share:
        k += 1
    compliant_rate = 1.0 - float(agent_violation[takeover].mean())
    if k >= 1 and compliant_rate**k <= chance:
        return "compliant", k
    return "after", 3


def minimum_takeover(steps: dict, quantile: float = 0.05) -> int:
    """The shortest takeover the person chose to end (the `quantile` of their lengths, so a
    rare stray tap does not set it); 1 when none ended."""
    runs = takeover_runs(steps["takeover"], steps["t"])
    lengths = runs["length"][~runs["cut"]]
    return max(1, int(np.floor(np.quantile(lengths, quantile)))) if len(lengths) else 1


DRIFTS = ("epsilon_hat", "kappa_hat")
"""The drifts that fatigue explains: a rise of either fits it."""

RATES = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
RECOVERIES = (0.0, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.02)


def workload(takeover: np.ndarray, rate: float, recovery: float) -> np.ndarray:
    """The fatigue workload L before each step (SimulatedHuman's: up by `rate` per
    human-controlled step, down by `recovery` per other step, in [0, 1], over the whole run)."""
    loads, load = np.empty(len(takeover)), 0.0
    for i, in_control in enumerate(takeover):
        loads[i] = load
        load = min(1.0, max(0.0, load + (rate if in_control else -recovery)))
    return loads


def _best_gain(outcomes: np.ndarray, loads: np.ndarray) -> tuple[float, float, float]:
    """(log-likelihood, base, gain) of p = base + (1 - base) gain L on a grid."""
    if not len(outcomes):
        return 0.0, 0.0, 0.0
    base = np.linspace(0.0, 0.95, 39)[:, None, None]
    gain = np.linspace(0.0, 1.0, 21)[None, :, None]
    p = np.clip(base + (1.0 - base) * gain * loads[None, None, :], 1e-6, 1 - 1e-6)
    y = outcomes[None, None, :]
    ll = (y * np.log(p) + (1 - y) * np.log(1 - p)).sum(axis=2)
    b, g = np.unravel_index(np.argmax(ll), ll.shape)
    return float(ll[b, g]), float(base[b, 0, 0]), float(gain[0, g, 0])


def fit_fatigue(steps: dict, delay: int) -> tuple[FatigueConfig, float, float]:
    """(fatigue, epsilon, kappa) of the simulated human's fatigue model by maximum likelihood
    over a grid: the workload follows from the takeover flags for each (rate, recovery), the
    person's errors and misses then give the bases and gains."""
    takeover = steps["takeover"]
    decision, step_in = decision_flags(takeover, steps["t"], delay)
    undesired = decision & steps["agent_violation"]
    errors = steps["violation"][takeover].astype(float)
    misses = (~step_in[undesired]).astype(float)
    best: tuple[float, FatigueConfig, float, float] | None = None
    for rate in RATES:
        for recovery in RECOVERIES:
            loads = workload(takeover, rate, recovery)
            ll_e, epsilon, epsilon_gain = _best_gain(errors, loads[takeover])
            ll_k, kappa, kappa_gain = _best_gain(misses, loads[undesired])
            if best is None or ll_e + ll_k > best[0]:
                fatigue = FatigueConfig(
                    rate=rate,
                    recovery=recovery,
                    epsilon_gain=epsilon_gain,
                    kappa_gain=kappa_gain,
                )
                best = (ll_e + ll_k, fatigue, epsilon, kappa)
    assert best is not None, "RATES and RECOVERIES are not empty"
    return best[1], best[2], best[3]


def fit(
    recording: Recording,
    task: Task,
    rule: str | None = None,
    threshold: float | None = None,
    windows: int = 5,
    fatigue: bool | None = None,
) -> SimulatedHumanConfig:
    """A simulated human with the person's figures: epsilon, kappa and false_alarm are the
    judge's estimates, delay the most frequent reaction delay, takeover_steps the shortest
    takeover the person ended, release from how takeovers end (`release_reading`), fatigue
    only where the judge detects a rise of epsilon-hat or kappa-hat over the run (`fatigue`
    None; True: always fitted, False: never)."""
    steps = judged_steps(recording, task, rule, threshold)
    figures = judge_steps(steps, None, windows)
    delay = figures["delay_read"]
    release, compliant_steps = release_reading(steps)
    epsilon, kappa = figures["epsilon_hat"] or 0.0, figures["kappa_hat"] or 0.0
    drift = figures["drift"]
    rising = any(drift[key]["detected"] and drift[key]["slope"] > 0 for key in DRIFTS)
    tired = None
    if rising if fatigue is None else fatigue:
        tired, epsilon, kappa = fit_fatigue(steps, delay)
    return SimulatedHumanConfig(
        epsilon=epsilon,
        kappa=kappa,
        false_alarm=figures["false_alarm_hat"] or 0.0,
        rule=steps["rule"],
        threshold=steps["threshold"],
        takeover_steps=minimum_takeover(steps),
        release=release,
        release_compliant_steps=compliant_steps,
        delay=delay,
        fatigue=tired,
    )


# --- checking the fit: a replay of the recorded proposals -----------------------------------


def replay(recording: Recording, task: Task, config: SimulatedHumanConfig, seed: int = 0) -> dict:
    """Judged step arrays (as `judged_steps` gives) of a simulated human with `config` over the
    dataset's recorded states and agent proposals, step by step: an open-loop replay (the
    states are the recorded ones, whatever this human does)."""
    human = SimulatedHuman(config, task, seed)
    obs, proposals, t = recording["obs"], recording["novice_action"], recording["t"]
    n = len(recording)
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
        "episode_end": recording["episode_end"].astype(bool),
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

RATIOS = 11
"""Ratio columns of `episode_counts`: the first seven COMPARED figures, then epsilon-hat and
kappa-hat over the first and the second half of the run."""


def episode_counts(steps: dict, delay: int) -> np.ndarray:
    """Per episode, the numerator and denominator of each of the RATIOS (columns in pairs),
    so that a figure over any multiset of episodes is a ratio of sums (`compared_figures`)."""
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
    columns = [
        per_episode(takeover), per_episode(ones),
        per_episode(starts), per_episode(ones),
        per_episode(error), per_episode(human),
        per_episode(miss), per_episode(undesired),
        per_episode(compliant & step_in), per_episode(compliant),
        per_episode(runs["length"], run_episode), per_episode(run_ones, run_episode),
        per_episode(np.where(defined, delays, 0.0), run_episode), per_episode(defined, run_episode),
    ]  # fmt: skip
    for half in (~late, late):
        columns += [per_episode(error & half), per_episode(human & half)]
        columns += [per_episode(miss & half), per_episode(undesired & half)]
    return np.stack(columns, axis=1)


def compared_figures(sums: np.ndarray) -> np.ndarray:
    """The COMPARED figures (last axis) from summed `episode_counts`; NaN where undefined."""
    numerators, denominators = sums[..., 0::2], sums[..., 1::2]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = np.where(denominators > 0, numerators / np.maximum(denominators, 1e-300), np.nan)
    early, late = ratios[..., 7:9], ratios[..., 9:11]
    return np.concatenate([ratios[..., :7], late - early], axis=-1)


def fit_holds(
    recording: Recording,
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
        seed = int(recording.metadata.get("seed") or 0) + 1
    config = on_task(config, task)
    person = judged_steps(recording, task, config.rule, config.threshold)
    fitted = replay(recording, task, config, seed)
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
        "dataset": recording.id,
        "task": task.name,
        "config": config.model_dump(mode="json"),
        "seed": seed,
        "episodes": episodes,
        "level": level,
        "figures": report,
        "holds": all(entry["within"] is not False for entry in report.values()),
    }
