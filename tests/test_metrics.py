"""The compliance figures on hand-written step records, against plain arithmetic."""

import numpy as np
import pytest

from benchsuite.errors import BadInput
from benchsuite.metrics import FLAGS, ComplianceLog, compliance_figures


def record(**columns) -> dict[str, np.ndarray]:
    out = {}
    for name, values in columns.items():
        dtype = int if name == "t" else bool
        out[name] = np.array(values, dtype=dtype)
    return out


# Two complete episodes (A: 4 steps, B: 3 steps) and an incomplete one (C: 2 steps).
#   step  ep t  decision proposal   in control          executed
#   0     A  0  yes      compliant  no                  fine
#   1     A  1  yes      violates   takeover starts     fine
#   2     A  2  no       compliant  held                human error
#   3     A  3  yes      violates   missed              violates
#   4     B  0  yes      compliant  no                  fine
#   5     B  1  yes      compliant  false alarm         fine
#   6     B  2  yes      violates   missed              violates
#   7     C  0  yes      violates   takeover starts     fine
#   8     C  1  yes      violates   missed              violates
TINY = record(
    t=[0, 1, 2, 3, 0, 1, 2, 0, 1],
    episode_end=[0, 0, 0, 1, 0, 0, 1, 0, 0],
    takeover=[0, 1, 1, 0, 0, 1, 0, 1, 0],
    takeover_start=[0, 1, 0, 0, 0, 1, 0, 1, 0],
    decision=[1, 1, 0, 1, 1, 1, 1, 1, 1],
    agent_violation=[0, 1, 0, 1, 0, 0, 1, 1, 1],
    violation=[0, 0, 1, 1, 0, 0, 1, 0, 1],
)


def test_figures_of_a_tiny_record_by_hand():
    figures = compliance_figures(TINY, gamma=0.5)
    psi = 4 / 9  # steps 1, 2, 5, 7 in control
    epsilon = 1 / 4  # of those, step 2 violates
    kappa = 3 / 5  # violating proposals at decision steps: 1, 3, 6, 7, 8; let through: 3, 6, 8
    kappa_joint = 3 / 9  # not in control and violating: 3, 6, 8
    false_alarm = 1 / 3  # compliant proposals at decision steps: 0, 4, 5 (2 is held); taken: 5
    # S: episode A violates at t = 2 and t = 3, episode B at t = 2; episode C is incomplete
    s_a = 0.5**2 + 0.5**3
    s_b = 0.5**2
    s = (s_a + s_b) / 2  # 0.3125
    bound = (kappa_joint + epsilon * psi) / (1 - 0.5)  # 8/9
    expected = {
        "steps": 9,
        "human_steps": 4,
        "intervention_rate": psi,
        "takeovers": 3,
        "epsilon_hat": epsilon,
        "kappa_hat": kappa,
        "kappa_joint_hat": kappa_joint,
        "false_alarm_hat": false_alarm,
        "violations_discounted": s,
        "episodes": 2,
        "gamma": 0.5,
        "bound": bound,
        "bound_holds": True,
        # the discounted shares (weight 0.5^t), over episodes A and B only (C is incomplete):
        # weights A 1, .5, .25, .125 and B 1, .5, .25, in all 3.625; in control: steps 1 (.5),
        # 2 (.25), 5 (.5); of those, step 2 violates; let through violating: 3 (.125), 6 (.25)
        "intervention_rate_discounted": 1.25 / 3.625,
        "epsilon_hat_discounted": 0.25 / 1.25,
        "kappa_joint_hat_discounted": 0.375 / 3.625,
        # (0.375 + 0.25) / 3.625 / 0.5: the discounted violations over the weights' sum
        "bound_discounted": 0.625 / 3.625 / 0.5,
        "bound_discounted_holds": True,
        # steps 0-1, 2-3, 4-5, 6-7, 8 in control: 1, 1, 1, 1, 0 of 2, 2, 2, 2, 1
        "intervention_rate_by_fifth": [0.5, 0.5, 0.5, 0.5, 0.0],
    }
    assert set(figures) == set(expected)
    for key, value in expected.items():
        assert figures[key] == pytest.approx(value), key
    assert s == 0.3125 and bound == pytest.approx(8 / 9)
    assert figures["bound_holds"] is True


