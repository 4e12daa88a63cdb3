"""A dataset recipe: how a suite's `datasets:` entry collects a dataset on each of its tasks."""

from pydantic import BaseModel, ConfigDict, Field

from benchsuite.humans.simulated import SimulatedHumanConfig


class DatasetRecipe(BaseModel):
    """`datasets: {NAME-vN: {algorithm, human, env_steps, seed}}` in a suite."""

    model_config = ConfigDict(extra="forbid")

    algorithm: dict = Field(
        default_factory=lambda: {"algo": "pvp"}, description="the collecting algorithm"
    )
    human: SimulatedHumanConfig = Field(
        default_factory=SimulatedHumanConfig, description="the simulated human in the loop"
    )
    env_steps: int | None = Field(None, gt=0, description="None: the suite's budget.env_steps")
    seed: int = Field(0, description="seed of the collection run")
