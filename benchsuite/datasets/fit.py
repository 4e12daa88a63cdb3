"""Fitting a simulated human to the person in a dataset: `fit(dataset, task)` turns the
figures `judge` measures (judge.py) into a SimulatedHumanConfig, with the person's release,
minimum takeover length and fatigue read off the recorded steps."""

import numpy as np

from benchsuite.datasets.judge import decision_flags, judge_steps, judged_steps, takeover_runs
from benchsuite.datasets.store import Dataset
from benchsuite.humans.simulated import (
    FatigueConfig,
    SimulatedHumanConfig,
)
from benchsuite.tasks import Task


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
    dataset: Dataset,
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
    steps = judged_steps(dataset, task, rule, threshold)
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
