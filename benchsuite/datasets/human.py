"""The recorded human (`{model: dataset, dataset: NAME}`): a dataset of human interventions,
shared by every run that names it, instead of a human collecting fresh data in each run.

On task T it reads the dataset `T/NAME` (see benchsuite.datasets.store). Training preloads the
dataset into the algorithm (PVP: its human rows into the human buffer, its agent rows into the
agent buffer; BC and HG-DAgger: the human rows as their training set) and the agent then
gathers its own data online:
- without further human help (the default): the dataset's human only judges the proposals
  with its intention rule, for the record (violations S), and never steps in;
- or, with `online: {epsilon: ..., kappa: ...}`, with a simulated human continuing in the loop.
Planning adds the dataset's content hash to the config (`content_hash`), so a run's hash
changes with its data; a hash written in a suite pins the dataset (a different one is an error).
"""

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from benchsuite.datasets.store import NAME_PATTERN, dataset_id, read_dataset, verified_hash
from benchsuite.errors import BadInput
from benchsuite.humans.base import Human
from benchsuite.humans.simulated import SimulatedHuman, SimulatedHumanConfig
from benchsuite.registry import HUMANS
from benchsuite.tasks import Task


class RecordedHumanConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    model: Literal["dataset"] = "dataset"
    dataset: str = Field(pattern=NAME_PATTERN, description="NAME-vN: the dataset TASK/NAME-vN")
    online: SimulatedHumanConfig | None = Field(
        None, description="a simulated human that continues in the loop; None: no online help"
    )
    content_hash: str | None = Field(
        None, pattern=r"^[0-9a-f]{64}$", description="the dataset's SHA-256 (set by planning)"
    )


@HUMANS.register
class RecordedHuman(Human[RecordedHumanConfig]):
    """A shared dataset of human interventions (Minari), optionally with a simulated human
    continuing online."""

    Config = RecordedHumanConfig

    def __init__(self, config: RecordedHumanConfig, task: Task, seed: int):
        self.config = config
        self.dataset = read_dataset(
            dataset_id(task.name, config.dataset), expected_hash=config.content_hash
        )
        self.online = SimulatedHuman(config.online, task, seed) if config.online else None
        # Without an online human the dataset's human judges the proposals, for the record.
        judge = SimulatedHumanConfig.model_validate(self.dataset.metadata["human"])
        self._judge = self.online or SimulatedHuman(judge, task, seed)

    @classmethod
    def resolve(cls, config: RecordedHumanConfig, task: str) -> RecordedHumanConfig:
        """The config with its dataset's content hash on `task` (the dataset is read and
        checked; a hash the config already pins must match)."""
        actual = verified_hash(dataset_id(task, config.dataset))
        if config.content_hash is not None and config.content_hash != actual:
            raise BadInput(
                f"dataset {dataset_id(task, config.dataset)} has content hash {actual[:12]}, "
                f"not the {config.content_hash[:12]} the suite pins"
            )
        online = config.online and SimulatedHuman.resolve(config.online, task)
        return config.model_copy(update={"content_hash": actual, "online": online})

    @classmethod
    def dataset_name(cls, spec: dict) -> str | None:
        return spec["dataset"]

    @classmethod
    def simulated_specs(cls, spec: dict) -> list[tuple[tuple[str, ...], dict]]:
        return [(("online",), spec["online"])] if spec.get("online") else []

    @property
    def acts_online(self) -> bool:
        return self.online is not None

    def reset(self) -> None:
        self._judge.reset()

    def violates(self, obs, action) -> bool:
        return self._judge.violates(obs, action)

    def step(self, obs, proposal):
        if self.online is None:
            raise RuntimeError("a recorded human without `online` never steps in")
        return self.online.step(obs, proposal)
