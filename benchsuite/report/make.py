"""A results folder's report, made and written: the runs chosen, the rounds and executions
read, the comparisons designed, report.md, report.json and the plots written to OUT."""

from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path

from benchsuite.config import Suite
from benchsuite.files import write_json, write_text
from benchsuite.report.comparisons import design
from benchsuite.report.document import build_report, default_out, to_markdown
from benchsuite.report.leaderboard import leaderboard
from benchsuite.report.logs import read_executions, read_rounds
from benchsuite.report.reference import compare_to_reference, read_reference
from benchsuite.report.runs import choose_runs, load_runs


@dataclass(frozen=True)
class Written:
    """What `make_report` wrote: the report, where, its plots and its markdown."""

    report: dict
    out: Path
    plots: list[Path]
    markdown: str


def make_report(
    results: Path,
    suite: Suite | None = None,
    latest: bool = False,
    vs: Sequence[str] = (),
    baseline: Path | None = None,
    out: Path | None = None,
    plots: bool = True,
    drawing: Callable[[str], AbstractContextManager] = lambda text: nullcontext(),
    references: Sequence[tuple[str | None, Path]] = (),
    reference_episodes: int | None = None,
) -> Written:
    """The report of the runs in `results` (those `suite` plans, or the newest config of each
    label with `latest`), comparing every other algorithm with each of `vs` (default: the
    suite's decide:), a `baseline` folder's intervals beside, and other codes' runs of the
    experiment beside (`references`: (algorithm label or None for all, folder), see
    report/reference.py; with `reference_episodes`, each label's final success on that many
    fixed goals too, from its kept evaluations); written to `out` (default:
    document.default_out). `drawing` wraps the drawing of the plots (a progress display)."""
    runs, notes = choose_runs(results, suite, latest)
    rounds = read_rounds(results)
    algorithms = sorted({run.summary.algorithm_label for run in runs})
    planned = design(list(vs), suite, rounds, algorithms)
    baseline_rows = None
    if baseline:
        baseline_rows = leaderboard([run.summary for run in load_runs(baseline)])
    report = build_report(
        results, runs, planned, rounds, baseline_rows, notes, read_executions(results)
    )
    if references:
        report["references"] = [
            compare_to_reference(read_reference(folder), runs, algorithm, reference_episodes)
            for algorithm, folder in references
        ]
    out = out or default_out(results)
    drawn = []
    if plots:
        from benchsuite.report.plots import write_plots

        with drawing(f"drawing the plots into {out}"):
            drawn = write_plots(out, runs, report)
    markdown = to_markdown(report, [p.name for p in drawn])
    write_text(out / "report.md", markdown)
    write_json(out / "report.json", report)
    return Written(report, out, drawn, markdown)
