"""Rewrites the committed reports, and the tables of the README and the docs (DOCUMENTS),
from the committed runs: `make readme`.

Each committed results folder's report/ is what `benchsuite report FOLDER OPTIONS --out
FOLDER/report` writes (REPORTS gives the options). Each such table of a DOCUMENTS file sits
under a line
`<!-- from REPORT.md: SECTION -->`; the table below every such line is replaced by the table
of that section of that report.md (the first table under the heading that starts with
SECTION; `leaderboard` is the report's first table). tests/test_readme.py checks that
running it changes nothing."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = re.compile(r"<!-- from (\S+): (.+?) -->")
REPORTS = {
    "baselines/bench": [],
    "baselines/bench-fresh-seeds": [],
    "baselines/task-pilot": [],
    "baselines/paper-replication": ["--vs", "pvp"],
    "baselines/metadrive-replication": ["--vs", "pvp"],
    "baselines/metadrive": ["--vs", "pvp"],
    "baselines/metadrive-pvp4real-checkpoint": [
        *("--reference", "pvp4real=baselines/external/pvp4real"),
        *("--reference", "hg_dagger=baselines/external/pvp4real-hg-dagger"),
        *("--reference", "bc=baselines/external/pvp4real-bc"),
    ],
    "baselines/metadrive-pvp4real": ["--suite", "suites/metadrive-pvp4real.yaml"],
    "baselines/metadrive-pvp4real-one-difference": [
        *("--reference", "hg_dagger=baselines/external/pvp4real-hg-dagger"),
        *("--reference-episodes", "50"),
    ],
    "baselines/metadrive-driver-tolerance": [],
    "baselines/metadrive-pvp4real-authors-driver": [
        *("--reference", "pvp4real*=baselines/external/pvp4real"),
        *("--reference", "hg_dagger=baselines/external/pvp4real-hg-dagger"),
        *("--reference", "bc=baselines/external/pvp4real-bc"),
        *("--reference-episodes", "50"),
    ],
    "baselines/pvp-forms": ["--vs", "pvp4real_bc20"],
    "baselines/default-pvp": [],
    "baselines/imitation-refits": [],
    "baselines/human-tolerance": [],
    "baselines/precision": [],
}
"""Each committed results folder and the options its report/ is written with."""
DOCUMENTS = [
    "README.md",
    "docs/results.md",
    "docs/algorithms.md",
    "docs/suites.md",
    "docs/tasks.md",
]
"""The files whose tables come from the reports."""


def report_tables(report: Path) -> dict[str, list[str]]:
    """The first table under each `## ` heading of a report.md, keyed by the heading's
    text; the table under the title is `leaderboard`."""
    tables: dict[str, list[str]] = {}
    section, table = "leaderboard", []
    for line in [*report.read_text().splitlines(), ""]:
        if line.startswith("## "):
            section = line[3:].strip()
        if line.startswith("|"):
            table.append(line)
        elif table:
            tables.setdefault(section, table)
            table = []
    return tables


def section_table(tables: dict[str, list[str]], section: str, report: Path) -> list[str]:
    found = [rows for heading, rows in tables.items() if heading.startswith(section)]
    if not found:
        raise SystemExit(
            f"{report}: no table under a heading starting {section!r}; "
            f"headings: {', '.join(tables)}"
        )
    return found[0]


def refresh(readme: str, root: Path = ROOT) -> str:
    """README text with each table under a source line replaced by its report's table."""
    lines, out, i = readme.splitlines(), [], 0
    while i < len(lines):
        out.append(lines[i])
        match = SOURCE.fullmatch(lines[i].strip())
        i += 1
        if not match:
            continue
        report = root / match.group(1)
        out.extend(section_table(report_tables(report), match.group(2), report))
        while i < len(lines) and lines[i].startswith("|"):
            i += 1
    return "\n".join(out) + "\n"


def write_reports() -> None:
    benchsuite = Path(sys.executable).parent / "benchsuite"
    for folder, options in REPORTS.items():
        command = [str(benchsuite), "report", folder, *options, "--out", f"{folder}/report"]
        print(" ".join(command[1:]), file=sys.stderr)
        subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


if __name__ == "__main__":
    write_reports()
    for document in DOCUMENTS:
        path = ROOT / document
        before = path.read_text()
        after = refresh(before)
        path.write_text(after)
        print(f"{path}: {'rewritten' if after != before else 'unchanged'}", file=sys.stderr)
