"""Small torch networks shared by the algorithms: an MLP policy and TD3's twin critic.

The twin critic keeps both Q networks in one set of stacked weights and evaluates them with
batched matrix products, one kernel per layer for both critics: on one CPU core at batch 128
the cost of a TD3 update is dominated by per-operation overhead, not by arithmetic.
"""

import itertools
import math

import numpy as np
import torch
from torch import nn


def act_with(policy: nn.Module, obs: np.ndarray, device: torch.device) -> np.ndarray:
    """A deterministic policy network's action for one observation, as a numpy array."""
    with torch.no_grad():
        row = torch.as_tensor(obs, dtype=torch.float32, device=device).unsqueeze(0)
        return policy(row)[0].cpu().numpy()


def mlp_policy(obs_dim: int, act_dim: int, hidden: list[int]) -> nn.Sequential:
    """obs -> action in [-1, 1] (tanh output)."""
    layers: list[nn.Module] = []
    size = obs_dim
    for width in hidden:
        layers += [nn.Linear(size, width), nn.ReLU()]
        size = width
    layers += [nn.Linear(size, act_dim), nn.Tanh()]
    return nn.Sequential(*layers)


class TwinCritic(nn.Module):
    """Q_1(s, a) and Q_2(s, a) of TD3, stacked: forward returns a (2, batch) tensor."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int], n_critics: int = 2):
        super().__init__()
        sizes = [obs_dim + act_dim, *hidden, 1]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in itertools.pairwise(sizes):
            bound = 1.0 / math.sqrt(fan_in)  # the initialisation of nn.Linear
            self.weights.append(
                nn.Parameter(torch.empty(n_critics, fan_in, fan_out).uniform_(-bound, bound))
            )
            self.biases.append(
                nn.Parameter(torch.empty(n_critics, 1, fan_out).uniform_(-bound, bound))
            )

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        x = torch.cat([obs, action], dim=-1).expand(len(self.weights[0]), -1, -1)
        return self._layers(x, self.weights, self.biases)

    def q1(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q_1 alone with the critic's weights held fixed: gradients reach only `action`
        (the actor's loss must not train the critic)."""
        x = torch.cat([obs, action], dim=-1).unsqueeze(0)
        weights = [w[:1].detach() for w in self.weights]
        biases = [b[:1].detach() for b in self.biases]
        return self._layers(x, weights, biases)[0]

    @staticmethod
    def _layers(x: torch.Tensor, weights, biases) -> torch.Tensor:
        last = len(weights) - 1
        for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = torch.relu(x)
        return x.squeeze(-1)
