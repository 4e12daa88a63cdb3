"""An expert read from a Stable-Baselines3 PPO file (`model.save(...)`'s zip): the Gaussian
policy of its actor, as a simulated human consults it (`expert: {checkpoint: PATH}`).

Read without SB3's `PPO.load`, which unpickles the saved spaces and classes: a file saved by a
fork of SB3 (PVP4Real's) names classes that are not installed here. What is read: `policy.pth`
(the actor's layers `mlp_extractor.policy_net.*`, `action_net`, the state-independent
`log_std`) and, from `data`, the activation (`policy_kwargs.activation_fn`, by the name SB3
writes beside its pickle; Tanh, SB3's default, when absent) and `use_sde`. Nothing in the file
is unpickled or executed.
"""

import functools
import hashlib
import io
import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from benchsuite.errors import BadInput
from benchsuite.tasks.advice import Advice

ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "Tanh": np.tanh,
    "ReLU": lambda x: np.maximum(x, 0.0),
}
HIDDEN = ("mlp_extractor.shared_net.", "mlp_extractor.policy_net.")  # in the order applied


@dataclass(frozen=True)
class GaussianPolicy:
    """A diagonal Gaussian over actions: mean = MLP(obs), std = exp(log_std) in every state."""

    layers: tuple[tuple[np.ndarray, np.ndarray], ...]  # (weight [out, in], bias), hidden then out
    activation: str
    std: np.ndarray

    @property
    def inputs(self) -> int:
        return self.layers[0][0].shape[1]

    def advise(self, obs: np.ndarray) -> Advice:
        """The policy in state `obs`: its mean clipped to [-1, 1], its std and its mean."""
        x = np.asarray(obs, dtype=np.float64)
        act = ACTIVATIONS[self.activation]
        *hidden, (w_out, b_out) = self.layers
        for weight, bias in hidden:
            x = act(x @ weight.T + bias)
        mean = x @ w_out.T + b_out
        return Advice(np.clip(mean, -1.0, 1.0).astype(np.float32), std=self.std, mean=mean)


def file_hash(path: Path) -> str:
    """The SHA-256 of a checkpoint file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@functools.cache
def read_policy(path: Path) -> GaussianPolicy:
    """The actor of the SB3 PPO file at `path`; a file that is not one is bad input."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
            state = torch.load(
                io.BytesIO(archive.read("policy.pth")), map_location="cpu", weights_only=True
            )
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as error:
        raise BadInput(
            f"expert checkpoint {path}: not a Stable-Baselines3 PPO file ({error})"
        ) from None
    if data.get("use_sde"):
        raise BadInput(f"expert checkpoint {path}: gSDE policies are not supported")
    if "log_std" not in state or "action_net.weight" not in state:
        raise BadInput(f"expert checkpoint {path}: no Gaussian actor (log_std, action_net)")
    layers = (*_hidden_layers(state), _layer(state, "action_net"))
    return GaussianPolicy(layers, _activation(path, data), np.exp(_array(state["log_std"])))


def _hidden_layers(state: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    """The linear layers of the actor's MLP, in order (`...policy_net.0`, `.2`, ...: SB3
    numbers them with the activations between)."""
    layers = []
    for prefix in HIDDEN:
        names = {key.removeprefix(prefix).split(".")[0] for key in state if key.startswith(prefix)}
        layers += [_layer(state, f"{prefix}{index}") for index in sorted(map(int, names))]
    return layers


def _layer(state: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    return _array(state[f"{name}.weight"]), _array(state[f"{name}.bias"])


def _array(tensor: torch.Tensor) -> np.ndarray:
    return tensor.detach().to(torch.float64).numpy()


def _activation(path: Path, data: dict) -> str:
    """The name of the activation class in the saved policy_kwargs (Tanh when absent): SB3
    writes each kwarg's repr beside the pickle, "<class 'torch.nn.modules.activation.ReLU'>"."""
    saved = data.get("policy_kwargs", {}).get("activation_fn")
    if saved is None:
        return "Tanh"
    name = str(saved).rstrip("'>").rsplit(".", 1)[-1]
    if name not in ACTIVATIONS:
        raise BadInput(
            f"expert checkpoint {path}: activation {saved} is not one of {', '.join(ACTIVATIONS)}"
        )
    return name
