"""`make perf`: training speed of PVP-TD3 against stock SB3 TD3, measured in one invocation,
and where PVP's time goes.

PVP-TD3 trains inside SharedControl with the default simulated human (its intervention rate is
reported); SB3's TD3 trains on the bare env with no callbacks. Both: [256, 256] networks,
batch 128, one gradient step per env step, one torch thread, the same task and seed. Each
measures `steps` env steps after `warmup` steps, evaluation excluded, in alternating rounds
(A B A B) so that drifts of the machine hit both alike. Each round's pair gives a ratio; the
report gives the ratio of the means with the rounds' smallest and largest ratio and a 95%
interval (Student t on the rounds' log ratios), and flags rounds that disagree by over 10%.

The breakdown: PVP's measured steps split by the session's timers (updates, env, human, the
rest), and one update's cost split into its matrix products and the rest. The matrix products
of a few updates are recorded (shapes and strides of every mm / addmm / bmm / baddbmm, forward
and backward) and timed where they run. They are then run again alone: their time is the GEMM
share of an update, their counted FLOPs over that time the machine's matmul rate on these
shapes, measured in the same run. Run once more with contiguous operands of the same sizes,
they give a plain sgemm's rate on the update's shapes, against which the update's own rate is
read (`gemm_share_of_plain`). The limit is the env-steps/s that an update of GEMMs alone
would allow with the measured env and human costs: 1 / (GEMM per update + env + human per
step). Then the trained PVP's update is timed in float32 and with `precision: bfloat16`,
alternating.

Last, what seeds trained in lockstep (one process, their networks stacked) could buy at most:
an update of the same networks at batch 2 costs what does not grow with the batch (dispatch,
Adam and the Polyak step over every weight). Were that floor paid once for ten seeds, and
nothing else gained, a step would cost `step - 0.9 floor`: `lockstep_ceiling` is the ratio.
It overstates the gain, as stacking leaves the elementwise work over the weights as it is.
"""

import copy
import time

import numpy as np
import torch
from scipy import stats
from stable_baselines3 import TD3
from torch.utils._python_dispatch import TorchDispatchMode

from benchsuite.algorithms.pvp import PVP, PVPConfig
from benchsuite.budget import Budget
from benchsuite.errors import BadInput
from benchsuite.humans import make_human
from benchsuite.records import CurvePoint
from benchsuite.tasks import Task
from benchsuite.training import Session

aten = torch.ops.aten
GEMMS = {
    aten.mm.default: (0, 1),
    aten.addmm.default: (1, 2),
    aten.bmm.default: (0, 1),
    aten.baddbmm.default: (1, 2),
}
"""The matrix-product ops and the positions of their two matrix operands."""


class GemmRecorder(TorchDispatchMode):
    """Records every matrix product run under it: (op, args as (shape, stride) or value), and
    the seconds the products took there (`seconds`)."""

    def __init__(self):
        super().__init__()
        self.calls: list[tuple] = []
        self.seconds = 0.0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        if func not in GEMMS:
            return func(*args, **(kwargs or {}))
        self.calls.append((func, _layouts(args), dict(kwargs or {})))
        start = time.perf_counter()
        out = func(*args, **(kwargs or {}))
        self.seconds += time.perf_counter() - start
        return out


def _layouts(args) -> tuple:
    return tuple((tuple(a.shape), a.stride()) if isinstance(a, torch.Tensor) else a for a in args)


def gemm_flops(func, layouts) -> int:
    first, second = (layouts[i][0] for i in GEMMS[func])
    batch = first[0] if len(first) == 3 else 1
    return 2 * batch * first[-2] * first[-1] * second[-1]


def replay_seconds(calls: list[tuple], repeats: int = 20) -> float:
    """Seconds that running the recorded products once takes, alone (the best of 5 timings of
    `repeats` passes)."""
    generator = torch.Generator().manual_seed(0)
    prepared = [
        (func, [_operand(a, generator) for a in layouts], kwargs) for func, layouts, kwargs in calls
    ]
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            for func, args, kwargs in prepared:
                func(*args, **kwargs)
        best = min(best, (time.perf_counter() - start) / repeats)
    return best


def contiguous(calls: list[tuple]) -> list[tuple]:
    """The same products with contiguous matrix operands of the same sizes (a bias is left as
    recorded)."""
    plain = []
    for func, layouts, kwargs in calls:
        layouts = list(layouts)
        for i in GEMMS[func]:
            shape = layouts[i][0]
            layouts[i] = (shape, torch.empty(shape).stride())
        plain.append((func, tuple(layouts), kwargs))
    return plain


