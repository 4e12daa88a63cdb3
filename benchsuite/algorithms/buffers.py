"""A replay buffer of the step record: both actions and the takeover flags per transition.

Writes go through numpy (cheap for one row), reads through torch views of the same memory.
With `next_row`, a row's next observation is the observation of the row written after it,
as in SB3's `optimize_memory_usage` buffer that both PVP sources use: where the buffer's rows
are not consecutive in time (the end of each human or agent segment), that is not the true s'.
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
    def __init__(self, capacity: int, obs_dim: int, act_dim: int, next_row: bool = False):
        self.capacity = capacity
        self.next_row = next_row
        self.size = 0
        self.pos = 0
        shapes = {"obs": (obs_dim,), "act": (act_dim,), 1: ()}
        self._arrays = {
            name: np.zeros((capacity, *shapes[kind]), dtype=np.float32)
            for name, kind in FIELDS.items()
        }
        self._tensors = {name: torch.from_numpy(array) for name, array in self._arrays.items()}

    def add(self, **row) -> None:
        if self.next_row and self.size:
            self._arrays["next_obs"][self.pos - 1] = row["obs"]  # pos - 1 wraps to the last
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
