"""A replay buffer of the step record: both actions and the takeover flags per transition.

Writes go through numpy (cheap for one row), reads through torch views of the same memory.
"""

import numpy as np
import torch

FIELDS = {
    "obs": "obs",
    "next_obs": "obs",
    "proposal": "act",
    "executed_action": "act",
    "done": 1,
    "takeover": 1,
    "takeover_start": 1,
}


class ReplayBuffer:
    def __init__(self, capacity: int, obs_dim: int, act_dim: int):
        self.capacity = capacity
        self.size = 0
        self.pos = 0
        shapes = {"obs": (obs_dim,), "act": (act_dim,), 1: ()}
        self._arrays = {
            name: np.zeros((capacity, *shapes[kind]), dtype=np.float32)
            for name, kind in FIELDS.items()
        }
        self._tensors = {name: torch.from_numpy(array) for name, array in self._arrays.items()}

    def add(self, **row) -> None:
        for name, array in self._arrays.items():
            array[self.pos] = row[name]
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def extend(self, **columns: np.ndarray) -> None:
        """Adds many rows at once (a dataset), in order; the oldest go when it is full."""
        for row in range(len(columns["obs"])):
            self.add(**{name: column[row] for name, column in columns.items()})

    def sample(self, n: int, generator: torch.Generator) -> dict[str, torch.Tensor]:
        index = torch.randint(0, self.size, (n,), generator=generator)
        return {name: tensor[index] for name, tensor in self._tensors.items()}

    def __len__(self) -> int:
        return self.size
