"""A results folder's runs, and which of them a report may put side by side.

A report groups runs by their label (the suite's names for the algorithm and the human). One
label must stand for one resolved config, or the figures of two configs are averaged without a
word: a suite edited and run again into the same folder leaves both behind. So `mixed_labels`
finds labels whose runs differ in what the run's hash covers (spec.yaml): on one task, the
whole config; across tasks, the algorithm, the budget and the package version (a human's
config is resolved per task: its rule, a dataset's content hash). The report refuses such a
folder unless told which runs to take: those a suite plans now (`planned`), or the newest
config of each label (`keep_latest`).
"""

import json
from collections import defaultdict
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import yaml

from benchsuite.errors import BadInput
from benchsuite.files import read_json
from benchsuite.records import RunSpec, RunSummary, read_summary

SHARED_PARTS = ("algorithm", "budget", "benchsuite")
"""What every run of a label has in common, whatever its task."""
TASK_PARTS = ("human",)
"""What the runs of a label on one task have in common (resolved per task)."""


@dataclass(frozen=True)
class Run:
    """One run of a results folder: its summary.json, its spec.yaml (None if missing) and when
    it started (repro.json; the summary's file time if missing)."""

    summary: RunSummary
    spec: RunSpec | None
    started: float
    path: Path

    @property
    def label(self) -> tuple[str, str | None]:
        return self.summary.algorithm_label, self.summary.human_label

    @property
    def task(self) -> str:
        return self.summary.task

    def signature(self, parts: tuple[str, ...]) -> str:
        """The config's `parts` as canonical JSON ("" when the run has no spec.yaml)."""
        if self.spec is None:
            return ""
        return json.dumps(self.resolved(parts), sort_keys=True)

    def resolved(self, parts: tuple[str, ...]) -> dict:
        """The `parts` of what the run's result depends on (RunSpec.resolved; {} without a
        spec.yaml)."""
        if self.spec is None:
            return {}
        resolved = self.spec.resolved()
        return {part: resolved[part] for part in parts}


def load_runs(results: Path) -> list[Run]:
    if not results.is_dir():
        raise BadInput(f"{results}: no such results folder")
    read = [_read_run(path.parent) for path in sorted(results.glob("*/summary.json"))]
    runs = [run for run in read if run is not None]
    if not runs:
        raise BadInput(f"{results}: no run summaries (*/summary.json) in this folder")
    return runs


def _read_run(folder: Path) -> Run | None:
    summary = read_summary(folder)
    if summary is None:
        return None
    spec_file = folder / "spec.yaml"
    spec = (
        RunSpec.from_record(yaml.safe_load(spec_file.read_text())) if spec_file.is_file() else None
    )
    repro = read_json(folder / "repro.json") or {}
    try:
        started = datetime.strptime(repro["started"], "%Y-%m-%dT%H:%M:%S%z").timestamp()
    except (KeyError, TypeError, ValueError):
        started = (folder / "summary.json").stat().st_mtime
    return Run(summary, spec, started, folder)


def mixed_labels(runs: list[Run]) -> list[str]:
    """One line per label whose runs hold more than one config, naming the fields that differ."""
    problems = []
    for (algorithm, human), group in _by_label(runs).items():
        differ = _differing_fields(group, SHARED_PARTS)
        for task in sorted({run.task for run in group}):
            differ += _differing_fields([r for r in group if r.task == task], TASK_PARTS)
        if differ:
            name = algorithm if human is None else f"{algorithm} (human {human})"
            fields = "; ".join(dict.fromkeys(differ))
            problems.append(f"label {name} holds runs of different configs: {fields}")
    return problems


