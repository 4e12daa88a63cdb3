"""A report in the terminal (rich), within the console's width: short headers with a legend
below, the optional columns dropped last-first where the console is narrow, no name cut
short; and the leaderboard as CSV."""

import csv
import io

from rich import box
from rich.console import Console
from rich.table import Table

from benchsuite.report.document import (
    comparison_cells,
    comparison_headers,
    describe_correction,
    describe_rounds,
)
from benchsuite.report.leaderboard import SHORT, formatted, ranking_by_human


def print_report(console: Console, report: dict) -> None:
    rows = report["leaderboard"]
    console.print(report["title"], highlight=False)
    for note in report["notes"]:
        console.print(note, highlight=False)
    keys = [key for key in SHORT if key in rows[0] and (key != "human" or _has_human(rows))]
    keys += [key for key in rows[0] if key.endswith("baseline")]
    cells = [[formatted(row, key) for key in keys] for row in rows]
    headers = [SHORT.get(key, (_baseline_header(key), None))[0] for key in keys]
    keep = list(range(len(keys)))
    while True:  # drop columns from the right until the table fits, never the name or IQM
        table = _table([headers[i] for i in keep], [[line[i] for i in keep] for line in cells])
        needed = console.measure(table, options=console.options.update(width=10_000)).maximum
        if needed <= console.width or len(keep) <= 2 + _has_human(rows):
            break
        keep.pop()
    console.print(table)
    legend = [SHORT[keys[i]] for i in keep if SHORT.get(keys[i], (None, None))[1]]
    if report.get("return_to_first_success"):
        legend = [(s, f"{m}, to the first success" if s == "return" else m) for s, m in legend]
    console.print("; ".join(f"{short}: {meaning}" for short, meaning in legend), highlight=False)
    ranking = ranking_by_human(rows)
    if ranking:
        console.print("ranking by human: IQM of final success (rank), S", highlight=False)
        console.print(_table(*ranking))
    if report["comparisons"]:
        console.print(comparisons_table(report["comparisons"], report["correction"]))
        console.print(describe_correction(report["correction"]), highlight=False)
        console.print(_need_legend(report["correction"]), highlight=False)
        for entry in report["comparisons"]:
            best = [
                f"{side} {entry[f'{side}_best']}"
                for side in ("algorithm", "vs")
                if isinstance(entry[side], list) and entry[f"{side}_best"]
            ]
            if best:
                console.print(f"{entry['name']}: best {', '.join(best)}", highlight=False)
    if report["rounds"]:
        console.print(describe_rounds(report["rounds"]), highlight=False)
    below = [row["algorithm"] for row in rows if row.get("below_baseline")]
    if below:
        console.print(
            "[bold red]below the baseline[/] (the new 95% interval lies entirely under the "
            f"baseline's): {', '.join(below)}"
        )


def comparisons_table(entries: list[dict], correction: dict) -> Table:
    """The comparisons, one line each (the comparison's name may wrap, nothing is cut)."""
    headers = comparison_headers(entries, correction, short=True)
    cells = [comparison_cells(entry) for entry in entries]
    lines = [[cell[name] for name in headers] for cell in cells]
    return _table(list(headers.values()), lines, wrap_first=True)


def seeds_table(planned: list[dict], most: int) -> Table:
    """A suite's seeds planned from a pilot, one line per comparison; `most`: the seeds per
    cell the suite runs at most."""
    headers = ["comparison", "pilot n", "mean diff", "spread", "against", "need", "most"]
    lines = [
        [
            row["name"] + (f" ({row['human']})" if row["human"] else ""),
            str(row["pilot_seeds"]),
            "-" if row["diff"] is None else f"{row['diff']:+.2f}",
            "-" if row.get("spread") is None else f"{row['spread']:.2f}",
            row.get("against", "-"),
            "-" if row["seeds_needed"] is None else str(row["seeds_needed"]),
            str(most),
        ]
        for row in planned
    ]
    return _table(headers, lines, wrap_first=True)


def evaluation_size_table(rows: list[dict]) -> Table:
    """`evaluation-size`: per pair of labels and human, the split and the two sizes."""
    columns = {
        "tasks": "tasks", "seeds": "seeds", "episodes": "played", "seed_sd": "sd seed",
        "goal_sd": "sd goal", "interaction_sd": "sd seed x goal", "final_episodes": "episodes",
        "best_episodes": "best", "spread_today": "spread", "spread_best": "at best",
        "seeds_today": "seeds needed", "seeds_best": "at best", "cpu_best_vs_today": "cpu",
        "curve_evaluation_share": "curve", "replayed": "replayed",
    }  # fmt: skip
    lines = []
    for row in rows:
        cells = {key: formatted(row, key) for key in columns}
        if row["best_capped"]:
            cells["best_episodes"] = f">={row['best_episodes']}"
        human = f" ({row['human']})" if row["human"] else ""
        lines.append([row["pair"] + human, *cells.values()])
    return _table(["pair", *columns.values()], lines, wrap_first=True)


def _need_legend(correction: dict) -> str:
    target = correction["delta"]
    against = f"a difference of delta {target:g}" if target is not None else "the observed one"
    return (
        f"p: the exact test's; need: seeds per cell for {100 * correction['power']:.0f}% power "
        f"against {against}"
    )


def _has_human(rows: list[dict]) -> bool:
    return any(row["human"] for row in rows)


def _baseline_header(key: str) -> str:
    return {"baseline": "baseline", "below_baseline": "vs base"}.get(key, key)


def _table(headers: list[str], lines: list[list[str]], wrap_first: bool = False) -> Table:
    table = Table(box=box.SIMPLE_HEAD, pad_edge=False, padding=(0, 1))
    for index, header in enumerate(headers):
        left = index == 0 or header == "human"
        table.add_column(
            header,
            justify="left" if left else "right",
            no_wrap=not (wrap_first and index == 0),
            overflow="fold",
        )
    for line in lines:
        table.add_row(*line)
    return table


def leaderboard_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()
