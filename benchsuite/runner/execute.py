"""Execution: each planned run in its own worker process, its results written atomically.

- A run that raises (a NaN loss included) is saved as `failed` with its error; the others go on.
- A run whose summary says done (or pruned) is skipped; `force` redoes it, `retry_failed`
  redoes failed ones. A run killed half-way has no summary and is redone from its start.
- A claim file makes two `run` commands on one results folder train each run once.
- Workers die with the command (Linux), so a killed command leaves no run behind it.
"""

import functools
import os
import time
import traceback
from collections.abc import Callable
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

from benchsuite.devices import resolve_device
from benchsuite.errors import BadInput
from benchsuite.files import (
    Claim,
    append_json_line,
    write_csv,
    write_json,
    write_yaml,
)
from benchsuite.plan import run_configs
from benchsuite.provenance import repro, worker_pool
from benchsuite.records import (
    SUMMARY_FIGURES,
    CurvePoint,
    RunSpec,
    RunSummary,
    read_summary,
    write_curve,
    write_summary,
)
from benchsuite.registry import TASKS
from benchsuite.report.logs import EXECUTIONS_FILE
from benchsuite.runner.tracking import write_events
from benchsuite.saved import evaluation_record, kept_evaluation_file
from benchsuite.training import RunResult, train


class RunPruned(Exception):
    """Raised from a run's `on_evaluation` to stop it early (an Optuna pruner's verdict); the
    run is saved as `pruned` with the curve it has so far."""

    def __init__(self, curve: list[CurvePoint]):
        super().__init__(f"pruned at env step {curve[-1].env_steps}")
        self.curve = curve


@dataclass(frozen=True)
class RunOptions:
    """How runs execute, not what they compute: neither is part of a run's spec or id."""

    device: str = "cpu"  # a --device name, resolved where the run computes (in repro.json)
    tensorboard: bool = True  # RUN_DIR/tensorboard/: the curve and training log as events


def executor_device(executor: str, device: str) -> str:
    """The --device the runs of `executor` compute on: Ray hides the GPUs from tasks that do
    not ask for one, so its runs take the CPU."""
    if executor != "ray":
        return device
    if device == "cuda":
        raise BadInput(
            "--device cuda: the Ray executor gives each run one CPU and no GPU "
            "(allowed with --executor ray: auto, cpu)"
        )
    return "cpu"


class RunInterrupted(Exception):
    """Raised from a run's `on_evaluation` when the caller, not the run, failed (a study's
    storage): nothing is saved and the run stays pending, to be redone."""


def status_of(run_dir: Path) -> str:
    """done, failed, pruned, or pending (no summary: never run, or killed half-way)."""
    summary = read_summary(run_dir)
    return summary.status if summary else "pending"


def log_execution(results: Path, outcome: "Outcome", executor: str, command: list[str]) -> dict:
    """Appends the execution's figures (Outcome.execution) to the folder's log; returns them."""
    execution = {
        "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "executor": executor,
        "command": command,
        **outcome.execution(),
    }
    append_json_line(results / EXECUTIONS_FILE, execution)
    return execution


def to_execute(runs: list[RunSpec], results: Path, force: bool, retry_failed: bool) -> list:
    chosen = []
    for run in runs:
        status = status_of(results / run.run_id)
        if force or status == "pending" or (retry_failed and status == "failed"):
            chosen.append(run)
    return chosen


