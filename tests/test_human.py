"""The simulated human: its intention rules, its measured epsilon/kappa/false alarms, the mistake
kinds, the takeover dynamics (minimum length, compliant release, reaction delay) and fatigue.

Every figure here is computed by `benchsuite.metrics` from C and the takeover flags of the step
record (SharedControl.log), never from the human's random draws.
"""

import functools
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from benchsuite.control import SharedControl
from benchsuite.errors import BadInput
from benchsuite.humans import SimulatedHuman, make_human
from benchsuite.humans.rules import RULES, DirectionRule, GapRule, make_rule
from benchsuite.inspection import inspect_human, stand_in_agent
from benchsuite.metrics import compliance_figures
from benchsuite.registry import TASKS
from benchsuite.tasks import Advice

HORIZON = 200  # shorter than the tasks' 500: more episodes (fresh starts) per run


@dataclass
class Run:
    log: dict  # the ComplianceLog's arrays
    figures: dict  # SharedControl.log.figures()
    human: SimulatedHuman
    infos: list
    epsilon_now: list  # the human's epsilon_t before each step
    kappa_now: list
    workload: list  # the human's workload after each step
    observations: list  # the observation the human judged at each step


def run(spec, task="reach-v3", agent="random", steps=2000, seed=0, scale=None, human_seed=None):
    """`steps` steps of `human` over a stand-in agent, as `inspect_human` runs them."""
    task_obj = TASKS.get(task)
    human = make_human(dict(spec), task_obj, seed if human_seed is None else human_seed)
    env = SharedControl(task_obj.make_env(seed, HORIZON), human)
    policy = stand_in_agent(agent, task_obj, scale, seed)
    obs, _ = env.reset(seed=seed)
    infos, epsilon_now, kappa_now, workload, observations = [], [], [], [], []
    for _ in range(steps):
        observations.append(obs)
        epsilon_now.append(human.epsilon_now)
        kappa_now.append(human.kappa_now)
        obs, _, terminated, truncated, info = env.step(policy(obs))
        infos.append(info)
        workload.append(human.workload)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return Run(
        env.log.arrays(),
        env.log.figures(),
        human,
        infos,
        epsilon_now,
        kappa_now,
        workload,
        observations,
    )


@functools.cache
def _cached(spec_json, **kwargs):
    return run(json.loads(spec_json), **kwargs)


def cached_run(spec, **kwargs):
    """`run`, shared by the tests that only read the same run."""
    return _cached(json.dumps(spec, sort_keys=True), **kwargs)


def within(estimate, p, n, k=4.0):
    """Whether an estimated probability is within k binomial standard errors of p."""
    return abs(estimate - p) <= k * math.sqrt(p * (1.0 - p) / n)


def episodes(log):
    """(start, stop) index pairs of the episodes in a log; the last one may be incomplete."""
    starts = np.flatnonzero(log["t"] == 0)
    return list(zip(starts, [*starts[1:], len(log["t"])], strict=True))


def true_runs(flags, log):
    """(start, length, cut) of each run of True in `flags` within an episode; `cut` when the
    run reaches the last step of its episode or of the log (the episode end may have cut it)."""
    runs = []
    for start, stop in episodes(log):
        t = start
        while t < stop:
            if not flags[t]:
                t += 1
                continue
            first = t
            while t < stop and flags[t]:
                t += 1
            runs.append((first, t - first, t == stop))
    return runs


# --- the intention rules on literal vectors ---------------------------------------------------

E = np.array([0.8, 0.0, 0.0, 0.0], dtype=np.float32)  # a fast expert motion along x, gripper 0


def advice(action, std: float = 0.1) -> Advice:
    """The expert's advice: `action`, from a Gaussian of `std` per dimension."""
    action = np.asarray(action, dtype=np.float32)
    return Advice(action, std=np.full(action.shape, std))


def test_the_same_action_is_compliant_under_every_rule():
    for rule in RULES.values():
        assert not rule.violates(E.copy(), advice(E))


def test_a_slower_motion_the_expert_s_way_is_intention_not_a_gap():
    half = E * 0.5  # |a - e|_inf = 0.4 > 0.25 and |a - e|_2 = 0.4 > tolerance 0.3
    assert not DirectionRule().violates(half, advice(E))  # same direction: cosine 1
    assert GapRule(threshold=0.25, norm="linf").violates(half, advice(E))
    assert make_rule("gap_linf").violates(half, advice(E))
    assert not make_rule("gap_l2").violates(half, advice(E))  # 0.4 <= 0.5


