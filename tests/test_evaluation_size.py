"""The final evaluation's size: the variance split of a paired difference between seeds and
goals, the number of goals of the least CPU per precision, and `benchsuite
evaluation-size` on a folder's saved policies."""

import json

import numpy as np
import pytest
from conftest import flat, run_cli, run_suite

from benchsuite.verdicts.evaluation_size import (
    VarianceSplit,
    best_episodes,
    cpu_per_precision,
    pooled,
    variance_split,
)
from benchsuite.verdicts.power import seeds_at_spread, seeds_for_power


def crossed(seeds: int, goals: int, seed_sd: float, goal_sd: float, noise_sd: float, rng):
    """D[s, g] = seed_s + goal_g + interaction_sg, each normal with its own sd."""
    return (
        rng.normal(0.0, seed_sd, (seeds, 1))
        + rng.normal(0.0, goal_sd, (1, goals))
        + rng.normal(0.0, noise_sd, (seeds, goals))
    )


def test_the_split_recovers_the_components_of_a_crossed_layout():
    split = variance_split(crossed(400, 300, 0.2, 0.3, 0.5, np.random.default_rng(0)))
    assert split.seed == pytest.approx(0.04, rel=0.15)
    assert split.goal == pytest.approx(0.09, rel=0.2)
    assert split.interaction == pytest.approx(0.25, rel=0.02)
    assert (split.seeds, split.episodes) == (400, 300)


def test_the_spread_is_that_of_the_seeds_means_over_their_first_goals():
    differences = crossed(4000, 40, 0.15, 0.3, 0.5, np.random.default_rng(1))
    split = variance_split(differences)
    for goals in (5, 10, 40):
        seen = differences[:, :goals].mean(axis=1).std(ddof=1)
        assert split.spread(goals) == pytest.approx(seen, rel=0.05)


def test_drawn_goals_add_the_goals_own_variance():
    split = VarianceSplit(seed=0.01, goal=0.04, interaction=0.2, seeds=5, episodes=50)
    assert split.spread(10, drawn=True) ** 2 == pytest.approx(0.01 + 0.24 / 10)
    assert split.spread(10) ** 2 == pytest.approx(0.01 + 0.2 / 10)


def test_raw_estimates_pool_without_bias_and_the_spread_floors_at_zero():
    rng = np.random.default_rng(2)
    splits = [variance_split(rng.choice([-1.0, 0.0, 1.0], size=(3, 50))) for _ in range(400)]
    assert min(split.seed for split in splits) < 0.0  # no seed effect: estimates either side
    assert abs(pooled(splits).seed) < 0.002
    assert VarianceSplit(-0.02, 0.0, 0.5, 3, 50).spread(50) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="two seeds and two episodes"):
        variance_split(np.zeros((1, 10)))


@pytest.mark.parametrize(
    ("seed", "interaction", "run_s", "episode_s"),
    [(0.01, 0.25, 200.0, 0.5), (0.04, 0.2, 100.0, 1.0), (0.001, 0.5, 1000.0, 1.0)],
)
def test_the_best_number_of_goals_has_the_least_cpu_per_precision(
    seed, interaction, run_s, episode_s
):
    split = VarianceSplit(seed=seed, goal=0.0, interaction=interaction, seeds=5, episodes=100)
    best = best_episodes(split, run_s, episode_s, most=100)
    costs = {m: cpu_per_precision(split, m, run_s, episode_s) for m in range(1, 101)}
    assert costs[best] == min(costs.values())


def test_no_seed_variance_plays_as_many_goals_as_measured():
    split = VarianceSplit(seed=0.0, goal=0.0, interaction=0.3, seeds=3, episodes=50)
    assert best_episodes(split, 100.0, 1.0, most=50) == 50


def test_pooled_is_the_mean_over_tasks():
    splits = [VarianceSplit(0.01, 0.02, 0.3, 5, 50), VarianceSplit(0.03, 0.0, 0.1, 4, 40)]
    assert pooled(splits) == VarianceSplit(0.02, 0.01, 0.2, 4, 40)