def execute_run(
    spec: RunSpec,
    run_dir: Path | str,
    command: list[str],
    planned_status: str,
    progress=None,
    on_evaluation=None,
    options: RunOptions = RunOptions(),
) -> RunSummary:
    """Trains one run (in a worker process) and writes its files; returns its summary.
    A run that another command claimed, or finished since it was planned, is left alone.
    `on_evaluation` sees each curve point and may raise RunPruned."""
    run_dir = Path(run_dir)  # sent to the worker process as a str
    claim = Claim(run_dir)
    if not claim.acquire():
        return RunSummary.of_spec(spec, "claimed")
    if status_of(run_dir) != planned_status:
        claim.release()
        return RunSummary.of_spec(spec, "claimed")
    start = time.time()
    try:
        torch_device = resolve_device(options.device)
        write_yaml(run_dir / "spec.yaml", spec.as_record())
        write_json(run_dir / "repro.json", repro(command, torch_device))
        algorithm, human = run_configs(spec)
        report = _reporter(progress, spec.run_id)
        model, result = train(
            TASKS.get(spec.task),
            algorithm,
            human,
            spec.budget,
            spec.seed,
            on_progress=report,
            on_evaluation=on_evaluation,
            device=torch_device,
        )
        write_curve(run_dir, result.curve)
        if result.train_log:
            write_csv(run_dir / "train.csv", result.train_log)
        if options.tensorboard:
            write_events(run_dir, result.curve, result.train_log)
        model.save(run_dir / "model")
        if spec.budget.final_eval_episodes is not None:
            keep_final_evaluation(run_dir, spec, result)
        summary = run_summary(spec, result)
    except RunInterrupted:
        claim.release()
        raise
    except RunPruned as stop:
        write_curve(run_dir, stop.curve)
        if options.tensorboard:
            write_events(run_dir, stop.curve, [])
        wall_s = time.time() - start
        summary = RunSummary.of_spec(
            spec, "pruned", env_steps=stop.curve[-1].env_steps, wall_s=wall_s
        )
    except Exception as error:
        (run_dir / "error.txt").write_text(traceback.format_exc())
        error_text = f"{type(error).__name__}: {error}"
        summary = RunSummary.of_spec(spec, "failed", wall_s=time.time() - start, error=error_text)
    write_summary(run_dir, summary)
    claim.release()
    return summary


def keep_final_evaluation(run_dir: Path, spec: RunSpec, result: RunResult) -> None:
    """RUN/evaluate-N.json of a run whose final evaluation plays its own N goals: what
    `benchsuite evaluate RUN --episodes N --json` writes, without playing them again."""
    episodes = result.final_evaluation
    record = evaluation_record(
        run_dir,
        episodes,
        result.final_evaluation_s,
        "fixed",
        spec.budget.eval_until_success,
        result.curve[-1].success,
    )
    write_json(kept_evaluation_file(run_dir, len(episodes)), record)


def _reporter(queue, run_id: str) -> Callable | None:
    if queue is None:
        return None
    return lambda env_steps, success: queue.put((run_id, env_steps, success))


def run_summary(spec: RunSpec, result) -> RunSummary:
    """A finished run's summary: its final figures from the curve and the result (a run's
    compliance figures where the summary has them)."""
    compliance = result.compliance or {}
    figures = {key: compliance[key] for key in SUMMARY_FIGURES if key in compliance}
    final = result.curve[-1]
    figures.update(
        env_steps=result.env_steps,
        final_success=final.success,
        best_success=max(point.success for point in result.curve),
        final_return=final.mean_return,
        train_success=final.train_success,
        train_cost=result.train_cost,
        eval_cost=final.cost,
        wall_s=result.wall_s,
        time_s=result.time_s,
        env_steps_per_s=result.env_steps / result.train_s if result.train_s else None,
    )
    if result.compliance is not None and final.train_success is not None:
        figures["dependence"] = final.train_success - final.success
    if result.compliance is not None:  # human effort: online, a recorded human's dataset
        figures["dataset_human_steps"] = result.dataset_human_steps
        figures["total_human_steps"] = result.compliance["human_steps"] + result.dataset_human_steps
    return RunSummary.of_spec(spec, "done", **figures)


