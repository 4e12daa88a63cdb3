"""`collect` (a dataset of human interventions from one training run), `dataset inspect`,
`dataset list` and `dataset replay` (open loop, optionally to a video); and the collection of
the datasets a suite or study needs first."""

import argparse
import dataclasses
import json

from rich.table import Table

from benchsuite.cli.flags import (
    budget_flags,
    budget_of,
    command,
    group,
    json_flag,
    parse_mapping,
    positive_float,
    results_flag,
    seed_flag,
    video_flags,
)
from benchsuite.cli.render import FIGURE_MEANINGS, console, errors, fmt
from benchsuite.registry import TASKS


def cmd_collect(args: argparse.Namespace) -> int:
    from benchsuite.datasets.quality import quality
    from benchsuite.datasets.recipe import DatasetRecipe
    from benchsuite.datasets.store import datasets_root
    from benchsuite.located import validate
    from benchsuite.runner.collect import collect

    task = TASKS.get(args.task)
    budget = budget_of(args)
    recipe = {
        "algorithm": parse_mapping(args.algorithm, "--algorithm"),
        "human": parse_mapping(args.human, "--human") if args.human else {},
        "env_steps": budget.env_steps,
        "seed": args.seed,
    }
    recipe = validate(DatasetRecipe, recipe, "collect")
    root = datasets_root(args.results)
    with console.status(f"collecting {args.name} on {task.name}: {recipe.algorithm['algo']}"):
        dataset = collect(task.name, args.name, recipe, budget, root, args.force)
    console.print(f"dataset {dataset.id} written to {root / dataset.id}", highlight=False)
    _print_quality(quality(dataset, task))
    return 0


def cmd_dataset_inspect(args: argparse.Namespace) -> int:
    from benchsuite.datasets.quality import quality
    from benchsuite.datasets.store import datasets_root, read_dataset

    dataset = read_dataset(args.dataset, datasets_root(args.results))
    figures = quality(dataset, TASKS.get(dataset.task), args.tolerance, args.radius)
    collection = dataset.metadata["compliance"] or {}
    if args.json:
        report = {
            "quality": figures,
            "collection": collection,
            "metadata": {k: v for k, v in dataset.metadata.items() if k != "curve"},
        }
        print(json.dumps(report, indent=2))
        return 0
    meta = dataset.metadata
    console.print(
        f"dataset {dataset.id}: {meta['description']}; content hash {meta['content_hash'][:12]}",
        highlight=False,
    )
    _print_quality(figures)
    console.print(
        "collection run: "
        + ", ".join(
            f"{key} {fmt(collection[key])}" for key in FIGURE_MEANINGS if key in collection
        ),
        highlight=False,
    )
    return 0


