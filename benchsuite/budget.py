"""A run's budget: its env steps, evaluation schedule, horizon and human steps, as suites,
runs, datasets and the command line give it."""

import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class Budget:
    env_steps: int = 10_000
    eval_every: int = 2_000
    eval_episodes: int = 10
    horizon: int | None = None  # None: the task's default (500 on Meta-World)
    end_on_success: bool | None = None  # training episodes end at their first success;
    # None: the algorithm's default (`for_algorithm`)
    human_steps: int | None = None  # cap on human-controlled steps (None: no cap)
    eval_until_success: bool = False  # evaluation episodes end at their first success

    def for_algorithm(self, uses_human: bool) -> "Budget":
        """The budget with `end_on_success` decided: unset, it is on for the algorithms that
        learn from a human (Meta-World's `terminate_on_success`: more goals per env step) and
        off for those that do not (td3 learns from the reward that keeps coming while the task
        stays solved; the expert does not learn)."""
        if self.end_on_success is not None:
            return self
        return dataclasses.replace(self, end_on_success=uses_human)

    def recorded(self) -> dict:
        """The budget as a run's spec (and hash) and a dataset's metadata hold it. A key added
        after runs were committed is left out at its default, so that what was recorded
        before it still matches (the same run ids, the same dataset recipes)."""
        return {
            key: value
            for key, value in dataclasses.asdict(self).items()
            if ADDED_LATER.get(key, object()) != value
        }


ADDED_LATER = {"eval_until_success": False}
"""Budget keys added after the committed baselines, with their defaults."""
