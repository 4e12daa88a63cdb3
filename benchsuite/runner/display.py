"""The rich progress display of `benchsuite run`: an overall bar with ETA and one line per
running run (task, algorithm, seed, env steps, current success), fed by the workers."""

import multiprocessing
import queue as queue_module
import threading
from pathlib import Path

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeRemainingColumn,
)

from benchsuite.records import RunSpec, RunSummary
from benchsuite.runner.execute import Outcome, RunOptions, execute, execute_on_ray


class RunDisplay:
    def __init__(self, console: Console, runs: list, updates):
        self.updates = updates
        self.runs = {run.run_id: run for run in runs}
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[detail]}"),
            TimeRemainingColumn(),
            console=console,
        )
        self.overall = self.progress.add_task("runs", total=len(runs), detail="")
        self.lines: dict[str, TaskID] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._listen, daemon=True)

    def __enter__(self):
        self.progress.start()
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=2)
        self.progress.stop()

    def finished(self, run, summary: RunSummary) -> None:
        line = self.lines.pop(run.run_id, None)
        if line is not None:
            self.progress.remove_task(line)
        self.progress.advance(self.overall)
        status = summary.status
        style = {"done": "green", "failed": "red"}.get(status, "yellow")
        success = summary.final_success
        shown = "" if success is None else f" final success {success:.2f}"
        self.progress.console.print(f"[{style}]{status}[/] {run.run_id}{shown}", highlight=False)

    def _listen(self) -> None:
        while self.updates is not None and not self._stop.is_set():
            try:
                run_id, env_steps, success = self.updates.get(timeout=0.2)
            except (queue_module.Empty, EOFError, OSError):
                continue
            run = self.runs.get(run_id)
            if run is None:
                continue
            if run_id not in self.lines:
                human = run.human_label or ""
                label = f"  {run.task} {run.algorithm_label} {human} seed {run.seed}"
                self.lines[run_id] = self.progress.add_task(
                    label, total=run.budget.env_steps, detail=""
                )
            detail = "" if success is None else f"success {success:.2f}"
            self.progress.update(self.lines[run_id], completed=env_steps, detail=detail)


def execute_shown(
    console: Console,
    runs: list[RunSpec],
    results: Path,
    executor: str,
    workers: int,
    command: list[str],
    address: str | None = None,
    options: RunOptions = RunOptions(),
) -> Outcome:
    """`runs` executed on `workers` local processes (`executor` "local"; their progress fed
    to the display through a queue) or as Ray tasks ("ray"), shown on `console`."""
    if executor == "ray":
        with RunDisplay(console, runs, updates=None) as display:
            return execute_on_ray(
                runs,
                results,
                command,
                address,
                workers,
                on_finish=display.finished,
                options=options,
            )
    with multiprocessing.get_context("spawn").Manager() as manager:
        updates = manager.Queue()
        with RunDisplay(console, runs, updates) as display:
            return execute(
                runs,
                results,
                workers,
                command,
                on_finish=display.finished,
                progress_queue=updates,
                options=options,
            )
