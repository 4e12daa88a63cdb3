"""SharedControl: the Gymnasium wrapper that puts a human in the loop (eq. 3 of the source paper).

The wrapped learner's action is the agent's proposal; the human judges it and, when it steps in,
its own action is executed instead. Any Gymnasium learner (stock SB3 included) trains inside it.
Every step's `info` carries the step record:

    takeover        the human is in control this step (I_t = 1)
    takeover_start  first step of a takeover
    decision        the human was free to choose this step (not held by a takeover or a delay)
    step_in         a decision step at which the human chose to step in (its takeover starts
                    now, or `delay` steps later: with a delay, takeover is still False here)
    proposal        the agent's proposal (clipped to the action box)
    executed_action what was executed
    agent_violation C(s, proposal)
    violation       C(s, executed action)
    human_error     the human issued an undesired action (in control and violation)
    missed          the proposal was undesired and the human did not step in

The same flags go to `self.log` (a ComplianceLog) for the compliance figures of any stretch,
and the time the human takes to decide (its expert and its rule) to `self.human_s`.
"""

import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from benchsuite.humans.base import HumanStep
from benchsuite.metrics import ComplianceLog


@dataclass(frozen=True)
class Transition:
    """One env step of a training run as the algorithm sees it: the step record of
    SharedControl is in `info`."""

    obs: np.ndarray
    next_obs: np.ndarray  # the true next observation, also at an episode's end
    reward: float
    terminated: bool
    truncated: bool
    info: dict


class SharedControl(gym.Wrapper):
    """`max_human_steps`: once the human has controlled that many steps it leaves: it no longer
    steps in (its rule still judges the proposals for the record, with `decision` False)."""

    def __init__(self, env: gym.Env, human, max_human_steps: int | None = None):
        super().__init__(env)
        self.human = human
        self.max_human_steps = max_human_steps
        self.human_steps = 0
        self.human_s = 0.0
        self.log = ComplianceLog()
        space = env.action_space
        if not isinstance(space, gym.spaces.Box):
            raise TypeError(f"shared control needs a Box action space, not {space}")
        self._low, self._high = space.low, space.high
        self._obs: np.ndarray | None = None
        self._t = 0
        self._was_takeover = False

    @property
    def human_steps_left(self) -> int | None:
        """None: no cap."""
        if self.max_human_steps is None:
            return None
        return max(0, self.max_human_steps - self.human_steps)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.human.reset()
        self._obs, self._t, self._was_takeover = obs, 0, False
        return obs, info

    def step(self, action):
        """`action` None: the human in full control (a demonstration; no proposal to judge,
        the record's `proposal` is then the executed action)."""
        proposal = None
        if action is not None:
            proposal = np.clip(np.asarray(action, dtype=self._low.dtype), self._low, self._high)
        start = time.perf_counter()
        if self.human_steps_left == 0:
            if proposal is None:
                raise RuntimeError("the human's budget of steps is spent: it cannot demonstrate")
            violation = self.human.violates(self._obs, proposal)
            decided = HumanStep(False, False, False, None, violation, False)
        else:
            decided = self.human.step(self._obs, proposal)
        self.human_s += time.perf_counter() - start
        takeover = decided.takeover
        self.human_steps += takeover
        executed = decided.action if takeover else proposal
        obs, reward, terminated, truncated, info = self.env.step(executed)
        record = {
            "takeover": takeover,
            "takeover_start": takeover and not self._was_takeover,
            "decision": decided.decision,
            "step_in": decided.step_in,
            "agent_violation": decided.agent_violation,
            "violation": decided.action_violation if takeover else decided.agent_violation,
        }
        self.log.append(self._t, terminated or truncated, **record)
        info.update(
            record,
            proposal=np.asarray(executed if proposal is None else proposal, self._low.dtype),
            executed_action=np.asarray(executed, dtype=self._low.dtype),
            human_error=takeover and decided.action_violation,
            missed=not takeover and decided.agent_violation,
        )
        self._obs, self._t, self._was_takeover = obs, self._t + 1, takeover
        return obs, reward, terminated, truncated, info