@dataclass
class Outcome:
    summaries: list[RunSummary] = field(default_factory=list)
    workers: int = 1  # the processes (or Ray CPUs) the runs were given
    wall_s: float = 0.0  # the wall time of the whole execution, workers' start included

    def execution(self) -> dict:
        """The execution's figures: the runs it trained (not those another command claimed),
        their wall times (`wall_s`, each run's training session) summed, and the parallel
        efficiency: that sum over the wall time of the workers the runs could use (no more
        than the runs). Below 1.0 by workers waiting for work and by what falls outside a
        run's session (the workers' start, building each run's algorithm, writing its files)."""
        trained = [summary for summary in self.summaries if summary.status != "claimed"]
        run_wall_s = sum(summary.wall_s or 0.0 for summary in trained)
        usable = max(1, min(self.workers, len(trained)))
        return {
            "runs": len(trained),
            "workers": self.workers,
            "wall_s": self.wall_s,
            "run_wall_s": run_wall_s,
            "parallel_efficiency": run_wall_s / (usable * self.wall_s),
        }

    def add(self, run: RunSpec, fetch: Callable[[], RunSummary], on_finish=None) -> None:
        """Records the summary that `fetch` returns; a worker that died counts as failed."""
        try:
            summary = fetch()
        except Exception as error:
            summary = RunSummary.of_spec(run, "failed", error=repr(error))
        self.summaries.append(summary)
        if on_finish:
            on_finish(run, summary)

    def count(self, status: str) -> int:
        return sum(summary.status == status for summary in self.summaries)


def execute(
    runs: list[RunSpec],
    results: Path,
    workers: int,
    command: list[str],
    on_finish=None,
    progress_queue=None,
    options: RunOptions = RunOptions(),
) -> Outcome:
    """Runs `runs` on `workers` local processes; calls back as runs finish."""
    outcome = Outcome(workers=workers)
    start = time.perf_counter()
    with worker_pool(workers) as pool:
        futures = {}
        for run in runs:
            run_dir = results / run.run_id
            future = pool.submit(
                execute_run,
                run,
                str(run_dir),
                command,
                status_of(run_dir),
                progress_queue,
                options=options,
            )
            futures[future] = run
        for future in as_completed(futures):
            outcome.add(futures[future], future.result, on_finish)
    outcome.wall_s = time.perf_counter() - start
    return outcome


def execute_on_ray(
    runs: list[RunSpec],
    results: Path,
    command: list[str],
    address: str | None,
    workers: int,
    on_finish=None,
    options: RunOptions = RunOptions(),
) -> Outcome:
    """The same runs as Ray tasks (one CPU and one torch thread each), on a local Ray started
    for the command (`address` None, `workers` CPUs) or on an existing cluster (`address`,
    for example "auto" on a cluster's head node or "ray://HEAD:10001"). The results folder
    must be shared by every node."""
    import ray

    from benchsuite.datasets.store import DATASETS_VARIABLE

    # Recorded humans read their datasets where this command does (a shared folder).
    runtime_env = {"env_vars": {DATASETS_VARIABLE: os.environ.get(DATASETS_VARIABLE, "")}}
    start = time.perf_counter()
    if address is None:
        ray.init(
            num_cpus=workers,
            include_dashboard=False,
            log_to_driver=False,
            runtime_env=runtime_env,
        )
    else:
        ray.init(address=address, log_to_driver=False, runtime_env=runtime_env)
    try:
        remote = ray.remote(num_cpus=1)(_ray_run)
        pending = {
            remote.remote(
                run,
                str(results / run.run_id),
                command,
                status_of(results / run.run_id),
                options,
            ): run
            for run in runs
        }
        outcome = Outcome(workers=int(ray.cluster_resources().get("CPU", workers)))
        while pending:
            (ready,), _ = ray.wait(list(pending), num_returns=1)
            outcome.add(pending.pop(ready), functools.partial(_ray_result, ready), on_finish)
        outcome.wall_s = time.perf_counter() - start
        return outcome
    finally:
        ray.shutdown()


def _ray_result(ref) -> RunSummary:
    import ray

    return ray.get(ref)


def _ray_run(
    spec: RunSpec, run_dir: str, command: list[str], planned_status: str, options: RunOptions
) -> RunSummary:
    os.environ["OMP_NUM_THREADS"] = "1"
    return execute_run(spec, run_dir, command, planned_status, options=options)
