"""A simulated human that consults an SB3 PPO file as its expert (PVP4Real's driver): the file
read as SB3 computes it, its density test and its drawn takeover action against a hand
computation, and bad files and settings as clear errors."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import flat, run_cli
from stable_baselines3 import PPO

from benchsuite.errors import BadInput
from benchsuite.humans.simulated import HUMAN_STREAM, SimulatedHuman, SimulatedHumanConfig
from benchsuite.registry import TASKS

REACH = TASKS.get("reach-v3")  # observes 39 values
METADRIVE = TASKS.get("metadrive-safe-v0")
needs_metadrive = pytest.mark.skipif(
    METADRIVE.unavailable() is not None, reason=f"{METADRIVE.unavailable()}"
)


class _Spaces(gym.Env):
    """Only the spaces SB3 needs to build a policy of `size` inputs and 2 or 4 actions."""

    def __init__(self, size: int, actions: int):
        self.observation_space = gym.spaces.Box(0.0, 1.0, (size,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (actions,), np.float32)

    def reset(self, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def _checkpoint(path, size: int, actions: int, **policy_kwargs) -> PPO:
    model = PPO(
        "MlpPolicy",
        _Spaces(size, actions),
        policy_kwargs={"net_arch": [16, 16], "log_std_init": -0.5, **policy_kwargs},
        seed=0,
        device="cpu",
    )
    with torch.no_grad():  # a mean far from 0, so that clipping and density both matter
        model.policy.action_net.bias.fill_(0.4)
    model.save(path)
    return model


def _sb3_gaussian(model: PPO, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(obs, dtype=torch.float32)[None])
    return dist.distribution.mean[0].numpy(), dist.distribution.stddev[0].numpy()


@pytest.fixture(scope="module")
def reach_checkpoint(tmp_path_factory):
    path = tmp_path_factory.mktemp("expert") / "reach.zip"
    return path, _checkpoint(path, 39, 4)


@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
def test_the_advice_is_the_policy_s_gaussian_as_sb3_computes_it(tmp_path, activation):
    path = tmp_path / "expert.zip"
    model = _checkpoint(path, 39, 4, activation_fn=activation)
    advisor = REACH.make_advisor(path)
    for obs in np.random.default_rng(0).random((5, 39)):
        mean, std = _sb3_gaussian(model, obs)
        advice = advisor(obs)
        np.testing.assert_allclose(advice.action, np.clip(mean, -1, 1), atol=1e-6)
        np.testing.assert_allclose(advice.std, std, rtol=1e-6)


@needs_metadrive
def test_a_259_input_expert_reads_metadrive_s_observation_without_the_nearest_vehicles(
    tmp_path,
):
    path = tmp_path / "driver.zip"
    model = _checkpoint(path, 259, 2)
    obs = np.random.default_rng(1).random(275).astype(np.float32)
    # MetaDrive's layout: 19 ego values, 4 vehicles x 4 values, 240 lidar beams
    mean, _ = _sb3_gaussian(model, np.concatenate([obs[:19], obs[35:]]))
    np.testing.assert_allclose(METADRIVE.make_advisor(path)(obs).action, mean, atol=1e-6)


@needs_metadrive
def test_a_259_input_expert_reads_the_lidar_task_s_observation_as_it_is(tmp_path):
    path = tmp_path / "driver.zip"
    model = _checkpoint(path, 259, 2)
    obs = np.random.default_rng(2).random(259).astype(np.float32)
    mean, _ = _sb3_gaussian(model, obs)
    lidar = TASKS.get("metadrive-safe-lidar-v0")
    np.testing.assert_allclose(lidar.make_advisor(path)(obs).action, mean, atol=1e-6)
    _checkpoint(tmp_path / "full.zip", 275, 2)
    with pytest.raises(BadInput, match=r"full.zip reads 275 observation values; .* gives 259$"):
        lidar.make_advisor(tmp_path / "full.zip")


def test_an_expert_of_another_observation_is_bad_input(tmp_path):
    path = tmp_path / "other.zip"
    _checkpoint(path, 12, 4)
    with pytest.raises(BadInput, match=r"other.zip reads 12 observation values; reach-v3"):
        REACH.make_advisor(path)


def test_a_file_that_is_not_a_ppo_checkpoint_is_bad_input(tmp_path):
    path = tmp_path / "notes.zip"
    path.write_text("not a zip")
    with pytest.raises(BadInput, match="not a Stable-Baselines3 PPO file"):
        REACH.make_advisor(path)


def _density(action, mean, std) -> float:
    """The product of the per-dimension normal densities, written out."""
    return math.prod(
        math.exp(-((a - m) ** 2) / (2 * s**2)) / math.sqrt(2 * math.pi * s**2)
        for a, m, s in zip(action, mean, std, strict=True)
    )


def test_the_density_driver_takes_over_exactly_below_the_threshold(reach_checkpoint):
    path, model = reach_checkpoint
    config = SimulatedHumanConfig(rule="density", expert={"checkpoint": str(path)})
    human = SimulatedHuman(config, REACH, seed=0)
    rng = np.random.default_rng(2)
    takeovers = []
    for _ in range(200):
        obs = rng.random(39)
        mean, std = _sb3_gaussian(model, obs)
        proposal = np.clip(mean + rng.normal(0.0, 1.5, 4) * std, -1, 1).astype(np.float32)
        expected = _density(proposal, np.clip(mean, -1, 1), std) < 0.05
        assert human.step(obs, proposal).takeover == expected
        takeovers.append(expected)
    assert 0.1 < np.mean(takeovers) < 0.9  # both sides of the threshold were tested


def test_a_std_floor_makes_a_sure_expert_s_driver_more_tolerant_as_written_out(tmp_path):
    path = tmp_path / "sure.zip"
    model = _checkpoint(path, 39, 4, log_std_init=-3.0)  # std 0.05
    floor = [0.3]
    config = SimulatedHumanConfig(rule="density", expert={"checkpoint": str(path)})
    strict = SimulatedHuman(config, REACH, seed=0)
    tolerant = SimulatedHuman(config.model_copy(update={"std_floor": floor}), REACH, seed=0)
    rng = np.random.default_rng(3)
    looser = 0
    for _ in range(200):
        obs = rng.random(39)
        mean, std = _sb3_gaussian(model, obs)
        proposal = np.clip(mean + rng.normal(0.0, 0.2, 4), -1, 1).astype(np.float32)
        floored = _density(proposal, np.clip(mean, -1, 1), np.maximum(std, floor)) < 0.05
        assert tolerant.violates(obs, proposal) == floored
        looser += strict.violates(obs, proposal) and not floored
    assert looser > 50


def test_a_std_floor_needs_a_gaussian_expert():
    with pytest.raises(BadInput, match="std_floor floors a Gaussian expert's std"):
        SimulatedHuman(SimulatedHumanConfig(std_floor=[0.1]), REACH, seed=0)


@pytest.mark.parametrize("std_floor", [None, [0.8]])
def test_the_drawn_takeover_action_comes_from_the_expert_s_gaussian_and_the_run_s_seed(
    reach_checkpoint, std_floor
):
    path, model = reach_checkpoint
    config = SimulatedHumanConfig(
        rule="density",
        expert={"checkpoint": str(path)},
        takeover_action="sample",
        std_floor=std_floor,
    )
    seed = 7
    human = SimulatedHuman(config, REACH, seed=seed)
    draws = np.random.default_rng([seed, HUMAN_STREAM])
    obs = np.full(39, 0.5)
    mean, std = _sb3_gaussian(model, obs)
    std = std if std_floor is None else np.maximum(std, std_floor)  # the floored Gaussian
    far = -np.sign(mean).astype(np.float32)  # a density far below 0.05
    for _ in range(3):
        draws.random()  # the decision to step in (kappa 0: it always does)
        draws.random()  # whether the issued action is a mistake (epsilon 0: it never is)
        expected = np.clip(np.clip(mean, -1, 1) + std * draws.standard_normal(4), -1, 1)
        step = human.step(obs, far)
        assert step.takeover
        np.testing.assert_allclose(step.action, expected, atol=1e-6)


def test_the_mean_stays_the_default_takeover_action(reach_checkpoint):
    path, model = reach_checkpoint
    human = SimulatedHuman(
        SimulatedHumanConfig(rule="density", expert={"checkpoint": str(path)}), REACH, seed=0
    )
    obs = np.full(39, 0.5)
    mean, _ = _sb3_gaussian(model, obs)
    step = human.step(obs, -np.sign(mean).astype(np.float32))
    np.testing.assert_allclose(step.action, np.clip(mean, -1, 1), atol=1e-6)


@pytest.fixture(scope="module")
def braking_checkpoint(tmp_path_factory):
    """An expert whose mean leaves the box (about 1.8 on every dimension), as PVP4Real's
    driver's throttle does at rest."""
    path = tmp_path_factory.mktemp("expert") / "beyond.zip"
    model = _checkpoint(path, 39, 4)
    with torch.no_grad():
        model.policy.action_net.bias.fill_(1.8)
    model.save(path)
    return path, model