def test_the_opposite_direction_violates():
    assert DirectionRule().violates(-E, advice(E))
    assert make_rule("gap_linf").violates(-E, advice(E))
    assert make_rule("gap_l2").violates(-E, advice(E))


def test_a_small_motion_close_to_a_nearly_still_expert_is_accepted_whatever_its_direction():
    slow = np.array([0.1, 0.0, 0.0, 0.0])
    # cosine -1, but |a - e|_2 = 0.2 <= tolerance 0.3
    assert not DirectionRule().violates(-slow, advice(slow))
    # the same cosine with a gap beyond the tolerance violates
    assert DirectionRule().violates(np.array([-0.3, 0.0, 0.0, 0.0]), advice(slow))


def test_the_gripper_is_judged_only_where_the_expert_s_is_decisive():
    close = np.array([0.5, 0.0, 0.0, 1.0])  # |e[3]| = 1 >= deadband 0.5
    assert not DirectionRule().violates(np.array([0.5, 0.0, 0.0, 0.7]), advice(close))
    assert DirectionRule().violates(np.array([0.5, 0.0, 0.0, -1.0]), advice(close))  # wrong sign
    # 0 is not closing
    assert DirectionRule().violates(np.array([0.5, 0.0, 0.0, 0.0]), advice(close))
    idle = np.array([0.5, 0.0, 0.0, 0.0])  # the expert's gripper is 0: not judged
    assert not DirectionRule().violates(np.array([0.5, 0.0, 0.0, -1.0]), advice(idle))
    weak = np.array([0.5, 0.0, 0.0, 0.4])  # below the deadband: not judged either
    assert not DirectionRule().violates(np.array([0.5, 0.0, 0.0, -1.0]), advice(weak))


def test_gap_l2_and_gap_linf_differ_by_norm():
    expert = np.zeros(4)
    one_axis = np.array([0.3, 0.0, 0.0, 0.0])  # linf 0.3 > 0.25, l2 0.3 <= 0.5
    assert make_rule("gap_linf").violates(one_axis, advice(expert))
    assert not make_rule("gap_l2").violates(one_axis, advice(expert))
    spread = np.full(4, 0.24)  # linf 0.24 <= 0.25, l2 0.48
    assert not make_rule("gap_linf").violates(spread, advice(expert))
    assert not make_rule("gap_l2").violates(spread, advice(expert))  # 0.48 <= 0.5
    assert make_rule("gap_l2", 0.4).violates(spread, advice(expert))  # 0.48 > 0.4


def test_the_density_rule_thresholds_the_expert_s_gaussian_density():
    # N(0, 0.1^2) in 2 dimensions peaks at 1 / (2 pi 0.01) = 15.9; density 0.05 lies at
    # |z|^2 = 2 ln(15.9 / 0.05), |a - mean| = 0.339 along one axis.
    rule, expert = make_rule("density"), advice([0.0, 0.0], std=0.1)
    assert not rule.violates(np.array([0.33, 0.0]), expert)
    assert rule.violates(np.array([0.35, 0.0]), expert)
    assert rule.violates(np.array([0.25, 0.25]), expert)  # |a - mean| = 0.354
    assert make_rule("density", 1.0).violates(np.array([0.25, 0.0]), expert)  # 15.9 e^-3.1 < 1
    wide = advice([0.0, 0.0], std=1.0)  # peak 0.159: a wide expert accepts more
    assert not rule.violates(np.array([1.0, 1.0]), wide)  # 0.159 e^-1 = 0.058
    assert rule.violates(np.array([1.5, 1.0]), wide)  # 0.159 e^-1.625 = 0.031


def test_the_density_rule_needs_a_gaussian_expert():
    with pytest.raises(ValueError, match="Gaussian"):
        make_rule("density").violates(E, Advice(E))  # a scripted expert: no std


def test_make_rule_overrides_only_the_threshold():
    assert make_rule("direction") is RULES["direction"]
    assert make_rule("gap_linf").threshold == 0.25
    assert make_rule("gap_l2").threshold == 0.5
    strict = make_rule("direction", 0.95)
    assert strict.threshold == 0.95
    assert strict.tolerance == DirectionRule().tolerance
    assert RULES["direction"].threshold == 0.8  # the shared default is untouched
    expert = advice([1.0, 0.0, 0.0, 0.0])
    off_axis = np.array([0.45, 0.45 * math.tan(math.acos(0.9)), 0.0, 0.0])  # cosine 0.9
    assert not make_rule("direction").violates(off_axis, expert)  # 0.9 >= 0.8
    assert strict.violates(off_axis, expert)  # 0.9 < 0.95, gap 0.59 > 0.3
    loose = make_rule("gap_linf", 0.6)
    assert loose.norm == "linf"
    assert not loose.violates(E * 0.5, advice(E))


