"""Every `benchsuite run` command the docs show on a shipped suite plans without error.

A reader copies these commands; a suite or a rule that changed under one (say, a design that
can no longer decide) must fail here, not in the reader's shell. Each is planned with
`--dry-run` into a temporary results folder; nothing trains."""

import re
import shlex
from pathlib import Path

import pytest

from benchsuite.cli import build_parser

ROOT = Path(__file__).parent.parent
DOCUMENTS = [
    "README.md",
    "suites/README.md",
    "baselines/README.md",
    *sorted(f"docs/{path.name}" for path in (ROOT / "docs").glob("*.md")),
]
CODE_SPAN = re.compile(r"`(benchsuite\s+run\s[^`]*)`")
PLACEHOLDER = re.compile(r"\b(SUITE|NAME|PATH)\b|my_algo|\[--")


def _indented_commands(text: str) -> list[str]:
    """The indented `benchsuite run` lines, each joined with the lines that continue it (a
    trailing backslash, or a quote left open)."""
    commands, lines = [], text.splitlines()
    for number, line in enumerate(lines):
        if not (line.startswith("    ") and line.strip().startswith("benchsuite run ")):
            continue
        command = line.split(" # ")[0].strip()
        following = number + 1
        while command.endswith("\\") or command.count("'") % 2:
            command = command.removesuffix("\\") + " " + lines[following].split(" # ")[0].strip()
            following += 1
        commands.append(command)
    return commands


def doc_commands() -> list[tuple[str, str]]:
    """(document, command) for each `benchsuite run` command on a shipped suite file."""
    found = []
    for document in DOCUMENTS:
        text = (ROOT / document).read_text()
        spans = [" ".join(span.split()) for span in CODE_SPAN.findall(text)]
        for command in _indented_commands(text) + spans:
            if not PLACEHOLDER.search(command):
                found.append((document, command))
    return found


COMMANDS = doc_commands()


def test_the_docs_show_run_commands():
    assert len(COMMANDS) >= 10


@pytest.mark.parametrize(
    ("document", "command"),
    COMMANDS,
    ids=[f"{document}:{number}" for number, (document, _) in enumerate(COMMANDS)],
)
def test_a_documented_run_command_plans(document, command, tmp_path, capsys):
    argv = shlex.split(command)[1:]
    if "--results" in argv:  # keep the reader's folder out of it
        del argv[argv.index("--results") : argv.index("--results") + 2]
    suite = ROOT / argv[1]
    assert suite.is_file(), f"{document}: {command}: no such suite"
    argv[1] = str(suite)
    args = build_parser().parse_args([*argv, "--results", str(tmp_path), "--dry-run"])
    assert args.handler(args) == 0, f"{document}: {command}\n{capsys.readouterr().out}"
