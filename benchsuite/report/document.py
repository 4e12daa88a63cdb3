"""A report of a results folder as data (report.json, `--format json`) and as report.md: the
leaderboard, the paired comparisons and their verdicts, the per-task table, the human's share
of the steps early and late in training, the rounds of seeds, and the plots."""

import subprocess
from collections.abc import Sequence
from pathlib import Path

from benchsuite.config import Comparison
from benchsuite.records import RunSummary
from benchsuite.report.comparisons import compare
from benchsuite.report.leaderboard import (
    COLUMNS,
    compare_to_baseline,
    formatted,
    human_share,
    leaderboard,
    per_task,
    ranking_by_human,
    shown_columns,
)
from benchsuite.report.runs import Run
from benchsuite.report.stats import fewest_pairs


def build_report(
    results: Path,
    runs: list[Run],
    comparisons: list[Comparison],
    alpha: float,
    looks: int,
    rounds: dict | None = None,
    baseline: list[dict] | None = None,
    notes: Sequence[str] = (),
    executions: Sequence[dict] = (),
) -> dict:
    summaries = [run.summary for run in runs]
    rows = leaderboard(summaries)
    if baseline is not None:
        compare_to_baseline(rows, baseline)
    entries, correction = (
        compare(summaries, comparisons, alpha, looks) if comparisons else ([], None)
    )
    done = [s for s in summaries if s.status == "done"]
    return {
        "title": _title(results, summaries),
        "results": str(results),
        "suite": summaries[0].suite,
        "runs": len(summaries),
        "tasks": sorted({s.task for s in summaries}),
        "seeds": sorted({s.seed for s in done}),
        "humans": _humans(runs),
        "leaderboard": rows,
        "comparisons": entries,
        "correction": correction,
        "per_task": per_task(summaries),
        "human_share": human_share(summaries),
        "return_to_first_success": any(
            ((run.spec or {}).get("budget") or {}).get("eval_until_success") for run in runs
        ),
        "rounds": rounds,
        "executions": list(executions),
        "notes": list(notes),
    }