def test_seeds_at_a_spread_are_those_of_differences_that_spread_so():
    differences = np.random.default_rng(3).normal(0.05, 0.2, size=(10, 3))
    sigma = float(np.sqrt(differences.var(axis=0, ddof=1).mean()))
    assert seeds_for_power(differences, 0.05, 0.8, 0.1) == seeds_at_spread(sigma, 0.1, 3, 0.05, 0.8)


SUITE = """\
name: sizes
seeds: 2
budget: {env_steps: 400, eval_every: 400, eval_episodes: 3, horizon: 60}
tasks: [reach-v3]
humans:
  careful: {model: simulated}
algorithms:
  bc: {algo: bc, demo_steps: 60, updates_per_fit: 20}
  bc_more: {algo: bc, demo_steps: 400, updates_per_fit: 300}
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return run_suite(tmp_path_factory.mktemp("sizes"), SUITE)


def test_the_command_splits_the_pairs_differences_from_the_policies_it_plays(folder):
    done = run_cli("evaluation-size", str(folder), "--episodes", "6", "--json")
    assert done.returncode == 0, done.stderr
    (row,) = json.loads(done.stdout)
    assert (row["pair"], row["human"], row["seeds"], row["episodes"]) == (
        "bc vs bc_more",
        "careful",
        2,
        6,
    )
    assert row["final_episodes"] == 3 and row["replayed"] == "4/4" and row["skipped_pairs"] == 0
    outcomes = {}
    for run in sorted(folder.glob("*/evaluate-6.json")):
        record = json.loads(run.read_text())
        outcomes[run.parent.name.split(".")[1], run.parent.name.split(".")[3][:2]] = [
            float(episode["success"]) for episode in record["per_episode"]
        ]
    assert len(outcomes) == 4
    differences = np.array(
        [np.subtract(outcomes["bc", s], outcomes["bc_more", s]) for s in ("s0", "s1")]
    )
    split = variance_split(differences)
    assert differences.any()  # the policies differ on some goals
    assert row["interaction_sd"] == pytest.approx(np.sqrt(split.interaction))
    assert row["spread_today"] == pytest.approx(split.spread(3))
    assert row["spread_best"] == pytest.approx(split.spread(row["best_episodes"]))
    again = run_cli("evaluation-size", str(folder), "--episodes", "6", "--json")
    assert json.loads(again.stdout) == [row]  # read back from evaluate-6.json
    fewer = run_cli("evaluation-size", str(folder), "--episodes", "4", "--json")
    (short,) = json.loads(fewer.stdout)
    assert not list(folder.glob("*/evaluate-4.json"))  # the first 4 goals of the 6 played
    assert short["episodes"] == 4 and short["replayed"] == "4/4"
    assert short["spread_today"] == pytest.approx(variance_split(differences[:, :4]).spread(3))


def test_a_label_without_a_human_pairs_with_the_others_human(tmp_path):
    from benchsuite.report.evaluation_size import _pair_runs

    keys = {("pvp", "careful", "reach-v3", 0): "a", ("pvp", "careful", "reach-v3", 1): "b"}
    keys |= {("td3", None, "reach-v3", 0): "c", ("td3", None, "reach-v3", 1): "d"}
    assert _pair_runs(keys, ("pvp", "td3"), "careful") == {
        "reach-v3": {0: ("a", "c"), 1: ("b", "d")}
    }
    assert _pair_runs(keys, ("td3", "pvp"), "careful") == {
        "reach-v3": {0: ("c", "a"), 1: ("d", "b")}
    }


def test_an_unknown_label_is_bad_input(folder):
    done = run_cli("evaluation-size", str(folder), "--pair", "bc:pvp")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "no finished runs of pvp (labels here: bc, bc_more)" in flat(done.stderr)
    done = run_cli("evaluation-size", str(folder), "--pair", "bc")
    assert done.returncode == 2 and "give two algorithm labels as A:B" in flat(done.stderr)
    done = run_cli("evaluation-size", str(folder), "--power", "1.5")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--power: must be a number between 0 and 1, got 1.5" in flat(done.stderr)