def cmd_dataset_replay(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from benchsuite.datasets.store import datasets_root, read_dataset
    from benchsuite.video import VideoFile, parse_size, replay_episodes, use_backend

    size = parse_size(args.video_size)
    dataset = read_dataset(args.dataset, datasets_root(args.results))
    task = TASKS.get(dataset.task)
    horizon = dataset.metadata["budget"].get("horizon")
    backend = use_backend() if args.video else None
    start = time.perf_counter()
    if args.video:
        with VideoFile(Path(args.video), size) as video:
            played = replay_episodes(video, task, dataset, args.episodes, args.frame_every, horizon)
        frames = video.frames
    else:
        played = replay_episodes(None, task, dataset, args.episodes, horizon=horizon)
        frames = 0
    seconds = time.perf_counter() - start
    drift = max(episode.drift or 0.0 for episode in played)
    report = {
        "dataset": dataset.id,
        "video": args.video,
        "backend": backend,
        "frames": frames,
        "seconds": seconds,
        "max_drift": drift,
        "per_episode": [dataclasses.asdict(episode) for episode in played],
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    where = f"{args.video}: {frames} frames ({backend}), " if args.video else ""
    console.print(
        f"{dataset.id}: {len(played)} episodes replayed open loop, {where}"
        f"{sum(episode.steps for episode in played)} steps in {seconds:.1f} s; largest "
        f"|replayed - recorded| observation {drift:.2g}"
        + (" (the replay drifted from the dataset)" if drift > DRIFT_TOLERANCE else ""),
        highlight=False,
    )
    return 0


DRIFT_TOLERANCE = 1e-6
"""A replay whose observations differ more from the recorded ones is reported as drifted."""


def _print_quality(figures: dict) -> None:
    table = Table(title=f"data quality of {figures['dataset']}")
    table.add_column("figure")
    table.add_column("value", justify="right")
    for key, value in figures.items():
        if key not in ("dataset", "task"):
            table.add_row(key, fmt(value))
    console.print(table)


def cmd_dataset_list(args: argparse.Namespace) -> int:
    from benchsuite.datasets.store import datasets_root, list_datasets, read_metadata

    root = datasets_root(args.results)
    found = list_datasets(root)
    if args.json:
        print(json.dumps({name: read_metadata(name, root) for name in found}, indent=2))
        return 0
    table = Table(title=f"datasets in {root}")
    for column in ("dataset", "algorithm", "epsilon", "kappa", "seed", "steps", "hash"):
        table.add_column(column)
    for name in found:
        meta = read_metadata(name, root)
        table.add_row(
            name,
            meta["algorithm"]["algo"],
            str(meta["human"]["epsilon"]),
            str(meta["human"]["kappa"]),
            str(meta["seed"]),
            str(meta["budget"]["env_steps"]),
            meta["content_hash"][:12],
        )
    console.print(table)
    return 0


def datasets_missing(suite) -> bool:
    """Prints the datasets a dry run would collect first; True if there are any (the runs'
    ids depend on the datasets' content, so the plan cannot be shown before)."""
    from benchsuite.datasets.store import dataset_id, datasets_root
    from benchsuite.runner.collect import missing

    absent = missing(suite, datasets_root())
    if absent:
        console.print(
            f"suite {suite.name}: {len(absent)} datasets to collect first: "
            + ", ".join(dataset_id(task, name) for task, name in absent)
            + "; the runs are planned once they exist (their ids cover the datasets' content)"
        )
    return bool(absent)


def ensure_datasets(suite, workers: int) -> bool:
    """Collects the datasets the suite's recorded humans need and lack (in the datasets
    folder in use); False if one failed."""
    from benchsuite.datasets.store import datasets_root
    from benchsuite.runner.collect import collect_missing, missing

    root = datasets_root()
    absent = missing(suite, root)
    if not absent:
        return True
    console.print(f"collecting {len(absent)} datasets into {root} on {workers} workers")

    def done(identifier: str, error: str | None) -> None:
        if error:
            errors.print(f"[red]failed[/] {error}")
        else:
            console.print(f"collected {identifier}")

    with console.status("collecting datasets"):
        failures = collect_missing(suite, root, absent, workers, done)
    return not failures


def add_collect(commands) -> None:
    """`benchsuite collect`."""
    collect = command(
        commands,
        "collect",
        "record a dataset of human interventions (Minari) from one training run",
    )
    collect.add_argument("--task", required=True, help="a task name (benchsuite list)")
    collect.add_argument("--name", required=True, help="the dataset's name, NAME-vN (pvp-v0)")
    collect.add_argument(
        "--algorithm", default="{algo: pvp}", help="the learner in control between takeovers"
    )
    collect.add_argument(
        "--human",
        help="a simulated human, e.g. '{epsilon: 0.05, kappa: 0.1}' (default: a perfect one)",
    )
    budget_flags(collect)
    seed_flag(collect)
    results_flag(collect, "datasets go to RESULTS/datasets")
    collect.add_argument("--force", action="store_true", help="replace an existing dataset")
    collect.set_defaults(handler=cmd_collect)


def add_dataset(commands) -> None:
    """`benchsuite dataset inspect|list`."""
    dataset = group(commands, "dataset", "datasets of human interventions", "dataset_command")
    dataset_inspect = command(dataset, "inspect", "a dataset's data-quality figures")
    dataset_inspect.add_argument("dataset", help="TASK/NAME-vN, e.g. reach-v3/pvp-v0")
    dataset_inspect.add_argument(
        "--tolerance", type=positive_float, default=0.1, help="expert agreement: L-inf distance"
    )
    dataset_inspect.add_argument(
        "--radius",
        type=positive_float,
        default=0.05,
        help="goal coverage: distance to a played goal",
    )
    dataset_list = command(dataset, "list", "the datasets in RESULTS/datasets")
    dataset_replay = command(
        dataset,
        "replay",
        "replay a dataset's episodes open loop (its goals, its actions), optionally to a video; "
        "reports how far the replayed observations drift from the recorded ones",
    )
    dataset_replay.add_argument("dataset", help="TASK/NAME-vN, e.g. reach-v3/pvp-v0")
    video_flags(dataset_replay, "--episodes", "the dataset's first N episodes are replayed")
    for sub in (dataset_inspect, dataset_list, dataset_replay):
        results_flag(sub, "the results folder whose datasets/ holds them")
        json_flag(sub)
    dataset_inspect.set_defaults(handler=cmd_dataset_inspect)
    dataset_list.set_defaults(handler=cmd_dataset_list)
    dataset_replay.set_defaults(handler=cmd_dataset_replay)