def default_out(results: Path) -> Path:
    """RESULTS/report, unless the results folder is committed to git (a baseline): then
    results/reports/NAME, so that reporting on a baseline changes none of its files."""
    try:
        tracked = subprocess.run(
            ["git", "ls-files", "--", "."],
            cwd=results,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        tracked = ""
    return Path("results") / "reports" / results.resolve().name if tracked else results / "report"


def _humans(runs: list[Run]) -> list[str]:
    """Each human of the runs, named and described from its resolved config."""
    described = {}
    for run in runs:
        human, label = (run.spec or {}).get("human"), run.summary.human
        if not human or label is None:
            continue
        if human.get("model") == "simulated":
            text = f"simulated, epsilon {human.get('epsilon')}, kappa {human.get('kappa')}"
        else:
            text = f"{human.get('model')} {human.get('dataset')}"
        described[label] = f"{label} ({text})"
    return [described[label] for label in sorted(described)]


def _title(results: Path, summaries: list[RunSummary]) -> str:
    seeds = len({s.seed for s in summaries})
    tasks = sorted({s.task for s in summaries})
    return (
        f"{results.name}: {len(summaries)} runs, {len(tasks)} tasks ({', '.join(tasks)}), "
        f"{seeds} seeds; IQM of final success over runs x tasks, 95% stratified bootstrap"
    )


def describe_correction(correction: dict) -> str:
    looks = correction["looks"]
    count = correction["comparisons"]
    spread = f"{count} comparison{'s' if count != 1 else ''}" + (
        f" x {looks} looks (rounds of seeds)" if looks > 1 else ""
    )
    return (
        f"family-wise error rate {correction['alpha']:g}, Bonferroni over {spread}: each "
        f"interval at {100 * correction['level']:.4g}%; better / worse: the interval of the "
        f"difference excludes 0 and at least {fewest_pairs(correction['level'])} (task, seed) "
        "pairs differ (with fewer, no sign-flip test can decide at this level)"
    )


def describe_rounds(rounds: dict) -> str:
    counts = " -> ".join(str(r["seeds"]) for r in rounds["rounds"]) or "none yet"
    return f"rounds of seeds: {counts} seeds per cell; {rounds['stopped']}"


def describe_execution(execution: dict) -> str:
    """A `run` command's execution: its runs' wall time over workers x wall time."""
    return (
        f"{execution['runs']} runs on {execution['workers']} workers in "
        f"{execution['wall_s']:,.0f} s, their wall times {execution['run_wall_s']:,.0f} s: "
        f"parallel efficiency {execution['parallel_efficiency']:.2f}"
    )


def signed(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def comparison_cells(entry: dict) -> dict[str, str]:
    """A comparison's figures as text."""
    best = []
    for side in ("algorithm", "vs"):
        if isinstance(entry[side], list) and entry[f"{side}_best"] is not None:
            best.append(f"{side}: {entry[f'{side}_best']}")
    interval = (
        "-"
        if entry["diff"] is None
        else f"{signed(entry['diff'])} [{signed(entry['diff_low'])}, {signed(entry['diff_high'])}]"
    )
    prob = (
        "-"
        if entry["prob_improvement"] is None
        else f"{entry['prob_improvement']:.2f} [{entry['prob_low']:.2f}, {entry['prob_high']:.2f}]"
    )
    return {
        "comparison": entry["name"] + (f" ({entry['human']})" if entry["human"] else ""),
        "best": ", ".join(best) or "-",
        "diff": interval,
        "prob": prob,
        "prob_point": prob.split(" ")[0],
        "verdict": entry["verdict"] + (f" ({entry['why']})" if entry.get("why") else ""),
        "seeds": str(entry["seeds"]),
        "seeds_needed": "-" if entry["seeds_needed"] is None else str(entry["seeds_needed"]),
    }


COMPARISON_HEADERS = {
    "comparison": "comparison",
    "best": "best of a group",
    "diff": "IQM difference [interval]",
    "prob": "P(X > Y) [interval]",
    "verdict": "verdict",
    "seeds": "seeds",
    "seeds_needed": "seeds needed (estimate)",
}


def to_markdown(report: dict, plots: list[str]) -> str:
    rows = report["leaderboard"]
    keys = shown_columns(rows)
    text = f"# {report['title']}\n\n"
    if report["humans"]:
        text += "Humans: " + "; ".join(report["humans"]) + ".\n\n"
    for note in report["notes"]:
        text += f"- {note}\n"
    text += _table(
        [_header(k, report) for k in keys], [[formatted(row, key) for key in keys] for row in rows]
    )
    ranking = ranking_by_human(rows)
    if ranking:
        text += "\n## Ranking by human (IQM of final success, rank, S)\n\n" + _table(*ranking)
    if report["comparisons"]:
        text += "\n## Paired comparisons\n\n" + describe_correction(report["correction"]) + ".\n\n"
        cells = [comparison_cells(entry) for entry in report["comparisons"]]
        columns = [
            k for k in COMPARISON_HEADERS if k != "best" or any(c["best"] != "-" for c in cells)
        ]
        text += _table(
            [COMPARISON_HEADERS[k] for k in columns], [[c[k] for k in columns] for c in cells]
        )
    if report["rounds"]:
        text += "\n" + describe_rounds(report["rounds"]) + ".\n"
    if report["executions"]:
        text += (
            "\nExecutions (`run` commands, oldest first): "
            + "; ".join(describe_execution(execution) for execution in report["executions"])
            + ".\n"
        )
    text += "\n## Final success per task\n\n"
    text += "Mean over the seeds, and each seed's value in seed order.\n\n"
    text += _task_table(report["per_task"], _success_cell)
    if report["human_share"]:
        text += (
            "\n## The human's share of the steps\n\nFirst fifth of training -> last fifth, mean "
            "over the seeds (each seed in seed order).\n\n"
        )
        text += _task_table(report["human_share"], _share_cell)
    text += "\n" + "".join(f"![{Path(p).stem}]({p})\n" for p in plots)
    return text


def _header(key: str, report: dict) -> str:
    if key == "mean_return" and report["return_to_first_success"]:
        return "return (to first success)"
    return COLUMNS.get(key, key)


def _row_name(entry: dict) -> str:
    return entry["algorithm"] + (f" / {entry['human']}" if entry["human"] else "")


def _success_cell(entry: dict) -> str:
    values = ", ".join(f"{value:.1f}" for value in entry["values"])
    return f"{entry['mean']:.2f} ({values})"


def _share_cell(entry: dict) -> str:
    seeds = ", ".join(
        f"{first:.2f} -> {last:.2f}"
        for first, last in zip(
            entry["first_fifth_by_seed"], entry["last_fifth_by_seed"], strict=True
        )
    )
    return f"{entry['first_fifth']:.2f} -> {entry['last_fifth']:.2f} ({seeds})"


def _task_table(entries: list[dict], cell) -> str:
    """One row per algorithm (and human), one column per task, `cell` of each entry."""
    tasks = sorted({entry["task"] for entry in entries})
    names = list(dict.fromkeys(_row_name(entry) for entry in entries))
    cells = {(_row_name(entry), entry["task"]): entry for entry in entries}
    lines = [
        [name, *(cell(cells[name, task]) if (name, task) in cells else "-" for task in tasks)]
        for name in names
    ]
    return _table(["algorithm", *tasks], lines)


def _table(header: list[str], lines: list[list[str]]) -> str:
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(rows) + "\n"
