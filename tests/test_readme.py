"""The README's tables are the tool's output: each committed report is what `benchsuite report`
writes for the committed runs today, and each table of the README is its report's table
(`make readme` rewrites both)."""

import sys
from pathlib import Path

import pytest
from conftest import run_cli

sys.path.insert(0, str(Path(__file__).parent.parent / "baselines"))
import readme_tables

ROOT = Path(__file__).parent.parent


def _text(path: Path) -> list[str]:
    """The lines of a report.md less the plots, which `--no-plots` leaves out."""
    return [line for line in path.read_text().splitlines() if not line.startswith("![")]


@pytest.mark.parametrize("folder", sorted(readme_tables.REPORTS))
def test_a_committed_report_is_what_report_writes_today(folder, tmp_path):
    options = readme_tables.REPORTS[folder]
    out = run_cli("report", folder, *options, "--no-plots", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert _text(tmp_path / "report.md") == _text(ROOT / folder / "report" / "report.md")


def test_every_table_of_the_readme_is_its_reports_table():
    readme = (ROOT / "README.md").read_text()
    assert readme_tables.SOURCE.findall(readme), "the README quotes the bench's verdicts"
    assert readme_tables.refresh(readme) == readme, "run `make readme`"


def test_the_readme_is_one_a_newcomer_can_hold():
    """At most 200 lines; the results and their narrative are in docs/results.md."""
    assert len((ROOT / "README.md").read_text().splitlines()) <= 200
    assert len(readme_tables.SOURCE.findall((ROOT / "docs/results.md").read_text())) >= 6


@pytest.mark.parametrize("document", [d for d in readme_tables.DOCUMENTS if d != "README.md"])
def test_every_report_table_of_the_docs_is_its_reports_table(document):
    text = (ROOT / document).read_text()
    assert readme_tables.SOURCE.findall(text), f"{document} quotes no report"
    assert readme_tables.refresh(text) == text, "run `make readme`"
