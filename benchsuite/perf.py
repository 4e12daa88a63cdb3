"""`make perf`: training speed of PVP-TD3 against stock SB3 TD3, measured in one invocation.

PVP-TD3 trains inside SharedControl with the default simulated human (its human share is
reported); SB3's TD3 trains on the bare env with no callbacks. Both: [256, 256] networks,
batch 128, one gradient step per env step, one torch thread, the same task and seed. Each
measures `steps` env steps after `warmup` steps, evaluation excluded, in alternating rounds
(A B A B) so that drifts of the machine hit both alike.
"""

import time

import numpy as np
import torch
from stable_baselines3 import TD3

from benchsuite.algorithms.pvp import PVP, PVPConfig
from benchsuite.humans import make_human
from benchsuite.tasks import Task
from benchsuite.training import Budget, Session


def pvp_steps_per_s(task: Task, warmup: int, steps: int, seed: int) -> tuple[float, float]:
    """(env steps per second, human share of the measured steps)."""
    env = task.make_env(seed)
    algo = PVP(PVPConfig(), env.observation_space, env.action_space, seed)
    budget = Budget(env_steps=warmup + steps, eval_every=warmup, eval_episodes=1)
    session = Session(task, make_human({}, task, seed), budget, seed, algo)
    algo.learn(session)
    curve = {point["env_steps"]: point for point in session.result().curve}
    start, end = curve[warmup], curve[warmup + steps]
    seconds = end["train_s"] - start["train_s"]
    return steps / seconds, (end["human_steps"] - start["human_steps"]) / steps


def sb3_td3_steps_per_s(task: Task, warmup: int, steps: int, seed: int) -> float:
    model = TD3(
        "MlpPolicy",
        task.make_env(seed),
        learning_rate=1e-4,
        buffer_size=50_000,
        learning_starts=100,
        batch_size=128,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        seed=seed,
        device="cpu",
    )
    model.learn(warmup)
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def compare(
    task: Task,
    warmup: int = 1000,
    steps: int = 3000,
    rounds: int = 2,
    seed: int = 0,
    progress=print,
) -> dict:
    torch.set_num_threads(1)
    pvp, sb3, shares = [], [], []
    for round_ in range(1, rounds + 1):
        rate, share = pvp_steps_per_s(task, warmup, steps, seed)
        pvp.append(rate)
        shares.append(share)
        progress(f"round {round_}: pvp {rate:.1f} env-steps/s (human share {share:.2f})")
        sb3.append(sb3_td3_steps_per_s(task, warmup, steps, seed))
        progress(f"round {round_}: sb3 td3 {sb3[-1]:.1f} env-steps/s")
    return {
        "task": task.name,
        "warmup_steps": warmup,
        "measured_steps": steps,
        "rounds": rounds,
        "torch_threads": torch.get_num_threads(),
        "pvp_steps_per_s": float(np.mean(pvp)),
        "sb3_td3_steps_per_s": float(np.mean(sb3)),
        "ratio": float(np.mean(pvp) / np.mean(sb3)),
        "pvp_rounds": pvp,
        "sb3_td3_rounds": sb3,
        "pvp_human_share": float(np.mean(shares)),
    }
