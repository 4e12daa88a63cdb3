"""What training seeds in lockstep would buy: a stacked PVP update of k seeds, timed.

docs/algorithms.md ("Seeds in lockstep, not built") quotes its output. The prototype runs the
operations of `PVP.update` (form pvp4real, BC weight 20, batch 128, reach-v3's 39 observed
values and 4 actions) with a leading seed axis on every weight: each layer of the k actors is
one batched product, and so is each layer of the 2k critics. It times an update per seed for
k = 1, 2, 5 and 10, the rounds interleaved, beside the shipped `PVP.update` of one seed. It
trains on random rows: the cost of an update does not depend on their values.

    .venv/bin/python docs/lockstep_prototype.py [ROUNDS]
"""

import itertools
import math
import sys
import time

import gymnasium as gym
import numpy as np
import torch

from benchsuite.algorithms.pvp import PVP, PVPConfig

OBS, ACT, HIDDEN, BATCH, ROWS = 39, 4, [256, 256], 128, 20_000
SEED_COUNTS = (1, 2, 5, 10)


def stacked_layers(count: int, sizes: list[int]) -> tuple[list, list]:
    """Weights (count, in, out) and biases (count, 1, out), initialised as nn.Linear's."""
    weights, biases = [], []
    for fan_in, fan_out in itertools.pairwise(sizes):
        bound = 1.0 / math.sqrt(fan_in)
        weights.append(
            torch.nn.Parameter(torch.empty(count, fan_in, fan_out).uniform_(-bound, bound))
        )
        biases.append(torch.nn.Parameter(torch.empty(count, 1, fan_out).uniform_(-bound, bound)))
    return weights, biases


def forward(x: torch.Tensor, weights: list, biases: list) -> torch.Tensor:
    for i, (weight, bias) in enumerate(zip(weights, biases, strict=True)):
        x = torch.baddbmm(bias, x, weight)
        if i < len(weights) - 1:
            x = torch.relu(x)
    return x


