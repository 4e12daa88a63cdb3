"""`study run` (run or resume an Optuna study) and `study show` (its state)."""

import argparse
import json
import sys
from pathlib import Path

from benchsuite.cli.datasets import ensure_datasets
from benchsuite.cli.flags import (
    command,
    device_flag,
    group,
    json_flag,
    positive_int,
    results_flag,
    set_flag,
    tensorboard_flag,
)
from benchsuite.cli.render import console
from benchsuite.devices import resolve_device


def cmd_study_run(args: argparse.Namespace) -> int:

    from benchsuite.datasets.store import datasets_root, use_root
    from benchsuite.studies.config import load_study

    suite, _ = load_study(args.study, args.set)
    with use_root(datasets_root(args.results)):  # for this command and its workers
        if not ensure_datasets(suite, args.workers):
            return 1
        return _run_study(args)


def _run_study(args: argparse.Namespace) -> int:
    from benchsuite.runner.execute import RunOptions
    from benchsuite.studies.driver import run_study
    from benchsuite.studies.output import trials_table, write_plots

    results = Path(args.results).resolve()
    console.print(f"study {args.study}: {args.workers} worker(s)")
    resolve_device(args.device)  # a missing GPU is an error before any trial
    study, spec, storage, failed = run_study(
        Path(args.study),
        args.set,
        results,
        args.storage,
        args.n_trials,
        args.workers,
        sys.argv,
        RunOptions(args.device, args.tensorboard),
    )
    console.print(trials_table(study, spec))
    _print_study_state(study, storage)
    plots = write_plots(study, spec, results / "studies" / study.study_name)
    if plots:
        console.print("plots: " + ", ".join(str(path) for path in plots), highlight=False)
    console.print(
        f"runs in {results / study.study_name} (benchsuite report {results / study.study_name}); "
        f"storage {storage} (optuna-dashboard {storage})",
        highlight=False,
    )
    return 1 if failed else 0


def cmd_study_show(args: argparse.Namespace) -> int:

    from benchsuite.studies.config import load_study
    from benchsuite.studies.driver import load_existing, storage_for
    from benchsuite.studies.output import study_state, trials_table

    suite, spec = load_study(args.study, args.set)
    results = Path(args.results).resolve()
    storage, name = storage_for(suite.name, results, args.storage, create=False)
    study = load_existing(suite.name, storage)
    if args.json:
        print(json.dumps(study_state(study, name), indent=2))
        return 0
    console.print(trials_table(study, spec))
    _print_study_state(study, name)
    console.print(f"storage: {name}", highlight=False)
    return 0


def _print_study_state(study, storage: str) -> None:
    from benchsuite.studies.output import study_state

    state = study_state(study, storage)
    console.print(
        f"{state['n_complete']} complete, {state['n_pruned']} pruned, {state['n_failed']} "
        f"failed, {state['n_running']} running",
        highlight=False,
    )
    if state["best_values"] is None:
        return
    if len(state["directions"]) > 1:
        console.print(f"Pareto front ({len(state['best_trials'])} trials):", highlight=False)
        for number, params, values in zip(
            state["best_trials"], state["best_params"], state["best_values"], strict=True
        ):
            console.print(f"  trial {number}: {params} -> {values}", highlight=False)
    else:
        console.print(
            f"best: trial {state['best_trials'][0]}: {state['best_params']} -> "
            f"{state['best_values']}",
            highlight=False,
        )


def add_study(commands) -> None:
    """`benchsuite study run|show`."""
    study = group(commands, "study", "Optuna studies of a suite's settings", "study_command")
    study_run = command(study, "run", "run or resume a study (STUDY.yaml)")
    study_show = command(study, "show", "the state of a study; runs and creates nothing")
    for sub in (study_run, study_show):
        sub.add_argument("study", help="a study file, e.g. suites/ratio-study.yaml")
        sub.add_argument(
            "--storage", help="an SQLAlchemy URL or journal:PATH (default: RESULTS/studies/NAME.db)"
        )
        results_flag(sub, "the results folder of the trials' runs")
        set_flag(sub)
    study_run.add_argument(
        "--n-trials",
        type=positive_int,
        help="run until the study holds N finished trials in all (default: the file's n_trials)",
    )
    study_run.add_argument("--workers", type=positive_int, default=1, help="worker processes")
    device_flag(study_run)
    tensorboard_flag(study_run)
    study_run.set_defaults(handler=cmd_study_run)
    json_flag(study_show)
    study_show.set_defaults(handler=cmd_study_show)
