"""The human:agent ratio of PVP-reweight: fixed, the scheduled shapes, the adaptive rules, and
the config errors (pydantic, and BadInput through make_algorithm)."""

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

import benchsuite.algorithms
from benchsuite.algorithms.pvp import PVPReweight, PVPReweightConfig
from benchsuite.algorithms.ratios import (
    AdaptiveRatio,
    FixedRatio,
    Ratio,
    RatioConfig,
    ScheduledRatio,
    scheduled,
)
from benchsuite.errors import BadInput

PROGRESS = (0.0, 0.25, 0.5, 1.0)


def test_fixed_ratio_is_constant():
    ratio = Ratio(FixedRatio(human_to_agent=3.0))
    assert [ratio.value(p) for p in PROGRESS] == [3.0] * 4
    ratio.observe_step(True)  # fixed: the run does not move it
    assert ratio.value(0.5) == 3.0
    assert not ratio.needs_q_values
    assert FixedRatio().human_to_agent == 2.0  # the source paper's 2:1


@pytest.mark.parametrize(("start", "end"), [(4.0, 1.0), (1.0, 3.0)])
@pytest.mark.parametrize("progress", PROGRESS)
def test_scheduled_shapes_follow_their_formulas(start, end, progress):
    p = progress
    expected = {
        "linear": start + (end - start) * p,
        "cosine": end + (start - end) * (1.0 + math.cos(math.pi * p)) / 2.0,
        "exponential": start * (end / start) ** p,
        "step": start if p < 0.5 else end,
    }
    for shape, value in expected.items():
        config = ScheduledRatio(start=start, end=end, shape=shape)
        assert scheduled(config, p) == pytest.approx(value), shape
        assert Ratio(config).value(p) == pytest.approx(value), shape


def test_scheduled_shapes_by_number():
    # start 4, end 1 at p = 0.5: linear 2.5, cosine 1 + 3 * (1 + 0) / 2 = 2.5,
    # exponential 4 * (1/4) ** 0.5 = 2; at p = 0.25 cosine 1 + 3 * (1 + cos(pi/4)) / 2
    shapes = {
        s: ScheduledRatio(start=4.0, end=1.0, shape=s) for s in ("linear", "cosine", "exponential")
    }
    assert scheduled(shapes["linear"], 0.5) == pytest.approx(2.5)
    assert scheduled(shapes["cosine"], 0.5) == pytest.approx(2.5)
    assert scheduled(shapes["exponential"], 0.5) == pytest.approx(2.0)
    assert scheduled(shapes["cosine"], 0.25) == pytest.approx(1 + 1.5 * (1 + math.sqrt(0.5)))
    assert scheduled(shapes["linear"], 0.25) == pytest.approx(3.25)
    for config in shapes.values():  # the ends, and progress outside [0, 1] is clipped
        assert scheduled(config, 0.0) == pytest.approx(4.0)
        assert scheduled(config, 1.0) == pytest.approx(1.0)
        assert scheduled(config, -0.5) == pytest.approx(4.0)
        assert scheduled(config, 1.5) == pytest.approx(1.0)


@pytest.mark.parametrize("step_at", [0.3, 0.5, 0.8])
def test_step_switches_at_step_at(step_at):
    config = ScheduledRatio(start=4.0, end=1.0, shape="step", step_at=step_at)
    assert scheduled(config, 0.0) == 4.0
    assert scheduled(config, step_at - 1e-9) == 4.0
    assert scheduled(config, step_at) == 1.0
    assert scheduled(config, 1.0) == 1.0
    values = [scheduled(config, p) for p in np.linspace(0.0, 1.0, 101)]
    assert sum(a != b for a, b in itertools.pairwise(values)) == 1  # one switch


# --------------------------------------------------------------------------- intervention_rate
def _rate(window: int, low: float = 1.0, high: float = 4.0) -> Ratio:
    return Ratio(AdaptiveRatio(rule="intervention_rate", min=low, max=high, window=window))


def test_intervention_rate_at_the_extremes():
    ratio = _rate(10)
    assert ratio.value(0.0) == 4.0  # nothing seen yet: the human data weighs most
    for _ in range(10):
        ratio.observe_step(True)
    assert ratio.psi_recent == 1.0
    assert ratio.value(0.3) == 4.0  # psi_w = 1: max
    for _ in range(10):
        ratio.observe_step(False)
    assert ratio.psi_recent == 0.0
    assert ratio.value(0.3) == 1.0  # psi_w = 0: min
    assert not ratio.needs_q_values


