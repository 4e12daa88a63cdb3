"""MetaDrive's safe driving task (`metadrive-safe-v0`), the source paper's own environment, with
the PVP reference's settings; installed by the `metadrive` extra
(`pip install 'benchsuite[metadrive]'`, metadrive-simulator 0.4.3).

- SafeMetaDriveEnv with lidar state observations (240 beams and the 4 nearest vehicles: the
  observation MetaDrive's PPO expert reads, 275 values), actions (steering, throttle) in
  [-1, 1]^2, traffic density 0.06, an episode ends out of route, horizon 1500;
- training scenarios: the 50 from MetaDrive seed 100 (each training episode draws one);
  evaluation: held-out scenarios from seed 1000 (`eval_goals(n)`: seeds 1000 .. 1000 + n - 1);
- success: `arrive_dest`; the safety figure: MetaDrive's `cost` (1 per step crashed into a
  vehicle or object, or out of the road), reported beside the human-intention violations;
- the expert: MetaDrive's PPO expert (expert.py), a Gaussian policy, or an SB3 PPO file the
  human names (tasks/checkpoint.py; 275 observation values, or 259 without the nearest
  vehicles, PVP4Real's); the simulated human's default rule is `density`, PVP4Real's trigger
  (the expert's density at the agent's action below 0.05).

`metadrive-safe-lidar-v0` is the same task observed as PVP4Real's env observes it: MetaDrive's
default lidar, without the nearest vehicles (259 values). MetaDrive's expert cannot read that,
so its human names an expert checkpoint that does.

The task registers without MetaDrive installed; using it without the extra is bad input.
"""

import importlib.metadata
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from packaging.specifiers import SpecifierSet
from packaging.version import Version

from benchsuite.errors import BadInput
from benchsuite.registry import TASKS
from benchsuite.tasks.base import Advisor, Expert, Task

PACKAGE = "metadrive-simulator"
SUPPORTED = SpecifierSet(">=0.4.3,<0.5")  # the offline start (simulator.py) relies on 0.4's engine
TRAINING_SCENARIOS = range(100, 150)
EVAL_START = 1000
MAX_EVAL_SCENARIOS = 1000
INSTALL_HINT = "pip install 'benchsuite[metadrive]'"


class MetaDriveTask(Task):
    family = "metadrive"
    default_horizon = 1500
    rules = ("density", "gap_linf", "gap_l2")
    default_rule = "density"
    has_cost = True
    gaussian_expert = True

    def __init__(self, name: str, traffic_density: float, nearest_vehicles: int = 4):
        self.name = name
        self.lidar = {"num_lasers": 240, "distance": 50, "num_others": nearest_vehicles}
        # One MetaDrive config covers the training and the evaluation scenarios; which one an
        # episode plays is the env's choice (env.py). MetaDrive builds each map when first used.
        self.config = {
            "start_seed": TRAINING_SCENARIOS.start,
            "num_scenarios": EVAL_START + MAX_EVAL_SCENARIOS - TRAINING_SCENARIOS.start,
            "traffic_density": traffic_density,
            "out_of_route_done": True,
            "vehicle_config": {"lidar": self.lidar},
        }

    def unavailable(self) -> str | None:
        try:
            installed = importlib.metadata.version(PACKAGE)
        except importlib.metadata.PackageNotFoundError:
            if sys.version_info >= (3, 12):
                return f"task {self.name} needs MetaDrive 0.4, which needs Python < 3.12"
            return f"task {self.name} needs MetaDrive, which is not installed: {INSTALL_HINT}"
        if Version(installed) not in SUPPORTED:
            return f"task {self.name} needs {PACKAGE}{SUPPORTED}, found {installed}"
        return None

    def make_env(self, seed: int, horizon: int | None = None):
        self._require()
        from benchsuite.tasks.metadrive.env import MetaDriveEnv

        return MetaDriveEnv(
            self.config, TRAINING_SCENARIOS, horizon or self.default_horizon, seed=seed
        )

    def eval_goals(self, n: int) -> list[int]:
        if n > MAX_EVAL_SCENARIOS:
            raise BadInput(f"{self.name} has {MAX_EVAL_SCENARIOS} evaluation scenarios, not {n}")
        return list(range(EVAL_START, EVAL_START + n))

    def make_advisor(self, checkpoint: Path | None = None) -> Advisor:
        self._require()
        if checkpoint is not None:
            return super().make_advisor(checkpoint)
        self.require_own_expert()
        from benchsuite.tasks.metadrive.expert import advise

        return advise

    def observation_view(self, size: int, checkpoint: Path) -> Callable[[np.ndarray], np.ndarray]:
        """The task's own values as they are; of the 275 with the nearest vehicles, the 259
        without them for an expert trained so (MetaDrive's default lidar, PVP4Real's env)."""
        from benchsuite.tasks.metadrive.env import OBSERVATION_SIZE, WITHOUT_VEHICLES

        observed = self.observation_size()
        if size == observed:
            return lambda obs: obs
        if observed == OBSERVATION_SIZE and size == len(WITHOUT_VEHICLES):
            return lambda obs: np.asarray(obs)[WITHOUT_VEHICLES]
        also = " or 259 without the nearest vehicles" if observed == OBSERVATION_SIZE else ""
        raise BadInput(
            f"expert checkpoint {checkpoint} reads {size} observation values; {self.name} "
            f"gives {observed}{also}"
        )

    def observation_size(self) -> int:
        from benchsuite.tasks.metadrive.env import observation_size

        return observation_size(self.lidar)

    def require_own_expert(self) -> None:
        from benchsuite.tasks.metadrive.env import OBSERVATION_SIZE

        if self.observation_size() != OBSERVATION_SIZE:
            raise BadInput(
                f"{self.name} observes {self.observation_size()} values; MetaDrive's expert "
                f"reads {OBSERVATION_SIZE}: give the human an expert that reads "
                f"{self.observation_size()} (expert: {{checkpoint: PATH}})"
            )

    def make_expert(self) -> Expert:
        advisor = self.make_advisor()
        return lambda obs: advisor(obs).action

    def describe(self) -> str:
        reason = self.unavailable()
        return (
            f"{self.family} safe driving, traffic {self.config['traffic_density']}, "
            f"{self.observation_size()} observed values, horizon {self.default_horizon}"
            + (f" ({reason})" if reason else "")
        )

    def _require(self) -> None:
        reason = self.unavailable()
        if reason is not None:
            raise BadInput(reason)


TASKS.add(MetaDriveTask("metadrive-safe-v0", traffic_density=0.06))
TASKS.add(MetaDriveTask("metadrive-safe-lidar-v0", traffic_density=0.06, nearest_vehicles=0))
