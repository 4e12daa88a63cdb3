"""EpisodeRecorder: a Gymnasium wrapper above SharedControl that keeps every transition of a run
with its step record, episode by episode, as Minari episode buffers.

Minari's own DataCollector is not used: it draws a random seed for every reset it is not given
one for, and the env reseeds its goal sampler from it, so a collection run would no longer be
determined by its seed. Each episode keeps the goal it was played on as its reset `options`
(`{"goal": [...]}`), which replays it: `env.reset(options=episode.options)`.
"""

import gymnasium as gym
import numpy as np
from minari.data_collector import EpisodeBuffer

RECORD_FIELDS = {
    "proposal": np.float32,
    "takeover": bool,
    "takeover_start": bool,
    "decision": bool,
    "step_in": bool,
    "agent_violation": bool,
    "violation": bool,
    "human_error": bool,
    "missed": bool,
    "is_success": bool,
}
"""The step record's fields stored as Minari infos (the executed action is Minari's action).
One more info, `budget_cut`, is True on the last step of an episode that the end of the run's
budget cut short (the learner's own early ends count as ends, as in the compliance log)."""

STORED_AS = {"proposal": "novice_action"}
"""Step-record fields whose Minari info keeps the name it had before the glossary: datasets
already written still read, and their content hashes (so the run ids on them) stay."""


def stored_name(field: str) -> str:
    """The Minari info key of a step-record field."""
    return STORED_AS.get(field, field)


class EpisodeRecorder(gym.Wrapper):
    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.episodes: list[EpisodeBuffer] = []
        self._open: dict | None = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._close_episode(budget_cut=False)
        goal = getattr(self.env.unwrapped, "goal", None)
        self._open = {
            "seed": seed,
            "options": None if goal is None else {"goal": np.asarray(goal).tolist()},
            "observations": [np.array(obs)],
            "actions": [],
            "rewards": [],
            "terminations": [],
            "truncations": [],
            "infos": {name: [] for name in RECORD_FIELDS},
        }
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        episode = self._open
        if episode is None:
            raise RuntimeError("reset() starts an episode before the first step")
        episode["observations"].append(np.array(obs))
        episode["actions"].append(np.array(info["executed_action"], dtype=np.float32))
        episode["rewards"].append(float(reward))
        episode["terminations"].append(bool(terminated))
        episode["truncations"].append(bool(truncated))
        for name in RECORD_FIELDS:
            episode["infos"][name].append(info[name])
        return obs, reward, terminated, truncated, info

    def finish(self) -> list[EpisodeBuffer]:
        """Every recorded episode; one still open (the budget ran out) is truncated and
        flagged `budget_cut`: it did not end, so it counts as no completed episode."""
        self._close_episode(budget_cut=True)
        return self.episodes

    def _close_episode(self, budget_cut: bool) -> None:
        episode, self._open = self._open, None
        if episode is None or not episode["actions"]:
            return
        if not (episode["terminations"][-1] or episode["truncations"][-1]):
            episode["truncations"][-1] = True  # cut short by the learner or the budget
        infos = {}
        for name, dtype in RECORD_FIELDS.items():
            values = np.asarray(episode["infos"][name], dtype=dtype)
            # Minari keeps one info per observation: the reset's comes first (all zeros here).
            infos[stored_name(name)] = np.concatenate([np.zeros_like(values[:1]), values])
        infos["budget_cut"] = np.zeros(len(values) + 1, dtype=bool)
        infos["budget_cut"][-1] = budget_cut
        self.episodes.append(
            EpisodeBuffer(
                id=len(self.episodes),
                seed=episode["seed"],
                options=episode["options"],
                observations=np.stack(episode["observations"]),
                actions=np.stack(episode["actions"]),
                rewards=episode["rewards"],
                terminations=episode["terminations"],
                truncations=episode["truncations"],
                infos=infos,
            )
        )
