"""A report of a results folder as data (report.json, `--format json`) and as report.md: the
leaderboard, the paired comparisons and their verdicts, the per-task table, the intervention
rate early and late in training, where the run time went, the rounds of seeds, and the
plots."""

import math
import subprocess
from collections.abc import Sequence
from pathlib import Path

from benchsuite.records import RunSummary
from benchsuite.report.comparisons import Design, compare
from benchsuite.report.leaderboard import (
    COLUMNS,
    compare_to_baseline,
    formatted,
    intervention_rate,
    leaderboard,
    per_task,
    ranking_by_human,
    shown_columns,
    time_split,
)
from benchsuite.report.runs import Run


def build_report(
    results: Path,
    runs: list[Run],
    design: Design,
    rounds: dict | None = None,
    baseline: list[dict] | None = None,
    notes: Sequence[str] = (),
    executions: Sequence[dict] = (),
) -> dict:
    summaries = [run.summary for run in runs]
    rows = leaderboard(summaries)
    if baseline is not None:
        compare_to_baseline(rows, baseline)
    entries, correction = compare(summaries, design) if design.comparisons else ([], None)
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
        "intervention_rate": intervention_rate(summaries),
        "time_split": time_split(summaries),
        "return_to_first_success": any(
            run.spec.budget.eval_until_success for run in runs if run.spec
        ),
        "rounds": rounds,
        "executions": list(executions),
        "notes": [*notes, *screening_notes(entries, summaries)],
    }


def screening_notes(entries: list[dict], summaries: list[RunSummary]) -> list[str]:
    """Where some labels have more seeds than others (finalists of a screen, say): their
    comparisons reuse the seeds the others ran, which may be those that chose them."""
    seeds: dict[str, set[int]] = {}
    for summary in summaries:
        if summary.status == "done":
            seeds.setdefault(summary.algorithm_label, set()).add(summary.seed)
    if not entries or len({len(found) for found in seeds.values()}) < 2:
        return []
    fewest = min(seeds.values(), key=len)
    more = sorted(label for label, found in seeds.items() if len(found) > len(fewest))
    return [
        f"{', '.join(more)} ran more seeds than the other labels ({len(fewest)}): where they "
        "were chosen on those seeds (a screen), their comparisons reuse the seeds that chose "
        "them and are not an independent confirmation"
    ]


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
        human, label = run.spec.human_config if run.spec else None, run.summary.human_label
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
    """How the verdicts were reached, in a few sentences."""
    count = correction["comparisons"]
    looks = correction["looks"]
    text = (
        f"Verdicts by the {correction['test']} (two-sided), with Holm's step-down over "
        f"{count} comparison{'s' if count != 1 else ''} at family-wise alpha "
        f"{correction['alpha']:g}"
    )
    if looks > 1:
        spent = ", ".join(f"{alpha:.2g}" for alpha in correction["look_alphas"])
        text += f", spent over {looks} looks {correction['spending']}-type ({spent})"
    text += ". Better or worse: its Holm p is at most the look's alpha."
    if correction["delta"] is not None:
        text += (
            f" Equivalent: the difference lies within +-{correction['delta']:g}, by two "
            "one-sided tests held the same way."
        )
    return text + (
        " Unresolved: these seeds cannot tell the two apart at this level. Each interval is"
        " the test's, inverted, and simultaneous over its look's comparisons."
    )


def describe_rounds(rounds: dict) -> str:
    """The rounds `run` took and why it stopped, as it recorded them (a rounds.json written
    before plans were recorded holds the verdicts of the rule of its day: the report's own
    comparisons above are decided anew)."""
    counts = " -> ".join(str(r["seeds"]) for r in rounds["rounds"]) or "none yet"
    text = f"rounds of seeds: {counts} seeds per cell; {rounds['stopped']}"
    if "plan" not in rounds:
        text += " (as recorded by an earlier version, under its verdict rule)"
    return text


def describe_execution(execution: dict) -> str:
    """A `run` command's execution: its runs' wall time over workers x wall time."""
    return (
        f"{execution['runs']} runs on {execution['workers']} workers in "
        f"{execution['wall_s']:,.0f} s, their wall times {execution['run_wall_s']:,.0f} s: "
        f"parallel efficiency {execution['parallel_efficiency']:.2f}"
    )