# --- configuration ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "mentions"),
    [
        ({"epsilon": 1.5}, "human.epsilon"),
        ({"kappa": -0.1}, "human.kappa"),
        ({"false_alarm": 2}, "human.false_alarm"),
        ({"rule": "cosine"}, "direction"),
        ({"mistake": "bogus"}, "uniform"),
        ({"takeover_steps": 0}, "human.takeover_steps"),
        ({"delay": -1}, "human.delay"),
        ({"rule": "direction", "threshold": 1.0}, "cosine"),
        ({"rule": "gap_l2", "threshold": 0.0}, "distance"),
        ({"fatigue": {"rate": 2.0}}, "human.fatigue.rate"),
        ({"epsilonn": 0.1}, "unknown key"),
    ],
)
def test_bad_human_specs_are_bad_input_naming_the_field(spec, mentions):
    with pytest.raises(BadInput, match=mentions.replace(".", r"\.")):
        make_human({"model": "simulated", **spec}, TASKS.get("reach-v3"), 0)


# --- measured epsilon, kappa and false alarms -------------------------------------------------

RATES = {"epsilon": 0.2, "kappa": 0.3, "false_alarm": 0.1}


@pytest.mark.parametrize(
    ("task", "seed", "spec"),
    [
        ("reach-v3", 0, RATES),
        ("reach-v3", 1, RATES),
        ("drawer-close-v3", 0, RATES),
        ("drawer-close-v3", 2, RATES),
        ("button-press-topdown-v3", 0, RATES),
        ("button-press-topdown-v3", 3, RATES),
        ("reach-v3", 4, {"epsilon": 0.05, "kappa": 0.6, "false_alarm": 0.4}),
        ("drawer-close-v3", 5, {"epsilon": 0.5, "kappa": 0.05, "false_alarm": 0.0}),
        # non-default dynamics: the denominators count decision steps only
        ("reach-v3", 6, {**RATES, "takeover_steps": 3, "delay": 2, "false_alarm": 0.3}),
    ],
)
def test_measured_rates_match_the_set_ones_within_sampling_error(task, seed, spec):
    """Tolerance: 4 binomial standard errors sqrt(p (1 - p) / n), n the figure's actual
    denominator in the log (human steps for epsilon; violating, resp. compliant, proposals at
    decision steps for kappa, resp. false alarms). Each decision and each issued action is an
    independent draw with the set probability, so a figure off by more than 4 SE (a chance of
    about 6e-5 per figure) means the human or the metric is wrong. A set value of 0 must be met
    exactly."""
    result = run(spec, task=task, seed=seed, steps=3000)
    log, figures = result.log, result.figures
    takeover, decision, step_in = log["takeover"], log["decision"], log["step_in"]
    violating, violation = log["agent_violation"], log["violation"]
    n_epsilon = int(takeover.sum())
    n_kappa = int((decision & violating).sum())
    n_false_alarm = int((decision & ~violating).sum())
    assert n_epsilon >= 300 and n_kappa >= 300
    # uniform mistakes are always realisable: every mistake violates C
    assert result.human.unrealised_mistakes == 0
    assert figures["epsilon_hat"] == pytest.approx((takeover & violation).sum() / n_epsilon)
    assert figures["kappa_hat"] == pytest.approx((decision & violating & ~step_in).sum() / n_kappa)
    assert within(figures["epsilon_hat"], spec["epsilon"], n_epsilon)
    assert within(figures["kappa_hat"], spec["kappa"], n_kappa)
    if spec["false_alarm"] == 0.0:
        assert figures["false_alarm_hat"] in (0.0, None)
    else:
        assert n_false_alarm >= 80
        assert within(figures["false_alarm_hat"], spec["false_alarm"], n_false_alarm)
    # eq. 5 counts every step: the undesired proposals let through over all steps
    assert figures["kappa_joint_hat"] == pytest.approx((~takeover & violating).mean())