def test_intervention_rate_falls_as_takeovers_thin_out():
    window = 20
    ratio = _rate(window, low=1.0, high=3.0)
    values = []
    for every in (1, 2, 4, 5, 10, None):  # a takeover every `every` steps; None: never
        for t in range(window):
            ratio.observe_step(every is not None and t % every == 0)
        psi = 0.0 if every is None else 1.0 / every
        assert ratio.psi_recent == pytest.approx(psi)
        assert ratio.value(0.5) == pytest.approx(1.0 + 2.0 * psi)  # min + (max - min) * psi_w
        values.append(ratio.value(0.5))
    assert values == sorted(values, reverse=True)
    assert values[0] == 3.0 and values[-1] == 1.0
    assert all(1.0 <= v <= 3.0 for v in values)


def test_intervention_rate_counts_only_the_last_window_steps():
    window = 7
    ratio = _rate(window)
    flags = np.random.default_rng(0).random(60) < 0.4
    for n, flag in enumerate(flags, start=1):
        ratio.observe_step(bool(flag))
        recent = flags[max(0, n - window) : n]
        assert ratio.psi_recent == pytest.approx(recent.mean())
        assert 1.0 <= ratio.value(0.0) <= 4.0
        assert ratio.value(0.0) == pytest.approx(1.0 + 3.0 * recent.mean())
    # a takeover leaves the window after `window` steps
    ratio = _rate(5)
    ratio.observe_step(True)
    for _ in range(4):
        ratio.observe_step(False)
    assert ratio.psi_recent == pytest.approx(1 / 5)
    ratio.observe_step(False)
    assert ratio.psi_recent == 0.0


# --------------------------------------------------------------------------- proxy_gap
def _gap(smoothing: float = 0.0, q_bound: float = 1.0, low: float = 1.0, high: float = 4.0):
    config = AdaptiveRatio(rule="proxy_gap", min=low, max=high, smoothing=smoothing)
    return Ratio(config, q_bound=q_bound)


@pytest.mark.parametrize("q_bound", [1.0, 2.0])
def test_proxy_gap_maps_the_gap_into_the_bounds(q_bound):
    ratio = _gap(q_bound=q_bound)
    assert ratio.needs_q_values
    assert ratio.value(0.0) == 4.0  # no update yet: max
    values = []
    for g in np.linspace(-1.0, 3.0 * q_bound, 41):
        ratio.observe_update(q_human=0.3 + g, q_agent=0.3)  # smoothing 0: the gap is the last one
        quality = min(1.0, max(0.0, g / (2 * q_bound)))
        assert ratio.value(0.0) == pytest.approx(4.0 - 3.0 * quality)
        assert 1.0 <= ratio.value(0.0) <= 4.0
        values.append(ratio.value(0.0))
        if g <= 0:
            assert ratio.value(0.0) == 4.0  # no separation: max
        if g >= 2 * q_bound:
            assert ratio.value(0.0) == pytest.approx(1.0)  # the proxy targets reached: min
    assert values == sorted(values, reverse=True)
    ratio.observe_update(q_human=q_bound, q_agent=0.0)  # halfway to 2 * q_bound
    assert ratio.value(0.0) == pytest.approx(2.5)


def test_proxy_gap_smooths_the_gap_and_moves_toward_min_as_it_grows():
    ratio = _gap(smoothing=0.5)
    ratio.observe_update(1.0, 1.0)  # the first gap is taken as it is: 0
    assert ratio.gap == 0.0
    ratio.observe_update(2.0, 0.0)  # 0.5 * 0 + 0.5 * 2 = 1
    assert ratio.gap == pytest.approx(1.0)
    assert ratio.value(0.0) == pytest.approx(2.5)
    values = [ratio.value(0.0)]
    for _ in range(30):  # the critic separates the actions ever better: gap 2 * q_bound
        ratio.observe_update(1.0, -1.0)
        values.append(ratio.value(0.0))
    assert values == sorted(values, reverse=True)
    assert values[-1] == pytest.approx(1.0, abs=1e-6)
    for _ in range(30):  # the gap closes: back toward max
        ratio.observe_update(0.0, 0.5)
    assert ratio.value(0.0) == 4.0


