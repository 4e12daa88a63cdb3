"""`--device`: the torch learners on the CPU or a GPU, by one code path.

The learners run here on every device torch sees: on the CPU always, on CUDA too where a GPU
is present (never in CI).
"""

import numpy as np
import pytest
import torch
from conftest import flat, run_cli

from benchsuite.algorithms import make_algorithm
from benchsuite.budget import Budget
from benchsuite.devices import resolve_device
from benchsuite.errors import BadInput
from benchsuite.training import train

HAS_CUDA = torch.cuda.is_available()
DEVICES = ["cpu", *(["cuda"] if HAS_CUDA else [])]
HUMAN = {"epsilon": 0.05, "kappa": 0.1}
BUDGET = Budget(env_steps=300, eval_every=150, eval_episodes=1, horizon=50)
LEARNERS = {
    "pvp": {"algo": "pvp", "form": "pvp4real", "learning_starts": 50, "batch_size": 16},
    "pvp_loss": {
        "algo": "pvp_reweight",
        "apply": "loss",
        "ratio": {"mode": "adaptive", "rule": "proxy_gap", "min": 1.0, "max": 3.0},
        "learning_starts": 50,
        "batch_size": 16,
    },
    "bc": {"algo": "bc", "demo_steps": 150, "updates_per_fit": 20},
    "sirius": {"algo": "sirius", "refit_every": 100, "updates_per_fit": 20},
    "td3": {"algo": "td3", "learning_starts": 50, "batch_size": 16},
}


def test_auto_is_cuda_where_torch_sees_a_gpu_else_the_cpu():
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device("auto") == torch.device("cuda" if HAS_CUDA else "cpu")


def test_an_unknown_device_names_the_allowed_ones():
    with pytest.raises(BadInput, match="unknown device 'tpu' \\(allowed: cpu, cuda, auto\\)"):
        resolve_device("tpu")


@pytest.mark.skipif(HAS_CUDA, reason="this machine has a GPU")
def test_cuda_without_a_gpu_is_bad_input_before_any_run(reach, tmp_path):
    with pytest.raises(BadInput, match="torch sees no CUDA device here"):
        resolve_device("cuda")
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntasks: [reach-v3]\nalgorithms: {bc: {algo: bc}}\n")
    done = run_cli("run", str(suite), "--results", str(tmp_path), "--device", "cuda")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--device cuda: torch sees no CUDA device here" in flat(done.stderr)
    assert not (tmp_path / "s").exists()


def test_ray_runs_on_cpus_only(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntasks: [reach-v3]\nalgorithms: {bc: {algo: bc}}\n")
    done = run_cli(
        "run", str(suite), "--results", str(tmp_path), "--executor", "ray", "--device", "cuda"
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "the Ray executor gives each run one CPU and no GPU" in flat(done.stderr)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("learner", sorted(LEARNERS))
def test_a_learner_trains_saves_and_loads_on_the_device(reach, tmp_path, learner, device):
    task, spaces = reach
    spec = LEARNERS[learner]
    model, result = train(task, spec, HUMAN, BUDGET, 0, device=torch.device(device))
    assert result.env_steps > 0 and result.time_s["updates"] > 0
    file = model.save(tmp_path / "model")
    fresh = make_algorithm(spec, *spaces, seed=1, device=torch.device(device))
    fresh.load(file)
    obs = np.random.default_rng(0).uniform(-1.0, 1.0, spaces[0].shape).astype(np.float32)
    action = model.act(obs)
    assert isinstance(action, np.ndarray) and action.dtype == np.float32
    np.testing.assert_array_equal(fresh.act(obs), action)
    if device == "cpu":  # the CPU is the default
        _, default = train(task, spec, HUMAN, BUDGET, 0)
        assert _untimed([p.row() for p in default.curve]) == _untimed(
            [p.row() for p in result.curve]
        )
        assert _untimed(default.train_log) == _untimed(result.train_log)


def _untimed(rows: list[dict]) -> list[dict]:
    return [{key: value for key, value in row.items() if key != "train_s"} for row in rows]


@pytest.mark.skipif(not HAS_CUDA, reason="no GPU here")
def test_pvp_updates_alike_on_the_gpu_and_saves_a_policy_the_cpu_loads(reach, tmp_path):
    _, spaces = reach
    spec = {"algo": "pvp", "form": "pvp4real", "bc_coef": 20, "batch_size": 16}
    algos = {d: make_algorithm(spec, *spaces, seed=0, device=torch.device(d)) for d in DEVICES}
    rng = np.random.default_rng(0)
    obs_dim, act_dim = spaces[0].shape[0], spaces[1].shape[0]
    for row in range(80):
        human = row % 2 == 0
        values = {
            "obs": rng.normal(size=obs_dim),
            "next_obs": rng.normal(size=obs_dim),
            "proposal": rng.uniform(-1.0, 1.0, act_dim),
            "executed_action": rng.uniform(-1.0, 1.0, act_dim),
            "done": 0.0,
            "takeover": float(human),
            "takeover_start": float(human and row % 6 == 0),
        }
        for algo in algos.values():
            (algo.human_buffer if human else algo.agent_buffer).add(**values)
    for _ in range(6):
        for algo in algos.values():
            assert algo.update(0.5)
    cpu, cuda = algos["cpu"], algos["cuda"]
    assert torch.equal(cpu.generator.get_state(), cuda.generator.get_state())  # the same draws
    for on_cpu, on_cuda in zip(cpu._online, cuda._online, strict=True):
        torch.testing.assert_close(on_cuda.cpu(), on_cpu, rtol=1e-4, atol=1e-5)
    file = cuda.save(tmp_path / "model")
    cpu.load(file)
    obs = rng.normal(size=obs_dim).astype(np.float32)
    np.testing.assert_allclose(cpu.act(obs), cuda.act(obs), rtol=1e-4, atol=1e-5)