def _operand(layout, generator):
    """A recorded operand: random values laid out as recorded (an expanded operand has stride
    0) for a tensor's (shape, stride), anything else as it was."""
    if not isinstance(layout, tuple):
        return layout
    shape, stride = layout
    size = 1 + sum((n - 1) * s for n, s in zip(shape, stride, strict=True))
    return torch.randn(size, generator=generator).as_strided(shape, stride)


def update_gemms(algo: PVP, updates: int) -> dict:
    """The matrix products of `updates` more updates of a trained PVP, per update: seconds
    alone, FLOPs, and the rates in the update, alone and with contiguous operands."""
    recorder = GemmRecorder()
    with recorder:
        for _ in range(updates):
            algo.update(1.0)
    repeats = max(1, 80 // updates)
    seconds = replay_seconds(recorder.calls, repeats) / updates
    plain_seconds = replay_seconds(contiguous(recorder.calls), repeats) / updates
    flops = sum(gemm_flops(func, layouts) for func, layouts, _ in recorder.calls) / updates
    return {
        "gemm_ms": 1e3 * seconds,
        "gemm_mflop": flops / 1e6,
        "gemm_gflops": flops / seconds / 1e9,
        "gemm_in_update_gflops": flops / recorder.seconds * updates / 1e9,
        "gemm_plain_gflops": flops / plain_seconds / 1e9,
    }


def precision_ms(algo: PVP, updates: int = 20, rounds: int = 3) -> dict:
    """A trained PVP's update time (ms) in float32 and with `precision: bfloat16`, the two
    alternating in `rounds` of `updates` updates each (they go on training it)."""
    seconds: dict[str, float] = {"float32": 0.0, "bfloat16": 0.0}
    for _ in range(rounds):
        for precision in seconds:
            algo.low_precision = precision == "bfloat16"
            start = time.perf_counter()
            for _ in range(updates):
                algo.update(1.0)
            seconds[precision] += time.perf_counter() - start
    algo.low_precision = algo.config.precision == "bfloat16"
    per_update = {key: 1e3 * value / (rounds * updates) for key, value in seconds.items()}
    return {f"update_{key}_ms": value for key, value in per_update.items()}


def floor_ms(algo: PVP, updates: int = 100) -> float:
    """A trained PVP's update at batch 2 (ms), its cost all but what grows with the batch. The
    copy shares the learner's networks, buffers, optimisers and generator, so these updates go
    on training it: measure it last."""
    small = copy.copy(algo)
    small.config = algo.config.model_copy(update={"batch_size": 2})
    for _ in range(10):
        small.update(1.0)
    start = time.perf_counter()
    for _ in range(updates):
        small.update(1.0)
    return 1e3 * (time.perf_counter() - start) / updates


LOCKSTEP_SEEDS = 10
"""Seeds that would share an update's fixed cost in `lockstep_ceiling`."""


def pvp_window(task: Task, warmup: int, steps: int, seed: int) -> dict:
    """PVP's measured steps: env-steps/s, the intervention rate, the cost per step of each
    part (ms), and the GEMM split of an update."""
    env = task.make_env(seed)
    algo = PVP(PVPConfig(), env.observation_space, env.action_space, seed)
    env.close()
    budget = Budget(env_steps=warmup + steps, eval_every=warmup, eval_episodes=1)
    marks: dict[int, tuple] = {}

    def mark(point: CurvePoint) -> None:  # the timers at the window's two ends
        marks[point.env_steps] = (point, session.time_parts(), algo.updates)

    session = Session(task, make_human({}, task, seed), budget, seed, algo, on_evaluation=mark)
    algo.learn(session)
    session.result()
    session.close()
    (start, begun, first), (end, ended, last) = marks[warmup], marks[warmup + steps]
    seconds = end.train_s - start.train_s
    parts = {part: ended[part] - begun[part] for part in ("updates", "env", "human")}
    updates = last - first
    if updates == 0:
        raise BadInput(
            f"--warmup + --steps must pass PVP's learning_starts "
            f"({algo.config.learning_starts}): no update was measured"
        )
    window = {
        "steps_per_s": steps / seconds,
        "intervention_rate": (end.human_steps - start.human_steps) / steps,
        "update_ms": 1e3 * parts["updates"] / updates,
        "env_ms": 1e3 * parts["env"] / steps,
        "human_ms": 1e3 * parts["human"] / steps,
        "other_ms": 1e3 * (seconds - sum(parts.values())) / steps,
        **update_gemms(algo, 10 * algo.config.policy_delay),
        **precision_ms(algo),
        "update_floor_ms": floor_ms(algo),
    }
    window["update_other_ms"] = window["update_ms"] - window["gemm_ms"]
    updates_per_step = updates / steps
    window["limit_steps_per_s"] = 1e3 / (
        updates_per_step * window["gemm_ms"] + window["env_ms"] + window["human_ms"]
    )
    step_ms = 1e3 / window["steps_per_s"]
    shared = (1 - 1 / LOCKSTEP_SEEDS) * updates_per_step * window["update_floor_ms"]
    window["lockstep_ceiling"] = step_ms / (step_ms - shared)
    return window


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


BREAKDOWN = (
    "update_ms",
    "gemm_ms",
    "update_other_ms",
    "gemm_mflop",
    "gemm_gflops",
    "gemm_in_update_gflops",
    "gemm_plain_gflops",
    "env_ms",
    "human_ms",
    "other_ms",
    "limit_steps_per_s",
    "update_float32_ms",
    "update_bfloat16_ms",
    "update_floor_ms",
    "lockstep_ceiling",
)
"""PVP's breakdown in results/perf.json: means over the rounds."""


DISAGREEMENT = 0.10
"""Rounds whose ratios differ by more than this fraction of the smallest are flagged."""


def round_ratios(pvp: list[float], sb3: list[float], level: float = 0.95) -> dict:
    """The paired rounds' ratios pvp / sb3: their spread, a `level` interval of their
    geometric mean (Student t on the log ratios; None from one round), and whether they
    disagree by more than DISAGREEMENT.

    Args:
        pvp, sb3: env-steps/s of each round, in the order they ran (round i's pair ran
            back to back).
    Returns:
        {ratio_rounds, ratio_min, ratio_max, ratio_low, ratio_high, rounds_disagree}.
    """
    ratios = np.asarray(pvp) / np.asarray(sb3)
    low = high = None
    if len(ratios) > 1:
        logs = np.log(ratios)
        half = stats.t.ppf(0.5 + level / 2, len(logs) - 1) * stats.sem(logs)
        low, high = float(np.exp(logs.mean() - half)), float(np.exp(logs.mean() + half))
    return {
        "ratio_rounds": ratios.tolist(),
        "ratio_min": float(ratios.min()),
        "ratio_max": float(ratios.max()),
        "ratio_low": low,
        "ratio_high": high,
        "rounds_disagree": bool(ratios.max() > (1 + DISAGREEMENT) * ratios.min()),
    }


def compare(
    task: Task,
    warmup: int = 1000,
    steps: int = 3000,
    rounds: int = 5,
    seed: int = 0,
    progress=print,
) -> dict:
    torch.set_num_threads(1)
    windows, sb3 = [], []
    for round_ in range(1, rounds + 1):
        windows.append(pvp_window(task, warmup, steps, seed))
        progress(
            f"round {round_}: pvp {windows[-1]['steps_per_s']:.1f} env-steps/s "
            f"(intervention rate {windows[-1]['intervention_rate']:.2f})"
        )
        sb3.append(sb3_td3_steps_per_s(task, warmup, steps, seed))
        progress(f"round {round_}: sb3 td3 {sb3[-1]:.1f} env-steps/s")
    pvp = [w["steps_per_s"] for w in windows]
    breakdown = {key: float(np.mean([w[key] for w in windows])) for key in BREAKDOWN}
    return {
        "task": task.name,
        "warmup_steps": warmup,
        "measured_steps": steps,
        "rounds": rounds,
        "torch_threads": torch.get_num_threads(),
        "pvp_steps_per_s": float(np.mean(pvp)),
        "sb3_td3_steps_per_s": float(np.mean(sb3)),
        "ratio": float(np.mean(pvp) / np.mean(sb3)),
        **round_ratios(pvp, sb3),
        "pvp_rounds": pvp,
        "sb3_td3_rounds": sb3,
        "pvp_intervention_rate": float(np.mean([w["intervention_rate"] for w in windows])),
        **breakdown,
        "fraction_of_limit": float(np.mean(pvp)) / breakdown["limit_steps_per_s"],
        "bfloat16_speedup": breakdown["update_float32_ms"] / breakdown["update_bfloat16_ms"],
        "gemm_share_of_plain": breakdown["gemm_in_update_gflops"] / breakdown["gemm_plain_gflops"],
    }
