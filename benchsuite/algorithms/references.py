"""Reference points that see no human: the scripted expert alone (an upper bound) and stock
SB3 TD3 on the task's reward (the traditional RL baseline)."""

from pathlib import Path

import gymnasium as gym
import numpy as np
from pydantic import Field
from stable_baselines3 import TD3
from stable_baselines3.common.noise import NormalActionNoise

from benchsuite.algorithms.base import CPU, Algorithm, AlgorithmConfig, TrainingSession
from benchsuite.registry import ALGORITHMS
from benchsuite.tasks.base import Expert


class ExpertConfig(AlgorithmConfig):
    algo: str = "expert"


@ALGORITHMS.register
class ExpertReference(Algorithm):
    """The task's scripted expert alone, no learning: the upper bound of imitation."""

    Config = ExpertConfig
    uses_human = False

    def __init__(self, config, observation_space, action_space, seed, device=CPU):
        super().__init__(config, observation_space, action_space, seed, device)
        self.expert: Expert | None = None  # bound to the session's task

    def bind(self, task) -> None:
        self.expert = task.make_expert()

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.expert is None:
            raise RuntimeError("bind(task) gives the expert its task before it acts")
        return self.expert(obs)

    def learn(self, session: TrainingSession) -> None:
        while session.running:  # the expert's own episodes make the curve's x-axis comparable
            session.step(self.act(session.obs))


class TD3Config(AlgorithmConfig):
    algo: str = "td3"
    hidden: list[int] = Field(default_factory=lambda: [256, 256], description="MLP widths")
    learning_rate: float = Field(1e-3, gt=0.0, description="Adam's step size")
    batch_size: int = Field(128, ge=2, description="rows per update")
    gamma: float = Field(0.99, ge=0.0, lt=1.0, description="discount of the TD target")
    tau: float = Field(0.005, gt=0.0, le=1.0, description="Polyak factor of the targets")
    buffer_size: int = Field(50_000, ge=1, description="replay buffer capacity")
    learning_starts: int = Field(100, ge=0, description="uniform random actions before")
    action_noise: float = Field(0.1, ge=0.0, description="std of the Gaussian exploration noise")


class _Spaces(gym.Env):
    """An env with the task's spaces only: SB3 builds its model from one before training."""

    def __init__(self, observation_space, action_space):
        self.observation_space, self.action_space = observation_space, action_space


class SessionEnv(gym.Env):
    """The session as a Gymnasium env, for learners that drive their own loop (stock SB3):
    their steps are the session's, so the budget, evaluation and logs stay the session's."""

    def __init__(self, session):
        self.session = session
        self.observation_space = session.env.observation_space
        self.action_space = session.env.action_space

    def reset(self, *, seed=None, options=None):
        return self.session.obs, {}

    def step(self, action):
        t = self.session.step(action)
        return t.next_obs, t.reward, t.terminated, t.truncated, t.info


@ALGORITHMS.register
class TD3Reference(Algorithm):
    """Stock SB3 TD3 on the task's reward, no human: the traditional RL baseline."""

    Config = TD3Config
    uses_human = False

    def __init__(self, config: TD3Config, observation_space, action_space, seed: int, device=CPU):
        super().__init__(config, observation_space, action_space, seed, device)
        cfg = config
        act_dim = action_space.shape[0]
        self.model = TD3(
            "MlpPolicy",
            _Spaces(observation_space, action_space),
            learning_rate=cfg.learning_rate,
            buffer_size=cfg.buffer_size,
            learning_starts=cfg.learning_starts,
            batch_size=cfg.batch_size,
            tau=cfg.tau,
            gamma=cfg.gamma,
            action_noise=NormalActionNoise(np.zeros(act_dim), cfg.action_noise * np.ones(act_dim)),
            policy_kwargs={"net_arch": list(cfg.hidden)},
            seed=seed,
            device=device,
        )

    def act(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(obs, deterministic=True)
        return action

    def learn(self, session: TrainingSession) -> None:
        self.model.set_env(SessionEnv(session))
        sb3_train = self.model.train  # SB3 calls it for its gradient steps: timed as updates

        def timed_train(*args, **kwargs):
            with session.timing("updates"):
                return sb3_train(*args, **kwargs)

        self.model.train = timed_train  # type: ignore[method-assign]  # for this learn only
        try:
            self.model.learn(session.budget.env_steps)
        finally:
            del self.model.train  # the model's own method again (it is saved and reused)

    def save(self, path: Path) -> Path:
        file = Path(path).with_suffix(".zip")
        self.model.save(file)
        return file

    def load(self, path: Path) -> None:
        self.model = TD3.load(Path(path).with_suffix(".zip"), device=self.device)
