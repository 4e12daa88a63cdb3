"""The logs a suite's results folder holds beside its runs: rounds.json (the rounds of seeds,
their verdicts and why they stopped; runner.rounds writes it) and executions.jsonl (one line
per `run` command; runner.execute appends it). The report reads both."""

from pathlib import Path

from benchsuite.files import read_json, read_json_lines

ROUNDS_FILE = "rounds.json"

EXECUTIONS_FILE = "executions.jsonl"
"""Each `run` command's execution in a suite's results folder: one line per command (per round
of seeds), kept across resumptions."""


def read_rounds(results: Path) -> dict | None:
    return read_json(results / ROUNDS_FILE)


def read_executions(results: Path) -> list[dict]:
    return read_json_lines(results / EXECUTIONS_FILE)
