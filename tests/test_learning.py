"""Learning checks (slow): the learners learn from the simulated human.

Fixed seeds, the default (careful) simulated human, evaluation on the task's 10 fixed goals.
One run's final success on the 10 goals moves by 0.1 to 0.3 between hosts whose floats
differ (an Intel Xeon and an AMD EPYC take different MKL kernels: every PVP case below ended
at 0.8 or more on the first, at 0.6 to 0.8 on the second), as it does between seeds; so each
run is held to a floor and the runs together to a mean.
"""

import pytest

from benchsuite.registry import TASKS
from benchsuite.training import Budget, train

pytestmark = pytest.mark.slow

REACH = "reach-v3"


@pytest.mark.parametrize("seed", [0, 1])
def test_bc_from_2000_human_steps_solves_reach(seed):
    budget = Budget(env_steps=2000, eval_every=1000, eval_episodes=10)
    _, result = train(TASKS.get(REACH), {"algo": "bc", "demo_steps": 2000}, {}, budget, seed)
    assert result.compliance["human_steps"] == 2000
    assert result.curve[-1]["env_steps"] == 2000
    assert result.curve[-1]["success"] >= 0.8, result.curve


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
        assert curve[-1]["env_steps"] == 5000
        assert curve[-1]["success"] >= 0.5, curve
        assert curve[-1]["intervention_rate"] <= 0.1, curve
    assert sum(curve[-1]["success"] for curve in curves) / len(curves) >= 0.6, curves


PVP_CASES = {
    "careful human, seed 0": (0, {}),
    "careful human, seed 1": (1, {}),
    "imperfect human, seed 1": (1, {"epsilon": 0.05, "kappa": 0.1}),
}


@pytest.fixture(scope="module")
def pvp_curves() -> dict[str, list[dict]]:
    """PVP-TD3 with its reference defaults on reach-v3, 10,000 env steps, training episodes
    ending at their first success: the curve of each case."""
    budget = Budget(env_steps=10_000, eval_every=2_000, eval_episodes=10, end_on_success=True)
    return {
        case: train(TASKS.get(REACH), {"algo": "pvp"}, human, budget, seed)[1].curve
        for case, (seed, human) in PVP_CASES.items()
    }


@pytest.mark.parametrize("case", PVP_CASES)
def test_pvp_learns_reach_while_the_human_steps_back(case, pvp_curves):
    """A final success of at least 0.5, and the human's share of steps in the last fifth of
    training at most half that of the first fifth."""
    curve = pvp_curves[case]
    assert [point["env_steps"] for point in curve] == [0, 2000, 4000, 6000, 8000, 10000]
    assert curve[-1]["success"] >= 0.5, curve
    first_fifth, last_fifth = curve[1]["intervention_rate"], curve[-1]["intervention_rate"]
    assert last_fifth <= first_fifth / 2, curve


def test_pvp_learns_reach_over_its_cases(pvp_curves):
    """The mean final success over the cases is at least 0.6."""
    finals = [curve[-1]["success"] for curve in pvp_curves.values()]
    assert sum(finals) / len(finals) >= 0.6, finals


@pytest.mark.parametrize("task", ["window-open-v3", "button-press-topdown-v3"])
def test_pvp_with_the_bc_term_learns_other_tasks_while_the_human_steps_back(task):
    """The suites' PVP backbone (PVP4Real's BC term on the human samples, bc_coef 20;
    the paper's form does not learn these tasks within this budget: docs/algorithms.md) with
    the default human: the human's share of steps in the last fifth of training is at most
    half that of the first fifth, and the final success is at least 0.8."""
    budget = Budget(env_steps=10_000, eval_every=2_000, eval_episodes=10, end_on_success=True)
    _, result = train(TASKS.get(task), {"algo": "pvp", "bc_coef": 20.0}, {}, budget, seed=0)
    curve = result.curve
    first_fifth, last_fifth = curve[1]["intervention_rate"], curve[-1]["intervention_rate"]
    assert last_fifth <= first_fifth / 2, curve
    assert curve[-1]["success"] >= 0.8, curve