def test_a_decision_to_step_in_during_a_reaction_delay_is_not_a_miss():
    # delay 1: at step 0 the human decides to step in, the proposal runs, at step 1 it takes
    # over; at step 2 it decides not to step in on a violating proposal: a miss.
    delayed = record(
        t=[0, 1, 2, 3],
        episode_end=[0, 0, 0, 1],
        takeover=[0, 1, 0, 0],
        takeover_start=[0, 1, 0, 0],
        decision=[1, 0, 1, 1],
        step_in=[1, 0, 0, 1],
        agent_violation=[1, 1, 1, 0],
        violation=[1, 0, 1, 0],
    )
    figures = compliance_figures(delayed, gamma=0.5)
    assert figures["kappa_hat"] == 1 / 2  # decisions on violating proposals: 0 (in), 2 (missed)
    assert figures["false_alarm_hat"] == 1.0  # step 3: compliant, decided to step in
    assert figures["kappa_joint_hat"] == 2 / 4  # steps 0 and 2 were executed undesired
    # without `step_in`, a decision step's takeover is the decision
    plain = {name: flags for name, flags in delayed.items() if name != "step_in"}
    assert compliance_figures(plain, gamma=0.5)["kappa_hat"] == 1.0
    assert compliance_figures(plain, gamma=0.5)["false_alarm_hat"] == 0.0


def test_the_bound_can_fail_and_is_reported():
    # An agent alone (no human steps) whose violations bunch at the episode starts, where the
    # discount weighs them most: S = 1 per episode, but the bound is 0.25 / (1 - 0.5) = 0.5.
    bunched = record(
        t=[0, 1, 2, 3, 0, 1, 2, 3],
        episode_end=[0, 0, 0, 1, 0, 0, 0, 1],
        takeover=[0] * 8,
        takeover_start=[0] * 8,
        decision=[1] * 8,
        agent_violation=[1, 0, 0, 0, 1, 0, 0, 0],
        violation=[1, 0, 0, 0, 1, 0, 0, 0],
    )
    figures = compliance_figures(bunched, gamma=0.5)
    assert figures["violations_discounted"] == 1.0
    assert figures["kappa_joint_hat"] == 0.25
    assert figures["bound"] == 0.5
    assert figures["bound_holds"] is False
    # weighted by 0.5^t, the shares see the bunching: kappa-joint 2 / 3.75 of the weight, and
    # the bound 2 / 3.75 / 0.5 = 1.0667 holds (S = 1 over 2 episodes: 2 / 2)
    assert figures["kappa_joint_hat_discounted"] == pytest.approx(2 / 3.75)
    assert figures["bound_discounted"] == pytest.approx(2 / 3.75 / 0.5)
    assert figures["bound_discounted_holds"] is True
    # figures with nothing to count are None, not NaN
    assert figures["epsilon_hat"] is None
    assert figures["human_steps"] == 0 and figures["intervention_rate"] == 0.0
    assert figures["kappa_hat"] == 1.0 and figures["false_alarm_hat"] == 0.0


def test_no_completed_episode_gives_no_s_and_no_verdict():
    partial = {name: flags[7:] for name, flags in TINY.items()}  # episode C only
    figures = compliance_figures(partial, gamma=0.5)
    assert figures["episodes"] == 0
    assert figures["violations_discounted"] is None
    assert figures["bound_holds"] is None
    assert figures["epsilon_hat"] == 0.0  # step 7: the human's action is fine
    assert figures["bound"] == pytest.approx((1 / 2 + 0.0 * 1 / 2) / 0.5)