def test_a_raw_mean_driver_judges_and_draws_as_pvp4real_s_fake_human_and_issues_in_the_box(
    braking_checkpoint,
):
    """gaussian_mean 'raw': the density at the raw mean (PVP4Real's FakeHumanEnv), a draw
    centred on it; what the human issues is clipped to the box."""
    path, model = braking_checkpoint
    config = SimulatedHumanConfig(rule="density", expert={"checkpoint": str(path)})
    seed = 5
    clipped = SimulatedHuman(config, REACH, seed=seed)
    raw = SimulatedHuman(config.model_copy(update={"gaussian_mean": "raw"}), REACH, seed=seed)
    rng = np.random.default_rng(4)
    raw_only = 0
    for _ in range(100):
        obs = rng.random(39)
        mean, std = _sb3_gaussian(model, obs)
        assert (mean > 1.0).any()
        proposal = np.clip(mean + rng.normal(0.0, 0.5, 4) * std, -1, 1).astype(np.float32)
        assert raw.violates(obs, proposal) == (_density(proposal, mean, std) < 0.05)
        on_clipped = _density(proposal, np.clip(mean, -1, 1), std) < 0.05
        assert clipped.violates(obs, proposal) == on_clipped
        raw_only += raw.violates(obs, proposal) and not on_clipped
    assert raw_only > 20  # the proposals at the box's edge: fine to one, not to the other
    obs = np.full(39, 0.5)
    mean, std = _sb3_gaussian(model, obs)
    far = -np.ones(4, np.float32)
    np.testing.assert_allclose(raw.step(obs, far).action, np.clip(mean, -1, 1), atol=1e-6)
    drawing = SimulatedHuman(
        config.model_copy(update={"gaussian_mean": "raw", "takeover_action": "sample"}),
        REACH,
        seed=seed,
    )
    draws = np.random.default_rng([seed, HUMAN_STREAM])
    draws.random(), draws.random()  # to step in, and whether it errs
    expected = np.clip(mean + std * draws.standard_normal(4), -1, 1)
    np.testing.assert_allclose(drawing.step(obs, far).action, expected, atol=1e-6)


