"""Learning checks (slow): the learners learn from the simulated human.

Fixed seeds, the default (careful) simulated human unless stated, evaluation on the task's 10
fixed goals.
One run's final success on the 10 goals moves by 0.1 to 0.3 between hosts whose floats
differ (an Intel Xeon and an AMD EPYC take different MKL kernels: every PVP case below ended
at 0.8 or more on the first, at 0.6 to 0.8 on the second), as it does between seeds; so each
run is held to a floor and the runs together to a mean.
"""

import pytest

from benchsuite.budget import Budget
from benchsuite.registry import TASKS
from benchsuite.training import train

pytestmark = pytest.mark.slow

REACH = "reach-v3"


@pytest.mark.parametrize("seed", [0, 1])
def test_bc_from_2000_human_steps_solves_reach(seed):
    budget = Budget(env_steps=2000, eval_every=1000, eval_episodes=10)
    _, result = train(TASKS.get(REACH), {"algo": "bc", "demo_steps": 2000}, {}, budget, seed)
    assert result.compliance["human_steps"] == 2000
    assert result.curve[-1].env_steps == 2000
    assert result.curve[-1].success >= 0.8, result.curve


def test_hg_dagger_solves_reach_and_the_human_stops_stepping_in():
    """Started from BC on 500 human steps, within 5,000 env steps: each of two seeds ends at a
    final success of at least 0.5 and their mean at least 0.6, and the human stepped in on at
    most a tenth of the steps since the evaluation before. (It need not end above its BC start:
    once the human stops stepping in, the data stop growing; seed 0 went from 0.8 to 0.6 on the
    AMD host.)"""
    budget = Budget(env_steps=5000, eval_every=500, eval_episodes=10)
    spec = {"algo": "hg_dagger", "initial_demo_steps": 500}
    curves = [train(TASKS.get(REACH), spec, {}, budget, seed)[1].curve for seed in (0, 1)]
    for curve in curves:
        assert curve[-1].env_steps == 5000
        assert curve[-1].success >= 0.5, curve
        assert curve[-1].intervention_rate <= 0.1, curve
    assert sum(curve[-1].success for curve in curves) / len(curves) >= 0.6, curves


IMPERFECT = {"epsilon": 0.05, "kappa": 0.1}


@pytest.fixture(scope="module")
def default_pvp_curves() -> dict[int, list[dict]]:
    """`{algo: pvp}` as a README reader writes it, which is the PVP every shipped suite runs
    (PVP4Real's form, BC weight 20), with the default budget (10,000 env steps, training
    episodes ending at their first success) and the bench's imperfect human, on reach-v3: the
    curve of each seed."""
    return {
        seed: train(
            TASKS.get(REACH),
            {"algo": "pvp"},
            IMPERFECT,
            Budget(env_steps=10_000, eval_every=2_000),
            seed,
        )[1].curve
        for seed in (0, 1)
    }


@pytest.mark.parametrize("seed", [0, 1])
def test_the_default_pvp_learns_reach_while_the_human_steps_back(seed, default_pvp_curves):
    """A best success of at least 0.8, a final one of at least 0.5, and the human's share of
    steps in the last fifth of training at most half that of the first fifth."""
    curve = default_pvp_curves[seed]
    assert [point.env_steps for point in curve] == [0, 2000, 4000, 6000, 8000, 10000]
    assert max(point.success for point in curve) >= 0.8, curve
    assert curve[-1].success >= 0.5, curve
    first_fifth, last_fifth = curve[1].intervention_rate, curve[-1].intervention_rate
    assert last_fifth <= first_fifth / 2, curve


def test_the_default_pvp_learns_reach_over_its_seeds(default_pvp_curves):
    """The mean final success over the seeds is at least 0.6."""
    finals = [curve[-1].success for curve in default_pvp_curves.values()]
    assert sum(finals) / len(finals) >= 0.6, finals