# --------------------------------------------------------------------------- config errors
def _locs(error: ValidationError) -> list[tuple]:
    return [tuple(problem["loc"]) for problem in error.errors()]


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"mode": "fixed", "human_to_agent": 0.0}, "human_to_agent"),
        ({"mode": "fixed", "human_to_agent": -2.0}, "human_to_agent"),
        ({"mode": "scheduled", "start": 0.0}, "start"),
        ({"mode": "scheduled", "end": -1.0}, "end"),
        ({"mode": "scheduled", "shape": "quadratic"}, "shape"),
        ({"mode": "scheduled", "step_at": 1.0}, "step_at"),
        ({"mode": "adaptive", "rule": "reward"}, "rule"),
        ({"mode": "adaptive", "min": 0.0}, "min"),
        ({"mode": "adaptive", "window": 0}, "window"),
        ({"mode": "adaptive", "smoothing": 1.0}, "smoothing"),
        ({"mode": "fixed", "ratio": 2.0}, "ratio"),  # extra key
        ({"mode": "adaptive", "rule": "proxy_gap", "windows": 10}, "windows"),  # extra key
    ],
)
def test_bad_ratio_configs_name_the_field(spec, field):
    with pytest.raises(ValidationError) as caught:
        TypeAdapter(RatioConfig).validate_python(spec)
    assert any(loc[-1] == field for loc in _locs(caught.value)), _locs(caught.value)
    # inside the algorithm's config the path leads through `ratio`
    with pytest.raises(ValidationError) as caught:
        PVPReweightConfig.model_validate({"ratio": spec})
    assert any(loc[0] == "ratio" and loc[-1] == field for loc in _locs(caught.value))


def test_min_above_max_is_refused():
    with pytest.raises(ValidationError, match=r"min \(3\.0\) must not exceed max \(2\.0\)"):
        AdaptiveRatio(min=3.0, max=2.0)
    assert AdaptiveRatio(min=2.0, max=2.0).min == 2.0  # equal bounds: a constant ratio


def test_unknown_mode_and_extra_keys_of_the_algorithm():
    with pytest.raises(ValidationError) as caught:
        PVPReweightConfig.model_validate({"ratio": {"mode": "random"}})
    assert _locs(caught.value)[0][0] == "ratio"
    with pytest.raises(ValidationError) as caught:
        PVPReweightConfig.model_validate({"apply": "gradient"})
    assert _locs(caught.value) == [("apply",)]
    with pytest.raises(ValidationError) as caught:
        PVPReweightConfig.model_validate({"ratios": {"mode": "fixed"}})
    assert _locs(caught.value) == [("ratios",)]
    config = PVPReweightConfig.model_validate({"ratio": {"mode": "scheduled", "shape": "cosine"}})
    assert isinstance(config.ratio, ScheduledRatio) and config.ratio.shape == "cosine"
    assert isinstance(PVPReweightConfig().ratio, FixedRatio)


# --------------------------------------------------------------------------- make_algorithm
SPACES = (
    gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
    gym.spaces.Box(-1.0, 1.0, (2,), np.float32),
)


def test_make_algorithm_builds_the_configured_algorithm():
    make = benchsuite.algorithms.make_algorithm
    spec = {
        "algo": "pvp_reweight",
        "hidden": [8],
        "ratio": {"mode": "adaptive", "rule": "proxy_gap", "min": 1.5, "max": 3.0},
    }
    algo = make(spec, *SPACES, 0)
    assert isinstance(algo, PVPReweight)
    assert algo.config.ratio.rule == "proxy_gap"
    assert algo.ratio.needs_q_values
    assert algo.curve_extras() == {"ratio": 3.0}


@pytest.mark.parametrize(
    ("ratio", "path"),
    [
        ({"mode": "fixed", "human_to_agent": 0}, "suite.algorithms[1].ratio.human_to_agent"),
        ({"mode": "adaptive", "min": 3, "max": 2}, "suite.algorithms[1].ratio: min"),
        ({"mode": "scheduled", "shape": "quadratic"}, "suite.algorithms[1].ratio.shape"),
        ({"mode": "adaptive", "rule": "reward"}, "suite.algorithms[1].ratio.rule"),
        ({"mode": "fixed", "bogus": 1}, "suite.algorithms[1].ratio.bogus"),
    ],
)
def test_make_algorithm_reports_bad_ratios_with_the_field_path(ratio, path):
    make = benchsuite.algorithms.make_algorithm
    spec = {"algo": "pvp_reweight", "hidden": [8], "ratio": ratio}
    with pytest.raises(BadInput) as caught:
        make(spec, *SPACES, 0, where="suite.algorithms[1]")
    assert path in str(caught.value)


def test_make_algorithm_refuses_unknown_algorithms_and_keys():
    make = benchsuite.algorithms.make_algorithm
    with pytest.raises(BadInput, match="pvp_reweight"):
        make({"algo": "pvp_reweigh"}, *SPACES, 0)  # a close match is suggested
    with pytest.raises(BadInput, match=r"algorithm\.learning_rte"):
        make({"algo": "pvp", "learning_rte": 1e-3}, *SPACES, 0)
