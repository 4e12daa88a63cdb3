"""Learning checks (slow): the imitation learners learn reach-v3 from the simulated human.

Fixed seeds, the default (careful) simulated human, evaluation on the task's 10 fixed goals.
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


def test_hg_dagger_improves_on_its_bc_start():
    """Started from BC on 500 human steps, within 5,000 env steps it ends at least 0.2 above
    its start (the evaluation right after the warm start) or at 0.8."""
    budget = Budget(env_steps=5000, eval_every=500, eval_episodes=10)
    spec = {"algo": "hg_dagger", "initial_demo_steps": 500}
    _, result = train(TASKS.get(REACH), spec, {}, budget, seed=0)
    start = next(point for point in result.curve if point["env_steps"] == 500)
    final = result.curve[-1]
    assert final["env_steps"] == 5000
    assert final["success"] >= min(0.8, start["success"] + 0.2), result.curve


PVP_CASES = {
    "careful human, seed 0": (0, {}),
    "careful human, seed 1": (1, {}),
    "imperfect human, seed 1": (1, {"epsilon": 0.05, "kappa": 0.1}),
}


@pytest.mark.parametrize("case", PVP_CASES)
def test_pvp_learns_reach_while_the_human_steps_back(case):
    """PVP-TD3 with its reference defaults reaches a final success of at least 0.8 on reach-v3
    within 10,000 env steps, and the human's share of steps in the last fifth of training is at
    most half that of the first fifth. Training episodes end at their first success."""
    seed, human = PVP_CASES[case]
    budget = Budget(env_steps=10_000, eval_every=2_000, eval_episodes=10, end_on_success=True)
    _, result = train(TASKS.get(REACH), {"algo": "pvp"}, human, budget, seed)
    curve = result.curve
    assert [point["env_steps"] for point in curve] == [0, 2000, 4000, 6000, 8000, 10000]
    assert curve[-1]["success"] >= 0.8, curve
    first_fifth, last_fifth = curve[1]["intervention_rate"], curve[-1]["intervention_rate"]
    assert last_fifth <= first_fifth / 2, curve


@pytest.mark.parametrize("task", ["window-open-v3", "button-press-topdown-v3"])
def test_pvp_with_the_bc_term_learns_other_tasks_while_the_human_steps_back(task):
    """The suites' PVP backbone (the reference code's BC term on the human samples, bc_coef 20;
    the paper's form does not learn these tasks within this budget: docs/algorithms.md) with
    the default human: the human's share of steps in the last fifth of training is at most
    half that of the first fifth, and the final success is at least 0.8."""
    budget = Budget(env_steps=10_000, eval_every=2_000, eval_episodes=10, end_on_success=True)
    _, result = train(TASKS.get(task), {"algo": "pvp", "bc_coef": 20.0}, {}, budget, seed=0)
    curve = result.curve
    first_fifth, last_fifth = curve[1]["intervention_rate"], curve[-1]["intervention_rate"]
    assert last_fifth <= first_fifth / 2, curve
    assert curve[-1]["success"] >= 0.8, curve
