"""RemotePerson: the `Human` whose decisions are a real person's, read from the page.

Each step SharedControl asks it for the step: the person takes over while holding the takeover
key (or gamepad button), and their action is the one their keys or sticks give; releasing
hands control back. The person is free to choose at every step (`decision`), and holding the
key is choosing to be in control (`step_in`), as for a simulated human that decides afresh at
each step. Their intention rule C judges the agent's proposals and their own actions for the
record: the task's default rule (Meta-World's `direction`) against the task's expert, as a
simulated human's does, so `benchsuite human judge` reads a person's dataset like any other.
"""

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from benchsuite.errors import BadInput
from benchsuite.humans.base import Human, HumanStep
from benchsuite.humans.rules import make_rule
from benchsuite.humans.simulated import check_threshold, task_rule
from benchsuite.tasks import Task
from benchsuite.teleop.bridge import Bridge

DEVICES = ("keyboard", "gamepad")
PERSON_NAME = r"^[A-Za-z0-9][-_A-Za-z0-9]*$"


class RemotePersonConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    model: Literal["person"] = "person"
    name: str = Field(pattern=PERSON_NAME, description="who the person is (words and dashes)")
    device: Literal["keyboard", "gamepad"] = Field("keyboard", description="what they steer with")
    rate_hz: float = Field(10.0, gt=0.0, le=100.0, description="env steps per second")
    rule: Literal["direction", "gap_linf", "gap_l2"] | None = Field(
        None, description="the intention rule C judging the steps; None: the task's"
    )
    threshold: float | None = Field(None, description="the rule's threshold; None: its default")
    started: str = Field("", description="when the session started (UTC), tells sessions apart")


class RemotePerson(Human[RemotePersonConfig]):
    """Not registered for suites: it needs a page, given as the `bridge`."""

    Config = RemotePersonConfig

    def __init__(self, config: RemotePersonConfig, task: Task, seed: int, bridge: Bridge):
        rule = task_rule(config.rule, task)
        if rule not in task.rules:
            raise BadInput(f"rule {rule!r} cannot judge the actions of {task.name}")
        try:
            check_threshold(rule, config.threshold)
        except ValueError as error:
            raise BadInput(str(error)) from None
        self.config = config.model_copy(update={"rule": rule})
        self.rule = make_rule(rule, config.threshold)
        self.advisor = task.make_advisor()
        self.bridge = bridge
        self.last_agent_violation = False

    def reset(self) -> None:
        """Nothing carries over but the keys the person holds."""

    def violates(self, obs: np.ndarray, action: np.ndarray) -> bool:
        return self.rule.violates(np.asarray(action), self.advisor(obs))

    def step(self, obs: np.ndarray, proposal: np.ndarray | None) -> HumanStep:
        """The person's latest command; `proposal` None (a demonstration step): the person
        is in control whether or not they hold the key."""
        command = self.bridge.command()
        advice = self.advisor(obs)
        agent_violation = proposal is not None and self.rule.violates(proposal, advice)
        self.last_agent_violation = agent_violation
        if not (command.takeover or proposal is None):
            return HumanStep(False, True, False, None, agent_violation, False)
        action = np.asarray(command.action, dtype=np.float32)
        deciding = proposal is not None
        violation = self.rule.violates(action, advice)
        return HumanStep(True, deciding, deciding, action, agent_violation, violation)