def test_inspect_human_gives_the_figures_of_the_same_run():
    spec = {"epsilon": 0.2, "kappa": 0.3, "false_alarm": 0.1}
    report = inspect_human(TASKS.get("reach-v3"), spec, "random", None, 600, 0, HORIZON)
    mine = run(spec, steps=600, seed=0)
    for key, value in mine.figures.items():
        assert report[key] == value, key
    assert report["mistakes"] == mine.human.mistakes
    assert report["human"]["epsilon"] == 0.2


def test_a_human_that_always_misses_never_steps_in():
    result = cached_run({"kappa": 1.0, "false_alarm": 0.0}, steps=1500)
    log = result.log
    assert log["agent_violation"].sum() > 1000  # a random agent proposes plenty to correct
    assert not log["takeover"].any()
    assert not log["step_in"].any()
    assert log["decision"].all()
    assert result.figures["kappa_hat"] == 1.0
    assert result.figures["epsilon_hat"] is None  # no human steps: nothing to count
    assert result.figures["intervention_rate"] == 0.0
    assert np.array_equal(log["violation"], log["agent_violation"])


@pytest.mark.parametrize("task", ["reach-v3", "drawer-close-v3"])
def test_a_perfect_human_steps_in_on_every_undesired_proposal_and_never_errs(task):
    result = run({"epsilon": 0.0, "kappa": 0.0}, task=task, steps=1500)
    log, infos = result.log, result.infos
    violating = log["agent_violation"]
    assert violating.sum() > 500
    assert log["takeover"][violating].all()
    assert not log["takeover"][~violating].any()  # false_alarm 0
    assert not any(info["human_error"] for info in infos)
    assert not any(info["missed"] for info in infos)
    assert not log["violation"][log["takeover"]].any()
    assert not log["violation"].any()  # so nothing undesired is ever executed
    figures = result.figures
    assert figures["epsilon_hat"] == 0.0
    assert figures["kappa_hat"] == 0.0
    assert figures["kappa_joint_hat"] == 0.0
    assert figures["violations_discounted"] == 0.0
    assert figures["bound_holds"] is True


# --- determinism -------------------------------------------------------------------------------


def _actions(result, key):
    return np.stack([info[key] for info in result.infos])


def test_the_same_seed_gives_the_same_step_record_and_another_seed_another():
    spec = {"epsilon": 0.2, "kappa": 0.3, "false_alarm": 0.1, "mistake": "noise"}
    first, again = run(spec, steps=400, seed=3), run(spec, steps=400, seed=3)
    for name in first.log:
        assert np.array_equal(first.log[name], again.log[name]), name
    for key in ("proposal", "executed_action"):
        assert np.array_equal(_actions(first, key), _actions(again, key)), key
    assert first.figures == again.figures

    other = run(spec, steps=400, seed=4)
    assert not np.array_equal(first.log["takeover"], other.log["takeover"])
    assert not np.array_equal(_actions(first, "proposal"), _actions(other, "proposal"))
    # the human's own seed matters too: same env and agent, another human seed
    other_human = run(spec, steps=400, seed=3, human_seed=4)
    assert np.array_equal(_actions(first, "proposal")[:1], _actions(other_human, "proposal")[:1])
    assert not np.array_equal(first.log["takeover"], other_human.log["takeover"])


# --- mistake kinds -----------------------------------------------------------------------------


def _mistakes_add_up(result):
    """epsilon_hat from the record agrees with the human's counters when epsilon = 1: every
    human step is a mistake, and exactly the unrealised ones do not violate C."""
    human, figures = result.human, result.figures
    assert human.mistakes == figures["human_steps"] > 0
    expected = 1.0 - human.unrealised_mistakes / human.mistakes
    assert figures["epsilon_hat"] == pytest.approx(expected)


def test_uniform_mistakes_are_always_realised():
    result = cached_run({"epsilon": 1.0, "mistake": "uniform"}, steps=1000)
    assert result.figures["epsilon_hat"] == 1.0
    assert result.human.unrealised_mistakes == 0
    _mistakes_add_up(result)


