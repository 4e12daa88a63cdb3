"""A run's budget: its env steps, its evaluation schedule, its horizon and its human's steps.
One model for every door: a suite's `budget:`, a run's spec, a dataset's metadata and the
flags of `benchsuite train` and `collect`, which are generated from its fields."""

from pydantic import BaseModel, ConfigDict, Field


class Budget(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    env_steps: int = Field(gt=0, description="environment steps of training per run")
    eval_every: int = Field(gt=0, description="env steps between evaluation points")
    eval_episodes: int = Field(10, gt=0, description="fixed evaluation goals, agent alone")
    final_eval_episodes: int | None = Field(
        None,
        gt=0,
        description="fixed goals of the final evaluation, the one the verdicts read; null: "
        "eval_episodes",
    )
    human_steps: int | None = Field(None, gt=0, description="cap on human-controlled steps")
    horizon: int | None = Field(None, gt=0, description="episode length; null: the task's")
    end_on_success: bool | None = Field(
        None,
        description="training episodes end at their first success; null: on for the algorithms "
        "that learn from a human, off for td3 and the expert",
    )
    eval_until_success: bool = Field(
        False,
        description="evaluation episodes end at their first success: the same success, the "
        "return up to it (the default plays the full horizon, the paper's return)",
    )

    def evaluates_at(self, env_steps: int) -> bool:
        """Whether the policy is evaluated before the step that starts at `env_steps` (and
        once more at the end of the run)."""
        return env_steps % self.eval_every == 0

    @property
    def final_episodes(self) -> int:
        """The goals of a run's final evaluation, the one at its end, however early it ends
        (bc's, at the end of its demonstrations); the curve's other points play
        eval_episodes."""
        if self.final_eval_episodes is not None:
            return self.final_eval_episodes
        return self.eval_episodes

    def evaluation_points(self) -> int:
        """How many points a finished run's curve has: every `eval_every` steps from 0, and
        the end."""
        return len(range(0, self.env_steps, self.eval_every)) + 1

    def for_algorithm(self, uses_human: bool) -> "Budget":
        """The budget with `end_on_success` decided: unset, it is on for the algorithms that
        learn from a human (Meta-World's `terminate_on_success`: more goals per env step) and
        off for those that do not (td3 learns from the reward that keeps coming while the task
        stays solved; the expert does not learn)."""
        if self.end_on_success is not None:
            return self
        return self.model_copy(update={"end_on_success": uses_human})

    def recorded(self) -> dict:
        """The budget as a run's spec (and hash) and a dataset's metadata hold it. A key added
        after runs were committed is left out at its default, so that what was recorded
        before it still matches (the same run ids, the same dataset recipes)."""
        return {
            key: value
            for key, value in self.model_dump().items()
            if ADDED_LATER.get(key, object()) != value
        }


ADDED_LATER = {"eval_until_success": False, "final_eval_episodes": None}
"""Budget keys added after the committed baselines, with their defaults."""