def signed(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def _interval_text(value: float | None, low: float | None, high: float | None) -> str:
    return "-" if value is None else f"{signed(value)} [{signed(low)}, {signed(high)}]"


def _p_text(entry: dict) -> str:
    if entry["p_value"] is None:
        return "-"
    text = f"{entry['p_value']:.3g}"
    return text if entry["p_exact"] else f"{text} +- {entry['p_error']:.1g}"


def comparison_cells(entry: dict) -> dict[str, str]:
    """A comparison's figures as text."""
    best = []
    for side in ("algorithm", "vs"):
        if isinstance(entry[side], list) and entry[f"{side}_best"] is not None:
            best.append(f"{side}: {entry[f'{side}_best']}")
    prob = (
        "-"
        if entry["prob_improvement"] is None
        else f"{entry['prob_improvement']:.2f} [{entry['prob_low']:.2f}, {entry['prob_high']:.2f}]"
    )
    return {
        "comparison": entry["name"] + (f" ({entry['human']})" if entry["human"] else ""),
        "best": ", ".join(best) or "-",
        "diff": _interval_text(entry["diff"], entry["diff_low"], entry["diff_high"]),
        "level": "-"
        if entry["interval_level"] is None
        else f"{100 * entry['interval_level']:.4g}%",
        "p": _p_text(entry),
        "p_adjusted": "-" if entry["p_adjusted"] is None else f"{entry['p_adjusted']:.3g}",
        "look": str(entry["look"]),
        "verdict": entry["verdict"] + (f" ({entry['why']})" if entry.get("why") else ""),
        "seeds": str(entry["seeds"]),
        "seeds_needed": "-" if entry["seeds_needed"] is None else str(entry["seeds_needed"]),
        "iqm": _interval_text(entry["iqm_diff"], entry["iqm_low"], entry["iqm_high"]),
        "prob": prob,
    }


def comparison_headers(entries: list[dict], correction: dict, short: bool = False) -> dict:
    """The comparisons' column headers, each interval's level in its header (a `level`
    column where the rows' levels differ), and the columns worth showing."""
    levels = {entry["interval_level"] for entry in entries if entry["interval_level"]}
    level = f"{100 * levels.pop():.4g}%" if len(levels) == 1 else "its level"
    planned = correction["delta"]
    target = f"delta {planned:g}" if planned is not None else "the observed difference"
    power = f"{100 * correction['power']:.0f}%"
    headers = {
        "comparison": "comparison",
        "best": "best of a group",
        "diff": f"mean diff [{level}]" if short else f"mean difference [{level} interval]",
        "level": "level",
        "p": "p" if short else "p (exact)",
        "p_adjusted": "Holm p",
        "look": "look",
        "verdict": "verdict",
        "seeds": "n" if short else "seeds",
        "seeds_needed": "need" if short else f"seeds for {power} power at {target}",
        "iqm": "IQM difference [95% bootstrap]",
        "prob": "P(X > Y), unpaired [95% bootstrap]",
    }
    cells = [comparison_cells(entry) for entry in entries]
    drop = set()
    if all(c["best"] == "-" for c in cells):
        drop.add("best")
    if len(levels) <= 1:
        drop.add("level")
    if correction["looks"] == 1:
        drop.add("look")
    if short:
        drop |= {"best", "p_adjusted", "iqm", "prob", "level"}
    return {key: header for key, header in headers.items() if key not in drop}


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
        text += "\n## Paired comparisons\n\n" + describe_correction(report["correction"]) + "\n\n"
        headers = comparison_headers(report["comparisons"], report["correction"])
        cells = [comparison_cells(entry) for entry in report["comparisons"]]
        text += _table(list(headers.values()), [[c[k] for k in headers] for c in cells])
    if report["rounds"]:
        text += "\n" + describe_rounds(report["rounds"]) + ".\n"
    if report["executions"]:
        text += (
            "\nExecutions (`run` commands, oldest first): "
            + "; ".join(describe_execution(execution) for execution in report["executions"])
            + ".\n"
        )
    if report.get("references"):
        text += describe_references(report["references"])
    text += "\n## Final success per task\n\n"
    text += "Mean over the seeds, and each seed's value in seed order.\n\n"
    text += _task_table(report["per_task"], _success_cell)
    if report["intervention_rate"]:
        text += (
            "\n## The intervention rate\n\nThe share of steps in human control, first fifth of "
            "training -> last fifth, mean over the seeds (each seed in seed order).\n\n"
        )
        text += _task_table(report["intervention_rate"], _share_cell)
    if report.get("time_split"):
        text += "\n## Where the run time went\n\n" + _time_table(report["time_split"])
    text += "\n" + "".join(f"![{Path(p).stem}]({p})\n" for p in plots)
    return text


def describe_references(comparisons: list[dict]) -> str:
    """The section of other codes' runs, one table: each reference's row, then the rows of
    the runs beside it. Each row: its mean success at the references' evaluation points, its
    final success per seed with a 95% t interval, and the p of the exact unpaired test
    against its reference."""
    names = ", ".join(comparison["name"] for comparison in comparisons)
    folders = ", ".join(f"`{comparison['folder']}`" for comparison in comparisons)
    text = (
        f"\n## Reference: {names}\n\n"
        f"From {folders} (each README.md has the provenance). Final success: the mean over "
        "seeds and its 95% Student-t interval; p: the exact unpaired permutation test of the "
        "final success against the reference's above it, two-sided. Above 0.05 the two cannot "
        "be told apart at these seeds.\n\n"
    )
    env_steps = sorted({step for comparison in comparisons for step in comparison["env_steps"]})
    header = [
        "code", "seeds", *(f"success at {step:,}" for step in env_steps), "final per seed",
        "final [95% t]", "p", "in its interval", "psi (last interval)",
        "success with the human (train)",
    ]  # fmt: skip
    lines = [
        _reference_row(row, comparison["env_steps"], env_steps)
        for comparison in comparisons
        for row in [comparison["reference"], *comparison["rows"]]
    ]
    sizes = sorted(
        {
            (len(row["seeds"]), len(comparison["reference"]["seeds"]))
            for comparison in comparisons
            for row in comparison["rows"]
            if row["p_value"] is not None  # a side of one seed gets no test
        }
    )
    smallest = ", ".join(
        f"{2 / math.comb(ours + theirs, theirs):.2g} at {ours} and {theirs} seeds"
        for ours, theirs in sizes
    )
    episodes = comparisons[0]["episodes"]  # one --reference-episodes for all
    first_goals = (
        f' A row ending "first {episodes} goals" is the runs above it on their first '
        f"{episodes} fixed goals, from their kept evaluations (evaluate-N.json): a final "
        "evaluation of more goals than the curve's last point."
        if episodes
        else ""
    )
    legend = (
        "\nin its interval: the mean lies in the reference's interval; psi (last interval): "
        "the intervention rate over the last interval's steps; success with the human "
        "(train): the training episodes' success, the human in the loop, last interval (mean "
        "over the seeds that recorded it). The "
        "smallest p the test can give is 2 / C(n + m, n)"
        + (f": {smallest}" if smallest else "")
        + "."
        + first_goals
        + "\n"
    )
    return text + _table(header, lines) + legend


def _reference_row(row: dict, its_steps: list[int], env_steps: list[int]) -> list[str]:
    at = dict(zip(its_steps, row["success_at"], strict=True))
    p_value = row.get("p_value")
    interval = (
        "" if row["final_low"] is None else f" [{row['final_low']:.2f}, {row['final_high']:.2f}]"
    )
    return [
        row["name"],
        ", ".join(map(str, row["seeds"])),
        *("-" if at.get(step) is None else f"{at[step]:.2f}" for step in env_steps),
        seed_values(row["final"]),
        f"{row['final_mean']:.2f}{interval}",
        "-" if p_value is None else f"{p_value:.2f}",
        {None: "-", True: "yes", False: "no"}[row.get("within")],
        "-" if row["intervention_rate"] is None else f"{row['intervention_rate']:.3f}",
        "-" if row["train_success"] is None else f"{row['train_success']:.2f}",
    ]


def _header(key: str, report: dict) -> str:
    if key == "mean_return" and report["return_to_first_success"]:
        return "return (to first success)"
    return COLUMNS.get(key, key)


def _row_name(entry: dict) -> str:
    return entry["algorithm"] + (f" / {entry['human']}" if entry["human"] else "")


def seed_values(values: Sequence[float]) -> str:
    """Each seed's success, to one decimal where all are tenths (10 episodes), else to two
    (0.32 of 50 episodes must not read 0.3)."""
    decimals = 1 if all(math.isclose(value * 10, round(value * 10)) for value in values) else 2
    return ", ".join(f"{value:.{decimals}f}" for value in values)


def _success_cell(entry: dict) -> str:
    return f"{entry['mean']:.2f} ({seed_values(entry['values'])})"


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


def _time_table(entries: list[dict]) -> str:
    """The finished runs' wall time per algorithm (and human): seconds, share of the whole,
    and each part's share of the algorithm's own, then all of them together."""
    parts = list(dict.fromkeys(part for entry in entries for part in entry["parts"]))
    total = sum(entry["seconds"] for entry in entries)
    lines = [
        [
            _row_name(entry),
            str(entry["runs"]),
            f"{entry['seconds']:,.0f}",
            f"{entry['share_of_all']:.2f}",
            *(f"{entry['parts'].get(part, 0.0):.2f}" for part in parts),
        ]
        for entry in entries
    ]
    overall = [
        sum(entry["parts"].get(part, 0.0) * entry["seconds"] for entry in entries) / total
        for part in parts
    ]
    runs = sum(entry["runs"] for entry in entries)
    lines.append(["all", str(runs), f"{total:,.0f}", "1.00", *(f"{s:.2f}" for s in overall)])
    return _table(["algorithm", "runs", "run time (s)", "share of all", *parts], lines)


def _table(header: list[str], lines: list[list[str]]) -> str:
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(rows) + "\n"
