"""A trial is runs: the base suite with the trial's algorithm config, planned and executed by
the suite runner one after the other, with their content-hash ids and result files in the
study's results folder. A configuration already trained (by an earlier trial, command or
worker) is read back, not trained again.

Pruning (single objective): after each evaluation point of each run, the trial reports the
objective so far: the mean success over its runs (finished runs at their final point, the
current one at its latest), at step = run index * points per run + point index, the same
steps in every trial. When the pruner says so, the current run stops and is saved `pruned`,
and the trial is pruned."""

import time
from pathlib import Path

import numpy as np
import optuna
from rliable import metrics

from benchsuite.files import CLAIM_POLL_S, read_curve
from benchsuite.plan import plan
from benchsuite.records import CurvePoint, RunSpec, RunSummary, read_summary
from benchsuite.runner.execute import (
    RunInterrupted,
    RunOptions,
    RunPruned,
    execute_run,
)
from benchsuite.studies.config import StudySpec
from benchsuite.studies.space import apply


class TrialFailed(RuntimeError):
    """A run of the trial failed: the trial fails with its error."""


def label(algorithm: str, chosen: dict) -> str:
    """The trial configuration's name on the leaderboard: the base name and the values."""
    values = ",".join(f"{path.split('.')[-1]}={_short(value)}" for path, value in chosen.items())
    return f"{algorithm}({values})" if values else algorithm


def _short(value) -> str:
    text = f"{value:.6g}" if isinstance(value, float) else str(value)
    return text.replace("/", "_")  # the label is part of a folder name


class TrialRuns:
    """Runs one trial's configuration through the suite runner and scores it."""

    def __init__(
        self,
        suite,
        spec: StudySpec,
        results: Path,
        command: list[str],
        options: RunOptions = RunOptions(),
    ):
        self.suite, self.spec, self.results, self.command = suite, spec, results, command
        self.options = options
        ((self.algorithm, self.base),) = suite.algorithms.items()
        self.points_per_run = suite.budget.evaluation_points()

    def runs(self, chosen: dict) -> list[RunSpec]:
        algorithms = {label(self.algorithm, chosen): apply(self.base, chosen)}
        return plan(self.suite.model_copy(update={"algorithms": algorithms}))

    def evaluate(self, trial, chosen: dict) -> list[float]:
        runs = self.runs(chosen)
        trial.set_user_attr("runs", [run.run_id for run in runs])
        finished: list[RunSummary] = []
        for index, run in enumerate(runs):
            watch = _Watch(trial, self, index, finished) if self.spec.prunes else None
            summary = self._finished_summary(run, watch)
            if summary.status == "pruned":
                raise optuna.TrialPruned(f"{run.run_id} {summary.status}")
            if summary.status != "done":
                raise TrialFailed(f"{run.run_id}: {summary.error}")
            finished.append(summary)
        return [self.score(objective.metric, finished) for objective in self.spec.objectives]

    def _finished_summary(self, run: RunSpec, watch) -> RunSummary:
        """The run's summary: read back when it has one, else trained here (or, while another
        process trains it, waited for)."""
        run_dir = self.results / run.run_id
        while True:
            recorded = read_summary(run_dir)
            if recorded is not None:  # done, failed or pruned
                if watch is not None and recorded.status in ("done", "pruned"):
                    watch.replay(run_dir)
                return recorded
            summary = execute_run(
                run,
                str(run_dir),
                self.command,
                "pending",
                on_evaluation=watch,
                options=self.options,
            )
            if summary.status != "claimed":
                return summary
            time.sleep(CLAIM_POLL_S)

    def score(self, metric: str, summaries: list[RunSummary]) -> float:
        if metric == "final_success":  # the trimmed mean over all runs, as the leaderboard's
            return float(metrics.aggregate_iqm(np.array([[s.final_success for s in summaries]])))
        if metric == "success_auc":
            return float(np.mean([self.success_auc(s.run_id) for s in summaries]))
        key = {"human_steps": "human_steps", "violations": "violations_discounted"}[metric]
        values = [getattr(s, key) for s in summaries if getattr(s, key) is not None]
        return float(np.mean(values)) if values else 0.0

    def success_auc(self, run_id: str) -> float:
        """Area under the success curve over env steps (trapezoids), divided by the steps."""
        curve = read_curve(self.results / run_id)
        steps, success = curve["env_steps"], curve["success"]
        return float(np.trapezoid(success, steps) / steps[-1]) if steps[-1] else 0.0


class _Watch:
    """The run's `on_evaluation`: reports the trial's objective so far; stops the run when
    the pruner says so (never at its last point: a finished run is kept as done)."""

    def __init__(self, trial, trial_runs: TrialRuns, index: int, finished: list[RunSummary]):
        self.trial, self.final_steps = trial, trial_runs.suite.budget.env_steps
        self.first_step = index * trial_runs.points_per_run
        self.done = [summary.final_success for summary in finished]
        self.curve: list[CurvePoint] = []

    def __call__(self, point: CurvePoint) -> None:
        self.curve.append(point)
        value = float(np.mean([*self.done, point.success]))
        try:
            self.trial.report(value, self.first_step + len(self.curve) - 1)
            prune = point.env_steps < self.final_steps and self.trial.should_prune()
        except Exception as error:  # the storage failed us, not the run: it stays pending
            raise RunInterrupted(f"{type(error).__name__}: {error}") from error
        if prune:
            raise RunPruned(list(self.curve))

    def replay(self, run_dir: Path) -> None:
        """A run read back: its points are reported as if it ran now (no pruning)."""
        curve = read_curve(run_dir)
        for index, success in enumerate(curve["success"]):
            value = float(np.mean([*self.done, success]))
            self.trial.report(value, self.first_step + index)
