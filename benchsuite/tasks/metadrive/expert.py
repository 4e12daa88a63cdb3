"""MetaDrive's PPO expert, read from the weights the package ships
(metadrive/examples/ppo_expert/expert_weights.npz), as a Gaussian policy on the task's
observation.

The network: 275 lidar-state values, two tanh layers of 256, then the mean and log-std of a
diagonal Gaussian over (steering, throttle). It was trained on an older observation layout:
MetaDrive's own wrapper flips two navigation values (`1 - x` at indices 10 and 15) before the
forward pass, and so does this one. Its actions match MetaDrive's `expert(vehicle)` to within
1e-5 (tests/test_metadrive.py) without needing the running simulator, so the simulated human
can judge any stored state.
"""

import functools
import importlib.util
from pathlib import Path

import numpy as np

from benchsuite.tasks.advice import Advice

WEIGHTS = ("examples", "ppo_expert", "expert_weights.npz")
LAYERS = ("fc_1", "fc_2", "fc_out")
FLIPPED = [10, 15]  # navigation values the expert saw as 1 - x


def weights_path() -> Path:
    spec = importlib.util.find_spec("metadrive")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("metadrive is not installed")
    return Path(next(iter(spec.submodule_search_locations))).joinpath(*WEIGHTS)


@functools.cache
def _layers() -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    with np.load(weights_path()) as stored:
        return tuple(
            (stored[f"default_policy/{name}/kernel"], stored[f"default_policy/{name}/bias"])
            for name in LAYERS
        )


def advise(obs: np.ndarray) -> Advice:
    """The expert in state `obs`: its Gaussian's mean clipped to [-1, 1], its std and mean."""
    x = np.array(obs, dtype=np.float32)
    x[FLIPPED] = 1.0 - x[FLIPPED]
    (w1, b1), (w2, b2), (w_out, b_out) = _layers()
    x = np.tanh(np.tanh(x @ w1 + b1) @ w2 + b2) @ w_out + b_out
    mean, log_std = np.split(x.astype(np.float64), 2)
    action = np.clip(mean, -1.0, 1.0).astype(np.float32)
    return Advice(action, std=np.exp(log_std), mean=mean)