def test_a_noop_mistake_cannot_violate_where_the_expert_is_nearly_still():
    # A slow expert agent approaches the goal, where the reach expert slows down; the human
    # takes over on false alarms and its no-op then moves too little to violate the direction
    # rule. Far from the goal the no-op violates (the expert moves fast).
    result = cached_run(
        {"epsilon": 1.0, "mistake": "noop", "false_alarm": 0.5}, agent="slow-expert", steps=1500
    )
    human = result.human
    assert 0 < human.unrealised_mistakes < human.mistakes
    assert result.figures["epsilon_hat"] < 1.0
    _mistakes_add_up(result)
    # The human's action is a no-op, and it violates exactly where the expert's motion exceeds
    # the rule's tolerance (reach's expert gripper is 0: not judged).
    expert = TASKS.get("reach-v3").make_expert()
    tolerance = DirectionRule().tolerance
    for step in np.flatnonzero(result.log["takeover"]):
        assert not result.infos[step]["executed_action"].any()
        fast = float(np.linalg.norm(expert(result.observations[step])[:3])) > tolerance
        assert result.log["violation"][step] == fast


def test_small_noise_mistakes_are_mostly_unrealisable():
    result = cached_run({"epsilon": 1.0, "mistake": "noise", "mistake_scale": 0.01}, steps=1000)
    human = result.human
    assert human.unrealised_mistakes > 0
    assert human.unrealised_mistakes >= 0.9 * human.mistakes
    assert result.figures["epsilon_hat"] <= 0.1
    _mistakes_add_up(result)


def test_large_noise_mistakes_are_realised():
    result = cached_run({"epsilon": 1.0, "mistake": "noise", "mistake_scale": 0.5}, steps=1000)
    assert result.human.unrealised_mistakes <= 0.05 * result.human.mistakes
    _mistakes_add_up(result)


# --- takeover dynamics -------------------------------------------------------------------------


def test_a_takeover_lasts_at_least_takeover_steps():
    result = cached_run({"kappa": 0.5, "takeover_steps": 5}, steps=2000)
    log = result.log
    runs = [(start, length) for start, length, cut in true_runs(log["takeover"], log) if not cut]
    assert len(runs) >= 30
    # each takeover holds 5 steps, then a fresh decision may start another at once: run
    # lengths are multiples of 5
    assert all(length >= 5 and length % 5 == 0 for _, length in runs), runs
    # each takeover: its decision step, then 4 held steps without a decision
    starts = np.flatnonzero(log["step_in"])
    assert len(starts) >= 50
    assert log["takeover"][starts].all() and log["decision"][starts].all()
    for start, stop in episodes(log):
        for s in starts[(starts >= start) & (starts < stop)]:
            held = slice(s + 1, min(s + 5, stop))
            assert log["takeover"][held].all()
            assert not log["decision"][held].any()
            if s + 5 < stop:
                assert log["decision"][s + 5]  # then the human decides afresh
    # no takeover carries over an episode end: each episode starts with a decision
    assert log["decision"][log["t"] == 0].all()


def test_release_compliant_hands_back_after_k_compliant_proposals():
    # An expert agent proposes only compliant actions; false_alarm 1 makes the human step in
    # at every decision. Each takeover lasts exactly 3 steps (the 3 compliant proposals of
    # `release_compliant_steps`, the first one at the start), then a fresh decision.
    spec = {"false_alarm": 1.0, "release": "compliant", "release_compliant_steps": 3}
    result = cached_run(spec, agent="expert", steps=600)
    log = result.log
    assert not log["agent_violation"].any()
    assert log["takeover"].all()
    assert np.array_equal(log["decision"], log["t"] % 3 == 0)
    assert np.array_equal(log["step_in"], log["decision"])


def test_release_compliant_holds_until_k_compliant_proposals_in_a_row():
    spec = {"release": "compliant", "release_compliant_steps": 3}
    result = cached_run(spec, agent="noisy-expert", scale=0.3, steps=2000)
    log = result.log
    violating, takeover, decision = log["agent_violation"], log["takeover"], log["decision"]
    assert 0.2 < violating.mean() < 0.8  # a mix of compliant and undesired proposals
    released = held = 0
    for start, stop in episodes(log):
        streak = None  # compliant proposals in a row since the current takeover started
        for t in range(start, stop):
            if streak is not None:  # the human was in control at the previous step
                if streak < 3:
                    assert takeover[t] and not decision[t], t
                    held += 1
                else:
                    assert decision[t], t
                    released += 1
                    streak = None
            if takeover[t]:
                if decision[t]:
                    streak = 0
                streak = 0 if violating[t] else streak + 1
    assert released >= 30 and held >= 100