class StackedPVP:
    """k seeds' actors, twin critics, targets and Adam states, one tensor per layer."""

    def __init__(self, seeds: int):
        self.seeds = seeds
        self.actor = stacked_layers(seeds, [OBS, *HIDDEN, ACT])
        self.critic = stacked_layers(2 * seeds, [OBS + ACT, *HIDDEN, 1])
        self.actor_target = [[p.detach().clone() for p in part] for part in self.actor]
        self.critic_target = [[p.detach().clone() for p in part] for part in self.critic]
        actor_params = [*self.actor[0], *self.actor[1]]
        critic_params = [*self.critic[0], *self.critic[1]]
        self.online = actor_params + critic_params
        self.targets = [*itertools.chain(*self.actor_target), *itertools.chain(*self.critic_target)]
        self.actor_optimizer = torch.optim.Adam(actor_params, lr=1e-4, fused=True)
        self.critic_optimizer = torch.optim.Adam(critic_params, lr=1e-4, fused=True)
        self.generator = torch.Generator().manual_seed(0)
        shape = (seeds, ROWS)
        self.rows = {
            "obs": torch.rand(*shape, OBS, generator=self.generator),
            "next_obs": torch.rand(*shape, OBS, generator=self.generator),
            "executed": torch.rand(*shape, ACT, generator=self.generator) * 2 - 1,
            "proposal": torch.rand(*shape, ACT, generator=self.generator) * 2 - 1,
            "done": torch.zeros(shape),
            "takeover": (torch.rand(shape, generator=self.generator) < 0.5).float(),
        }
        self.attempts = 0

    def q(self, layers, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """(seeds, 2, rows): each seed's rows through its own two critics."""
        x = torch.cat([obs, action], dim=-1).unsqueeze(1).expand(-1, 2, -1, -1)
        x = x.reshape(2 * self.seeds, obs.shape[1], -1)
        return forward(x, *layers).view(self.seeds, 2, -1)

    def update(self) -> None:
        self.attempts += 1
        index = torch.randint(0, ROWS, (self.seeds, BATCH), generator=self.generator)
        seed_axis = torch.arange(self.seeds)[:, None]
        batch = {name: column[seed_axis, index] for name, column in self.rows.items()}
        obs, executed, takeover = batch["obs"], batch["executed"], batch["takeover"]
        with torch.no_grad():
            noise = (torch.randn(executed.shape, generator=self.generator) * 0.2).clamp(-0.5, 0.5)
            next_action = (
                torch.tanh(forward(batch["next_obs"], *self.actor_target)) + noise
            ).clamp(-1, 1)
            next_q = self.q(self.critic_target, batch["next_obs"], next_action).min(dim=1).values
            target = 0.99 * (1 - batch["done"]) * next_q
        q = self.q(
            self.critic, torch.cat([obs, obs], 1), torch.cat([executed, batch["proposal"]], 1)
        )
        q_executed, q_proposal = q[..., :BATCH], q[..., BATCH:]
        td = ((q_executed - target[:, None]) ** 2).mean(-1).sum()
        proxy = (((q_executed - 1) ** 2 + (q_proposal + 1) ** 2) * takeover[:, None]).mean(-1).sum()
        self.critic_optimizer.zero_grad(set_to_none=True)
        (td + proxy).backward()
        self.critic_optimizer.step()
        if self.attempts % 2:
            return
        action = torch.tanh(forward(obs, *self.actor))
        first = [
            [p.view(self.seeds, 2, *p.shape[1:])[:, 0].detach() for p in part]
            for part in self.critic
        ]
        q1 = forward(torch.cat([obs, action], dim=-1), *first).squeeze(-1)
        errors = ((action - executed) ** 2).mean(-1) * takeover
        bc = (errors.sum(-1) / (takeover.sum(-1) + 1e-5)).sum()
        self.actor_optimizer.zero_grad(set_to_none=True)
        (-q1.mean(-1).sum() + 20.0 * bc).backward()
        self.actor_optimizer.step()
        with torch.no_grad():
            torch._foreach_lerp_(self.targets, self.online, 0.005)


def shipped_pvp() -> PVP:
    """The shipped PVP, its two buffers filled with random rows."""
    box = (
        gym.spaces.Box(-1.0, 1.0, (OBS,), np.float32),
        gym.spaces.Box(-1.0, 1.0, (ACT,), np.float32),
    )
    algo = PVP(PVPConfig(), *box, seed=0)
    rng = np.random.default_rng(0)
    for buffer, takeover in ((algo.human_buffer, 1.0), (algo.agent_buffer, 0.0)):
        n = ROWS // 2
        buffer.extend(
            obs=rng.random((n, OBS), dtype=np.float32),
            next_obs=rng.random((n, OBS), dtype=np.float32),
            proposal=rng.random((n, ACT), dtype=np.float32),
            executed_action=rng.random((n, ACT), dtype=np.float32),
            done=np.zeros(n, np.float32),
            takeover=np.full(n, takeover, np.float32),
            takeover_start=np.zeros(n, np.float32),
        )
    return algo


def main(rounds: int) -> None:
    torch.set_num_threads(1)
    pvp = shipped_pvp()
    arms = {"PVP.update, 1 seed": (lambda: pvp.update(0.5), 1)}
    for seeds in SEED_COUNTS:
        arms[f"stacked, {seeds} seeds"] = (StackedPVP(seeds).update, seeds)
    for update, _ in arms.values():
        for _ in range(20):
            update()
    per_seed: dict[str, list[float]] = {arm: [] for arm in arms}
    for _ in range(rounds):
        for arm, (update, seeds) in arms.items():
            calls = max(20, 400 // seeds)
            start = time.perf_counter()
            for _ in range(calls):
                update()
            per_seed[arm].append(1e3 * (time.perf_counter() - start) / calls / seeds)
    shipped = np.median(per_seed["PVP.update, 1 seed"])
    for arm, values in per_seed.items():
        median = np.median(values)
        print(
            f"{arm:20s} {median:5.2f} ms an update per seed (rounds {min(values):.2f}-"
            f"{max(values):.2f}), {shipped / median:.2f}x the shipped update's speed"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