def keep_latest(runs: list[Run]) -> tuple[list[Run], list[str]]:
    """Per label, the runs of its newest config (that of its most recently started run; on
    each task, the human config of the newest run there), and a line per label with dropped
    runs."""
    kept, notes = [], []
    for (algorithm, human), group in _by_label(runs).items():
        shared = max(group, key=lambda run: run.started).signature(SHARED_PARTS)
        chosen = []
        for task in sorted({run.task for run in group}):
            on_task = [r for r in group if r.task == task and r.signature(SHARED_PARTS) == shared]
            if on_task:
                human_config = max(on_task, key=lambda run: run.started).signature(TASK_PARTS)
                chosen += [r for r in on_task if r.signature(TASK_PARTS) == human_config]
        kept_ids = {id(run) for run in chosen}
        dropped = [run for run in group if id(run) not in kept_ids]
        kept += chosen
        if dropped:
            name = algorithm if human is None else f"{algorithm} (human {human})"
            differ = "; ".join(dict.fromkeys(_differing_fields(group, SHARED_PARTS + TASK_PARTS)))
            notes.append(
                f"--latest: {name}: kept {len(chosen)} runs of its newest config, dropped "
                f"{len(dropped)} of an older one ({differ})"
            )
    return kept, notes


def choose_runs(results: Path, suite=None, latest: bool = False) -> tuple[list[Run], list[str]]:
    """The runs a report puts side by side, and notes on what it left out: all of them, unless
    a label holds runs of several configs (bad input); the runs `suite` plans now (with rounds
    of seeds, up to their most); or, with `latest`, the newest config of each label."""
    runs = load_runs(results)
    if suite is not None:
        from benchsuite.datasets.store import datasets_root, use_root
        from benchsuite.plan import plan

        rounds = suite.seed_rounds
        with use_root(datasets_root(results.parent)):  # a recorded human's datasets
            specs = plan(suite.with_seeds(rounds.max) if rounds else suite)
        runs, missing = planned(runs, [spec.run_id for spec in specs])
        if not runs:
            raise BadInput(
                f"{results}: none of the {len(specs)} runs of suite {suite.name} is here"
            )
        note = f"--suite: the {len(runs)} runs of suite {suite.name} that are here"
        if missing:
            note += f" ({missing} of the runs it plans are not here{' yet' if rounds else ''})"
        return runs, [note]
    if latest:
        return keep_latest(runs)
    problems = mixed_labels(runs)
    if problems:
        raise BadInput(
            "\n".join(
                f"{results}: {problem}; report the runs one suite plans now with --suite FILE, "
                "or the newest config of each label with --latest"
                for problem in problems
            )
        )
    return runs, []


def planned(runs: list[Run], run_ids: list[str]) -> tuple[list[Run], int]:
    """The runs among `run_ids` (what a suite plans now), and how many of those are missing."""
    wanted = set(run_ids)
    found = [run for run in runs if run.summary.run_id in wanted]
    return found, len(wanted) - len(found)


def conflicts_with_folder(specs: list[RunSpec], results: Path) -> list[str]:
    """For `run`, before it trains: the labels of the planned runs (their specs) that the
    results folder already holds with another config."""
    if not results.is_dir() or not any(results.glob("*/summary.json")):
        return []
    planned_ids = {spec.run_id for spec in specs}
    existing = [run for run in load_runs(results) if run.summary.run_id not in planned_ids]
    new = [
        Run(RunSummary.of_spec(spec, "pending"), spec, float("inf"), results / spec.run_id)
        for spec in specs
    ]
    labels = {run.label for run in new}
    together = [run for run in existing if run.label in labels] + new
    return mixed_labels(together)


def _by_label(runs: list[Run]) -> dict[tuple, list[Run]]:
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for run in runs:
        groups[run.label].append(run)
    return groups


def _differing_fields(runs: list[Run], parts: tuple[str, ...]) -> list[str]:
    """'field.path (value, value)' for each leaf of `parts` whose value differs among `runs`,
    the values in the order the runs started (the older config first)."""
    known = sorted((run for run in runs if run.spec is not None), key=lambda run: run.started)
    if len({run.signature(parts) for run in known}) < 2:
        return []
    leaves = [_leaves(run.resolved(parts)) for run in known]
    keys = sorted(set().union(*leaves))
    differ = []
    for key in keys:
        values = list(dict.fromkeys(json.dumps(leaf.get(key)) for leaf in leaves))
        if len(values) > 1:
            differ.append(f"{key} ({', '.join(values)})")
    return differ


def _leaves(value, prefix: str = "") -> dict[str, object]:
    if isinstance(value, dict):
        leaves = {}
        for key, item in value.items():
            leaves.update(_leaves(item, f"{prefix}.{key}" if prefix else str(key)))
        return leaves
    return {prefix: value}