def test_a_reaction_delay_starts_the_takeover_delay_steps_after_the_decision():
    result = cached_run({"kappa": 0.0, "delay": 2}, steps=2000)
    log = result.log
    checked = 0
    for start, stop in episodes(log):
        violating = np.flatnonzero(log["agent_violation"][start:stop])
        if not len(violating) or start + violating[0] + 2 >= stop:
            continue
        d = start + violating[0]  # the first undesired proposal: a decision to step in
        assert log["decision"][d] and log["step_in"][d] and not log["takeover"][d]
        assert not log["takeover"][d + 1] and not log["decision"][d + 1]
        assert log["takeover"][d + 2] and log["takeover_start"][d + 2]
        assert not log["decision"][d + 2]
        checked += 1
    assert checked >= 5
    # everywhere: each takeover starts 2 steps after a decision to step in, in its episode
    for s in np.flatnonzero(log["takeover_start"]):
        assert log["t"][s] >= 2 and log["step_in"][s - 2]
    figures = result.figures
    assert figures["kappa_hat"] == 0.0  # the human never failed to decide to step in
    # ... but the proposals of the decision step and the delay were executed
    assert figures["kappa_joint_hat"] > 0.1
    assert any(info["missed"] for info in result.infos)


# --- fatigue -----------------------------------------------------------------------------------

TIRING = {"rate": 0.05, "recovery": 0.0, "epsilon_gain": 1.0, "kappa_gain": 0.0}


def test_fatigue_raises_epsilon_with_human_steps():
    result = run({"epsilon": 0.0, "kappa": 0.0, "fatigue": TIRING}, steps=200)
    log = result.log
    takeover = log["takeover"]
    human_steps_before = np.concatenate([[0], np.cumsum(takeover)[:-1]])
    # recovery 0: epsilon_t = L_t = min(1, 0.05 * human steps so far)
    expected = np.minimum(1.0, 0.05 * human_steps_before)
    assert np.allclose(result.epsilon_now, expected)
    assert np.all(np.diff(result.epsilon_now) >= 0.0)
    assert result.epsilon_now[-1] == 1.0
    assert result.kappa_now == [0.0] * 200  # kappa_gain 0
    # the human errs more in the later half of the log than in the first
    half = len(takeover) // 2
    first = compliance_figures({name: flags[:half] for name, flags in log.items()})
    later = compliance_figures({name: flags[half:] for name, flags in log.items()})
    assert first["human_steps"] >= 40 and later["human_steps"] >= 40
    assert later["epsilon_hat"] > first["epsilon_hat"]
    assert first["epsilon_hat"] < 0.95 and later["epsilon_hat"] == 1.0


def test_fatigue_workload_rises_in_control_and_recovers_outside():
    fatigue = {"rate": 0.1, "recovery": 0.05, "epsilon_gain": 0.5, "kappa_gain": 1.0}
    result = run({"epsilon": 0.2, "kappa": 0.4, "fatigue": fatigue}, steps=400)
    workload = 0.0
    for t, takeover in enumerate(result.log["takeover"]):
        epsilon = 0.2 + 0.8 * 0.5 * workload
        kappa = 0.4 + 0.6 * 1.0 * workload
        assert result.epsilon_now[t] == pytest.approx(epsilon)
        assert result.kappa_now[t] == pytest.approx(kappa)
        workload = min(1.0, max(0.0, workload + (0.1 if takeover else -0.05)))
        assert result.workload[t] == pytest.approx(workload)
    assert max(result.workload) > 0.0
    assert min(result.workload[10:]) < max(result.workload)  # it recovers


def test_fatigue_is_off_by_default():
    result = cached_run({"epsilon": 0.1, "kappa": 0.2}, steps=500)
    assert result.human.config.fatigue is None
    assert result.figures["human_steps"] > 100
    assert result.workload == [0.0] * 500
    assert set(result.epsilon_now) == {0.1} and set(result.kappa_now) == {0.2}


def test_a_delayed_human_already_in_control_keeps_it_without_a_gap():
    """The reaction delay applies when stepping in from agent control; a human that decides
    afresh while in control stays in control (back-to-back takeover steps are possible)."""
    task = TASKS.get("reach-v3")
    plain = inspect_human(task, {"kappa": 0.0}, "random", None, 1000, seed=0)
    delayed = inspect_human(task, {"kappa": 0.0, "delay": 1}, "random", None, 1000, seed=0)
    assert delayed["takeovers"] < delayed["human_steps"] / 3
    assert delayed["intervention_rate"] > 0.8 * plain["intervention_rate"]