def test_no_steps_give_no_figures():
    empty = {name: np.array([], dtype=bool) for name in (*FLAGS, "episode_end")}
    empty["t"] = np.array([], dtype=int)
    figures = compliance_figures(empty)
    assert figures["steps"] == 0
    for key in (
        "intervention_rate",
        "epsilon_hat",
        "kappa_hat",
        "kappa_joint_hat",
        "false_alarm_hat",
        "violations_discounted",
        "bound",
        "bound_holds",
        "bound_discounted",
        "bound_discounted_holds",
        "intervention_rate_by_fifth",
    ):
        assert figures[key] is None, key
    # an empty log (a learner that never steps online) holds untyped empty lists
    assert ComplianceLog().figures() == figures


@pytest.mark.parametrize("seed", range(20))
def test_the_discounted_bound_holds_on_any_record(seed):
    """S <= bound_discounted is an identity of the accounting, whatever the flags: random
    records with episodes of random lengths, human control and violations anywhere."""
    rng = np.random.default_rng(seed)
    lengths = rng.integers(1, 40, size=rng.integers(1, 8))
    t = np.concatenate([np.arange(n) for n in lengths])
    ends = np.zeros(len(t), dtype=bool)
    ends[np.cumsum(lengths) - 1] = True
    ends[-1] = rng.random() < 0.5  # the last episode may be unfinished
    takeover = rng.random(len(t)) < rng.random()
    agent_violation = rng.random(len(t)) < rng.random()
    human_violation = rng.random(len(t)) < rng.random()
    rec = record(
        t=t,
        episode_end=ends,
        takeover=takeover,
        takeover_start=takeover,
        decision=np.ones(len(t)),
        agent_violation=agent_violation,
        violation=np.where(takeover, human_violation, agent_violation),
    )
    figures = compliance_figures(rec, gamma=float(rng.uniform(0.5, 0.999)))
    if figures["violations_discounted"] is not None:
        assert figures["bound_discounted_holds"] is True
        assert figures["violations_discounted"] <= figures["bound_discounted"] + 1e-9


def _log_of(rec) -> ComplianceLog:
    log = ComplianceLog()
    for i in range(len(rec["t"])):
        flags = {name: bool(rec[name][i]) for name in FLAGS if name != "step_in"}
        flags["step_in"] = bool(rec["takeover"][i] and rec["decision"][i])
        log.append(int(rec["t"][i]), bool(rec["episode_end"][i]), **flags)
    return log


def test_a_stretch_counts_only_the_episodes_it_holds_whole():
    log = _log_of(TINY)
    assert len(log) == 9
    assert log.figures(gamma=0.5) == compliance_figures(TINY, gamma=0.5)
    s_a, s_b = 0.5**2 + 0.5**3, 0.5**2
    assert log.figures(0, 4, gamma=0.5)["violations_discounted"] == s_a
    assert log.figures(0, 7, gamma=0.5)["violations_discounted"] == (s_a + s_b) / 2
    # from step 1, episode A started before the stretch: only B counts
    late = log.figures(1, gamma=0.5)
    assert late["violations_discounted"] == s_b
    assert late["episodes"] == 2  # `episodes` counts the episode ends in the stretch
    assert late["steps"] == 8
    # episode B alone, and a stretch inside A (no completed episode)
    assert log.figures(4, 7, gamma=0.5)["violations_discounted"] == s_b
    assert log.figures(1, 3, gamma=0.5)["violations_discounted"] is None
    # the other figures are those of the stretch's steps
    middle = log.figures(4, 7, gamma=0.5)
    assert middle["intervention_rate"] == 1 / 3
    assert middle["kappa_hat"] == 1.0
    assert middle["false_alarm_hat"] == 1 / 2
    assert middle["takeovers"] == 1


@pytest.mark.parametrize("gamma", [1.0, 1.5, -0.1])
def test_a_discount_outside_0_1_is_bad_input(gamma):
    with pytest.raises(BadInput, match="gamma"):
        compliance_figures(TINY, gamma=gamma)
