"""What a task's expert tells the simulated human in one state (`Advice`), and the callables
that give it."""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Expert = Callable[[np.ndarray], np.ndarray]
"""A scripted policy: observation in, an action inside the action box out."""


@dataclass(frozen=True)
class Advice:
    """What the expert would do in one state: its action (inside the action box) and, for an
    expert whose policy is a Gaussian, that Gaussian's std per action dimension and its mean
    before clipping to the box (None: the action)."""

    action: np.ndarray
    std: np.ndarray | None = None
    mean: np.ndarray | None = None

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """A draw from the expert's Gaussian, centred on its action, clipped to [-1, 1]."""
        if self.std is None:
            raise ValueError("a draw needs an expert with a Gaussian policy")
        noise = self.std * rng.standard_normal(self.action.shape)
        return np.clip(self.action + noise, -1.0, 1.0).astype(np.float32)


Advisor = Callable[[np.ndarray], Advice]