def test_a_raw_mean_needs_a_gaussian_expert_and_the_default_keeps_run_ids():
    with pytest.raises(BadInput, match="gaussian_mean 'raw' centres a Gaussian expert"):
        SimulatedHuman(SimulatedHumanConfig(gaussian_mean="raw"), REACH, seed=0)
    assert "gaussian_mean" not in SimulatedHumanConfig().model_dump()
    assert SimulatedHumanConfig(gaussian_mean="raw").model_dump()["gaussian_mean"] == "raw"


def test_a_drawn_takeover_action_needs_a_gaussian_expert():
    with pytest.raises(BadInput, match="reach-v3's own expert is scripted"):
        SimulatedHuman(SimulatedHumanConfig(takeover_action="sample"), REACH, seed=0)
    with pytest.raises(BadInput, match="rule 'density' cannot judge the actions of reach-v3"):
        SimulatedHuman(SimulatedHumanConfig(rule="density"), REACH, seed=0)


def test_planning_pins_the_file_s_content_hash(reach_checkpoint, tmp_path):
    path, _ = reach_checkpoint
    config = SimulatedHumanConfig(rule="density", expert={"checkpoint": str(path)})
    resolved = SimulatedHuman.resolve(config, "reach-v3")
    assert len(resolved.expert.content_hash) == 64
    other = tmp_path / "other.zip"
    _checkpoint(other, 39, 4, net_arch=[8])
    moved = resolved.model_copy(
        update={"expert": resolved.expert.model_copy(update={"checkpoint": str(other)})}
    )
    with pytest.raises(BadInput, match=r"has content hash .* not the .* the suite pins"):
        SimulatedHuman.resolve(moved, "reach-v3")


def test_a_missing_expert_file_is_a_located_error_of_the_suite(tmp_path):
    path = tmp_path / "suite.yaml"
    path.write_text(
        "name: missing\nseeds: 1\nbudget: {env_steps: 10, eval_every: 5, eval_episodes: 1}\n"
        "tasks: [reach-v3]\nhumans:\n"
        "  driver: {model: simulated, rule: density, expert: {checkpoint: nowhere.zip}}\n"
        "algorithms:\n  bc: {algo: bc}\n"
    )
    done = run_cli("validate", str(path))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "humans.driver: expert checkpoint nowhere.zip: not a Stable-Baselines3 PPO file" in (
        flat(done.stderr)
    )


def test_experts_measures_a_checkpoint_acting_with_draws_and_its_std(reach_checkpoint):
    path, model = reach_checkpoint
    done = run_cli(
        "experts", "--tasks", "reach-v3", "--episodes", "2", "--checkpoint", str(path),
        "--action", "sample", "--horizon", "20", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    (report,) = json.loads(done.stdout)
    assert report["expert"] == str(path) and report["action"] == "sample"
    assert report["mean_steps"] == 20 and 0.0 <= report["success_rate"] <= 1.0
    _, std = _sb3_gaussian(model, np.zeros(39))  # state-independent: every quantile is it
    np.testing.assert_allclose(np.array(report["std_quantiles"]), np.repeat(std[:, None], 3, 1))
    scripted = run_cli("experts", "--tasks", "reach-v3", "--episodes", "1", "--action", "sample")
    assert scripted.returncode == 2 and "Traceback" not in scripted.stderr
    assert "reach-v3's own expert is scripted" in flat(scripted.stderr)
