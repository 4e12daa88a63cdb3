"""`benchsuite human inspect`: a human over a stand-in agent, and the compliance figures it gives.

Stand-in agents: `random` (uniform actions), `expert` (the task's expert), `noisy-expert`
(expert plus Gaussian noise of std `scale`, default 0.1), `slow-expert` (the expert's action
times `scale`, default 0.5: slower, same intention). A user calibrates a human with it. An
agent of one's own (a finished run's saved policy, `--agent-run`) shows how the human treats
a policy that learned.
"""

import numpy as np

from benchsuite.control import SharedControl
from benchsuite.evaluation import Policy
from benchsuite.humans import Human, make_human
from benchsuite.humans.simulated import SimulatedHuman
from benchsuite.tasks import Task

AGENTS = ("random", "expert", "noisy-expert", "slow-expert")
DEFAULT_SCALE = {"noisy-expert": 0.1, "slow-expert": 0.5}


def stand_in_agent(kind: str, task: Task, scale: float | None, seed: int) -> Policy:
    rng = np.random.default_rng(seed + 1)
    expert = task.make_expert()
    factor = DEFAULT_SCALE.get(kind, 1.0) if scale is None else scale
    if kind == "random":  # the expert's action only gives the action's shape
        return lambda obs: rng.uniform(-1.0, 1.0, size=expert(obs).shape).astype(np.float32)
    if kind == "expert":
        return expert
    if kind == "noisy-expert":

        def noisy(obs: np.ndarray) -> np.ndarray:
            action = expert(obs)
            return np.clip(action + rng.normal(0.0, factor, action.shape), -1, 1).astype(np.float32)

        return noisy
    if kind == "slow-expert":
        return lambda obs: (expert(obs) * factor).astype(np.float32)
    raise ValueError(f"unknown stand-in agent {kind!r}; choose from {', '.join(AGENTS)}")


def inspect_human(
    task: Task,
    human_spec: dict,
    agent: str = "random",
    agent_scale: float | None = None,
    steps: int = 2000,
    seed: int = 0,
    horizon: int | None = None,
    gamma: float = 0.99,
    policy: Policy | None = None,
) -> dict:
    """The human's figures over `steps` of the stand-in `agent`, or of `policy` (named
    `agent`) when given."""
    human = make_human(human_spec, task, seed)
    env = SharedControl(task.make_env(seed, horizon), human)
    policy = policy or stand_in_agent(agent, task, agent_scale, seed)
    obs, _ = env.reset(seed=seed)
    successes = []
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            successes.append(info["is_success"])
            obs, _ = env.reset()
    env.close()
    figures = env.log.figures(gamma=gamma)
    return {
        "task": task.name,
        "agent": agent,
        "agent_scale": DEFAULT_SCALE.get(agent) if agent_scale is None else agent_scale,
        "human": human.config.model_dump(),
        **figures,
        "success_rate": float(np.mean(successes)) if successes else None,
        **_mistakes(human),
    }


def _mistakes(human: Human) -> dict:
    """A simulated human's counts of its own mistakes (another human keeps none)."""
    if not isinstance(human, SimulatedHuman):
        return {}
    return {"mistakes": human.mistakes, "unrealised_mistakes": human.unrealised_mistakes}


CALIBRATION_AGENTS = {"random": None, "expert": None, "noisy-expert": 0.1, "slow-expert": 0.5}
SLOW_EXPERT_MAX = 0.10
RANDOM_MIN = 0.80


def calibrate(task: Task, human_spec: dict, steps: int = 1000, seed: int = 0) -> dict:
    """The human's intervention rate over each stand-in agent on `task`, and whether the rule
    judges intention rather than style: it steps in on under 10% of a slow expert's steps
    (same intention, half the speed) and on over 80% of a random agent's."""
    row: dict = {"task": task.name}
    for agent, scale in CALIBRATION_AGENTS.items():
        report = inspect_human(task, human_spec, agent, scale, steps, seed)
        row[agent] = report["intervention_rate"]
        row[f"{agent}_success"] = report["success_rate"]
    row["fit"] = row["slow-expert"] < SLOW_EXPERT_MAX and row["random"] > RANDOM_MIN
    return row
