"""The `benchsuite` command: parses arguments, calls the modules, prints with rich.

Exit codes: 0 success; 1 some runs failed; 2 bad input (no traceback unless --debug).
"""

import argparse
import dataclasses
import json
import sys
import traceback

from rich.console import Console
from rich.table import Table

from benchsuite.devices import DEVICES, resolve_device
from benchsuite.errors import BadInput
from benchsuite.humans import make_human
from benchsuite.humans.inspect import AGENTS
from benchsuite.humans.simulated import task_rule
from benchsuite.registry import ALGORITHMS, HUMANS, TASKS

console = Console()
errors = Console(stderr=True, soft_wrap=True)  # messages stay one line per problem


def _summary(obj) -> str:
    describe = getattr(obj, "describe", None)
    if callable(describe) and not isinstance(obj, type):
        return describe()
    doc = (obj.__doc__ or "").strip()
    return doc.splitlines()[0] if doc else ""


def cmd_list(args: argparse.Namespace) -> int:
    listing = {
        registry.kind + "s": [
            {"name": name, "origin": registry.origin(name), "summary": _summary(registry.get(name))}
            for name in registry.names()
        ]
        for registry in (ALGORITHMS, HUMANS, TASKS)
    }
    if args.json:
        print(json.dumps(listing, indent=2))
        return 0
    for kind, entries in listing.items():
        table = Table(title=f"{kind} ({len(entries)})", title_justify="left")
        for column in ("name", "origin", "summary"):
            table.add_column(column)
        for entry in entries:
            table.add_row(entry["name"], entry["origin"], entry["summary"])
        console.print(table)
    return 0


def _installed_tasks() -> list:
    """The registered tasks that can run here (an optional extra may be missing)."""
    return [task for task in map(TASKS.get, TASKS.names()) if task.unavailable() is None]


def cmd_experts(args: argparse.Namespace) -> int:
    from benchsuite.experts import measure_expert

    if args.episodes < 1:
        raise BadInput(f"--episodes must be at least 1, got {args.episodes}")
    tasks = [TASKS.get(name) for name in args.tasks] if args.tasks else _installed_tasks()
    reports = []
    with console.status("measuring experts") as status:
        for task in tasks:
            status.update(f"measuring the expert on {task.name}")
            reports.append(measure_expert(task, args.episodes, args.horizon))
    if args.json:
        print(json.dumps([r.as_dict() for r in reports], indent=2))
        return 0
    table = Table(title=f"scripted experts, {args.episodes} fixed evaluation goals per task")
    for column in ("task", "success", "steps to success (mean / max)", "return", "steps/s"):
        table.add_column(column, justify="left" if column == "task" else "right")
    for r in reports:
        steps = (
            "-"
            if r.mean_steps_to_success is None
            else (f"{r.mean_steps_to_success:.0f} / {r.max_steps_to_success}")
        )
        style = None if r.success_rate >= 0.9 else "yellow"
        table.add_row(
            r.task,
            f"{r.success_rate:.2f}",
            steps,
            f"{r.mean_return:.0f}",
            f"{r.steps_per_s:.0f}",
            style=style,
        )
    console.print(table)
    return 0


HUMAN_FLAGS = {
    "epsilon": float,
    "kappa": float,
    "false_alarm": float,
    "rule": str,
    "threshold": float,
    "mistake": str,
    "mistake_scale": float,
    "takeover_steps": int,
    "release": str,
    "release_compliant_steps": int,
    "delay": int,
}


def cmd_human_inspect(args: argparse.Namespace) -> int:
    from benchsuite.humans.inspect import inspect_human

    task = TASKS.get(args.task)
    spec = {"model": "simulated"}
    spec.update(
        {name: getattr(args, name) for name in HUMAN_FLAGS if getattr(args, name) is not None}
    )
    with console.status(f"running the human over a {args.agent} agent on {task.name}"):
        report = inspect_human(
            task,
            spec,
            args.agent,
            args.agent_scale,
            args.steps,
            args.seed,
            args.horizon,
            args.gamma,
        )
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    human = (
        ", ".join(f"{key}={value}" for key, value in spec.items() if key != "model") or "defaults"
    )
    table = Table(
        title=f"simulated human ({human}) over a {args.agent} agent on {task.name}, "
        f"{report['steps']} steps, seed {args.seed}"
    )
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_column("meaning")
    for key, meaning in FIGURE_MEANINGS.items():
        table.add_row(key, _fmt(report[key]), meaning)
    console.print(table)
    return 0


def cmd_human_calibrate(args: argparse.Namespace) -> int:
    from benchsuite.humans.inspect import calibrate

    spec = _human_spec(args)
    if args.tasks:
        tasks = [TASKS.get(name) for name in args.tasks]
    else:  # the tasks whose actions the human's rule can judge
        tasks = [t for t in _installed_tasks() if task_rule(spec.get("rule"), t) in t.rules]
        if not tasks:
            raise BadInput(f"--rule {spec['rule']}: no installed task has actions it can judge")
    for task in tasks:  # validate before the long loop
        make_human(spec, task, 0)
    rows = []
    with console.status("calibrating") as status:
        for task in tasks:
            status.update(f"calibrating the human on {task.name}")
            rows.append(calibrate(task, spec, args.steps, args.seed))
    if args.format == "json":
        print(json.dumps(rows, indent=2))
        return 0
    headers = [
        "task",
        "random",
        "expert",
        "noisy-expert 0.1",
        "slow-expert 0.5",
        "slow success",
        "fit",
    ]
    cells = [
        [
            row["task"],
            *(f"{row[a]:.2f}" for a in ("random", "expert", "noisy-expert", "slow-expert")),
            _fmt(row["slow-expert_success"]),
            "yes" if row["fit"] else "NO",
        ]
        for row in rows
    ]
    if args.format == "markdown":
        print("| " + " | ".join(headers) + " |")
        print("|" + "---|" * len(headers))
        for line in cells:
            print("| " + " | ".join(line) + " |")
        return 0
    table = Table(
        title=f"intervention rate of the human ({_describe_spec(spec)}) over stand-in agents, "
        f"{args.steps} steps each; fit = slow-expert < 0.10 and random > 0.80"
    )
    for header in headers:
        table.add_column(header, justify="left" if header == "task" else "right")
    for row, line in zip(rows, cells, strict=True):
        table.add_row(*line, style=None if row["fit"] else "yellow")
    console.print(table)
    return 0


def _human_spec(args: argparse.Namespace) -> dict:
    spec = {"model": "simulated"}
    spec.update(
        {name: getattr(args, name) for name in HUMAN_FLAGS if getattr(args, name) is not None}
    )
    return spec


def _describe_spec(spec: dict) -> str:
    return (
        ", ".join(f"{key}={value}" for key, value in spec.items() if key != "model") or "defaults"
    )


FIGURE_MEANINGS = {
    "intervention_rate": "psi: share of steps in human control",
    "human_steps": "steps in human control",
    "takeovers": "takeover starts",
    "epsilon_hat": "share of human actions that violate C",
    "kappa_hat": "share of undesired proposals let through (decision steps)",
    "kappa_joint_hat": "share of all steps with an undesired proposal let through (eq. 5)",
    "false_alarm_hat": "share of compliant proposals taken over (decision steps)",
    "violations_discounted": "S: mean discounted violations per completed episode (eq. 2)",
    "bound": "(kappa_joint_hat + epsilon_hat * psi) / (1 - gamma) (eq. 7)",
    "bound_holds": "S <= bound",
    "bound_discounted": "eq. 7 with the shares weighted by gamma^t in each episode",
    "bound_discounted_holds": "S <= bound_discounted (true for exact accounting)",
    "episodes": "completed episodes",
    "success_rate": "completed episodes solved under shared control",
    "unrealised_mistakes": "mistakes that no draw could make violate C",
}


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def _mapping(text: str, flag: str) -> dict:
    """A YAML/JSON mapping given on the command line, e.g. '{algo: pvp_reweight}'."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise BadInput(f"{flag}: not a YAML mapping ({error.problem})") from None
    if not isinstance(value, dict):
        raise BadInput(f"{flag}: expected a mapping like '{{algo: pvp}}', got {text!r}")
    return value


def cmd_train(args: argparse.Namespace) -> int:
    from benchsuite.algorithms import validate_algorithm
    from benchsuite.training import Budget, train

    task = TASKS.get(args.task)
    algorithm = _mapping(args.algorithm, "--algorithm")
    human = _mapping(args.human, "--human") if args.human else {}
    validate_algorithm(algorithm, "--algorithm")
    make_human(human, task, args.seed)  # validates before training
    budget = Budget(
        args.env_steps, args.eval_every, args.eval_episodes, args.horizon, args.end_on_success
    )
    device = resolve_device(args.device)
    with console.status(
        f"training {algorithm['algo']} on {task.name}, seed {args.seed}, on {device}"
    ):
        model, result = train(task, algorithm, human, budget, args.seed, device=device)
    if args.save:
        from pathlib import Path

        console.print(f"policy saved to {model.save(Path(args.save))}")
    report = {
        "task": task.name,
        "algorithm": algorithm,
        "human": human,
        "seed": args.seed,
        "device": str(device),
        "env_steps": result.env_steps,
        "wall_s": result.wall_s,
        "train_s": result.train_s,
        "time_s": result.time_s,
        "curve": result.curve,
        "compliance": result.compliance,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    table = Table(
        title=f"{algorithm['algo']} on {task.name}, seed {args.seed}: evaluation curve "
        f"({args.eval_episodes} fixed goals, agent alone)"
    )
    columns = [key for key in result.curve[0] if key != "train_s"]
    for column in columns:
        table.add_column(column, justify="right")
    for point in result.curve:
        table.add_row(*(_fmt(point[key]) for key in columns))
    console.print(table)
    if result.compliance:
        console.print(
            ", ".join(
                f"{key} {_fmt(result.compliance[key])}"
                for key in FIGURE_MEANINGS
                if key in result.compliance
            )
        )
    console.print(
        f"{result.env_steps} env steps in {result.wall_s:.0f} s "
        f"({result.env_steps / result.train_s:.0f} env-steps/s of training): "
        + ", ".join(f"{part} {seconds:.1f} s" for part, seconds in result.time_s.items())
    )
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from benchsuite.evaluation import mean_return, success_rate
    from benchsuite.saved import evaluate_saved

    run_dir = Path(args.run)
    episodes, seconds = evaluate_saved(run_dir, args.episodes, args.until_success)
    summary_file = run_dir / "summary.json"
    recorded = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    report = {
        "run": str(run_dir),
        "episodes": len(episodes),
        "success": success_rate(episodes),
        "return": mean_return(episodes),
        "steps": sum(episode.length for episode in episodes),
        "seconds": seconds,
        "run_final_success": recorded.get("final_success"),
        "per_episode": [dataclasses.asdict(episode) for episode in episodes],
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    table = Table(title=f"{run_dir.name}: its saved policy on {len(episodes)} fixed goals")
    for column in ("goal", "success", "return", "steps", "steps to success"):
        table.add_column(column, justify="right")
    for goal, episode in enumerate(episodes):
        table.add_row(
            str(goal),
            "yes" if episode.success else "no",
            f"{episode.episode_return:.1f}",
            str(episode.length),
            _fmt(episode.steps_to_success),
        )
    console.print(table)
    console.print(
        f"success {report['success']:.2f} (the run's final evaluation: "
        f"{_fmt(report['run_final_success'])}), return {report['return']:.1f}, "
        f"{report['steps']} steps in {seconds:.1f} s",
        highlight=False,
    )
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from benchsuite.config import load_suite, run_count

    suite = load_suite(args.file, args.set)
    rounds = suite.seed_rounds
    seeds = f"{len(suite.seed_list)} seeds"
    if rounds is not None:
        seeds += (
            f" in the first of up to {len(rounds.counts())} rounds of seeds ({rounds.counts()})"
        )
    console.print(
        f"[green]valid[/]: suite {suite.name!r}, {run_count(suite)} runs: "
        f"{len(suite.tasks)} tasks x {len(suite.humans)} humans x {len(suite.algorithms)} "
        f"algorithms x {seeds} (an algorithm without a human runs once per "
        f"task and seed), {suite.budget.env_steps} env steps each",
        highlight=False,
    )
    for comparison in suite.comparisons():
        console.print(f"decides: {comparison.label}", highlight=False)
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from benchsuite.config import load_suite
    from benchsuite.datasets.store import datasets_root, use_root

    if args.address and args.executor != "ray":
        raise BadInput("--address names a Ray cluster: use it with --executor ray")
    if args.executor == "ray":
        if args.device == "cuda":
            raise BadInput(
                "--device cuda: the Ray executor gives each run one CPU and no GPU "
                "(allowed with --executor ray: auto, cpu)"
            )
        args.device = "cpu"  # Ray hides the GPUs from tasks that do not ask for one
    if not args.dry_run:
        resolve_device(args.device)  # a missing GPU is an error before any run
    suite = load_suite(args.suite, args.set)
    with use_root(datasets_root(args.results)):  # for this command and its workers
        if suite.decide is None or args.dry_run:
            return _run_suite(args, suite)
        return _run_rounds(args, suite)


def _run_rounds(args: argparse.Namespace, suite) -> int:
    """A suite that decides comparisons: its rounds of seeds, the verdicts after each."""
    from pathlib import Path

    from benchsuite.report.comparisons import correction
    from benchsuite.report.document import comparison_cells, describe_correction
    from benchsuite.report.render import comparisons_table
    from benchsuite.runner.rounds import run_rounds

    results = Path(args.results).resolve() / suite.name
    first_round = True

    def one_round(round_suite) -> int:
        nonlocal first_round
        status = _run_suite(args, round_suite, force=args.force and first_round)
        first_round = False  # --force redoes each run once, not once per round
        return status

    def verdicts(record: dict, entries: list[dict]) -> None:
        console.print(
            f"round of {record['rounds'][-1]['seeds']} seeds: verdicts, "
            + describe_correction(correction(record["alpha"], len(entries), record["looks"])),
            highlight=False,
        )
        console.print(comparisons_table([comparison_cells(e) for e in entries]))
        if record["stopped"]:
            console.print(record["stopped"], highlight=False)

    return run_rounds(suite, results, one_round, verdicts)


def _run_suite(args: argparse.Namespace, suite, force: bool | None = None) -> int:
    import multiprocessing
    import os
    from pathlib import Path

    from benchsuite.report.document import describe_execution
    from benchsuite.report.runs import conflicts_with_folder
    from benchsuite.runner.display import RunDisplay
    from benchsuite.runner.execute import (
        execute,
        execute_on_ray,
        log_execution,
        status_of,
        to_execute,
    )
    from benchsuite.runner.plan import plan

    results = Path(args.results).resolve() / suite.name
    workers = args.workers or os.cpu_count() or 1
    if args.dry_run and _datasets_missing(suite):
        return 0
    if not _ensure_datasets(suite, workers):
        return 1
    runs = plan(suite)
    force = args.force if force is None else force
    chosen = to_execute(runs, results, force, args.retry_failed)
    for conflict in conflicts_with_folder([run.as_dict() for run in runs], results):
        errors.print(
            f"[yellow]warning:[/] {results}: {conflict}; `report` will refuse to mix them "
            "(report with --suite FILE or --latest)",
            highlight=False,
        )
    if args.dry_run:
        if suite.seed_rounds is not None:
            console.print(
                f"rounds of seeds {suite.seed_rounds.counts()} until decided; the first round:"
            )
        table = Table(
            title=f"suite {suite.name}: {len(runs)} runs, {len(chosen)} to run, "
            f"results in {results}"
        )
        for column in ("run", "task", "algorithm", "human", "seed", "status", "will run"):
            table.add_column(column)
        chosen_ids = {run.run_id for run in chosen}
        for run in runs:
            table.add_row(
                run.run_id,
                run.task,
                run.algorithm,
                run.human or "-",
                str(run.seed),
                status_of(results / run.run_id),
                "yes" if run.run_id in chosen_ids else "no",
            )
        console.print(table)
        return 0
    console.print(
        f"suite {suite.name}: {len(runs)} runs, {len(runs) - len(chosen)} already "
        f"finished, {len(chosen)} to run on {workers} workers; results in {results}"
    )
    if not chosen:
        return 0
    if args.executor == "ray":
        with RunDisplay(console, chosen, updates=None) as display:
            outcome = execute_on_ray(
                chosen, results, sys.argv, args.address, workers, on_finish=display.finished
            )
    else:
        with multiprocessing.get_context("spawn").Manager() as manager:
            updates = manager.Queue()
            with RunDisplay(console, chosen, updates) as display:
                outcome = execute(
                    chosen,
                    results,
                    workers,
                    sys.argv,
                    on_finish=display.finished,
                    progress_queue=updates,
                    device=args.device,
                )
    execution = log_execution(results, outcome, args.executor, sys.argv)
    console.print(
        f"done {outcome.count('done')}, failed {outcome.count('failed')}, "
        f"claimed by another command {outcome.count('claimed')}; " + describe_execution(execution),
        highlight=False,
    )
    for summary in outcome.summaries:
        if summary["status"] == "failed":
            errors.print(f"[red]failed[/] {summary['run_id']}: {summary.get('error')}")
    return 1 if outcome.count("failed") else 0


def _datasets_missing(suite) -> bool:
    """Prints the datasets a dry run would collect first; True if there are any (the runs'
    ids depend on the datasets' content, so the plan cannot be shown before)."""
    from benchsuite.datasets.collect import missing
    from benchsuite.datasets.store import dataset_id, datasets_root

    absent = missing(suite, datasets_root())
    if absent:
        console.print(
            f"suite {suite.name}: {len(absent)} datasets to collect first: "
            + ", ".join(dataset_id(task, name) for task, name in absent)
            + "; the runs are planned once they exist (their ids cover the datasets' content)"
        )
    return bool(absent)


def _ensure_datasets(suite, workers: int) -> bool:
    """Collects the datasets the suite's recorded humans need and lack (in the datasets
    folder in use); False if one failed."""
    from benchsuite.datasets.collect import collect_missing, missing
    from benchsuite.datasets.store import datasets_root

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


def cmd_collect(args: argparse.Namespace) -> int:
    from pydantic import ValidationError

    from benchsuite.datasets.collect import collect
    from benchsuite.datasets.quality import quality
    from benchsuite.datasets.recipe import DatasetRecipe
    from benchsuite.datasets.store import datasets_root
    from benchsuite.errors import from_validation_error
    from benchsuite.training import Budget

    task = TASKS.get(args.task)
    recipe = {
        "algorithm": _mapping(args.algorithm, "--algorithm"),
        "human": _mapping(args.human, "--human") if args.human else {},
        "env_steps": args.env_steps,
        "seed": args.seed,
    }
    try:
        recipe = DatasetRecipe.model_validate(recipe)
    except ValidationError as error:
        raise from_validation_error(error, "collect") from None
    budget = Budget(
        args.env_steps, args.eval_every, args.eval_episodes, args.horizon, args.end_on_success
    )
    root = datasets_root(args.results)
    with console.status(f"collecting {args.name} on {task.name}: {recipe.algorithm['algo']}"):
        recording = collect(task.name, args.name, recipe, budget, root, args.force)
    console.print(f"dataset {recording.id} written to {root / recording.id}", highlight=False)
    _print_quality(quality(recording, task))
    return 0


def cmd_dataset_inspect(args: argparse.Namespace) -> int:
    from benchsuite.datasets.quality import quality
    from benchsuite.datasets.store import datasets_root, read_dataset

    recording = read_dataset(args.dataset, datasets_root(args.results))
    figures = quality(recording, TASKS.get(recording.task), args.tolerance, args.radius)
    collection = recording.metadata["compliance"] or {}
    if args.json:
        report = {
            "quality": figures,
            "collection": collection,
            "metadata": {k: v for k, v in recording.metadata.items() if k != "curve"},
        }
        print(json.dumps(report, indent=2))
        return 0
    meta = recording.metadata
    console.print(
        f"dataset {recording.id}: {meta['description']}; content hash {meta['content_hash'][:12]}",
        highlight=False,
    )
    _print_quality(figures)
    console.print(
        "collection run: "
        + ", ".join(
            f"{key} {_fmt(collection[key])}" for key in FIGURE_MEANINGS if key in collection
        ),
        highlight=False,
    )
    return 0


def _print_quality(figures: dict) -> None:
    table = Table(title=f"data quality of {figures['dataset']}")
    table.add_column("figure")
    table.add_column("value", justify="right")
    for key, value in figures.items():
        if key not in ("dataset", "task"):
            table.add_row(key, _fmt(value))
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


def cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from benchsuite.report.comparisons import design
    from benchsuite.report.document import build_report, default_out, to_markdown
    from benchsuite.report.leaderboard import leaderboard
    from benchsuite.report.runs import choose_runs, load_runs
    from benchsuite.runner.execute import read_executions
    from benchsuite.runner.rounds import read_rounds
    from benchsuite.runner.store import write_json, write_text

    if args.suite and args.latest:
        raise BadInput("--suite and --latest choose the runs two ways: give one of them")
    if args.set and not args.suite:
        raise BadInput("--set overrides a value of --suite FILE: give the suite too")
    suite = None
    if args.suite:
        from benchsuite.config import load_suite

        suite = load_suite(args.suite, args.set)
    results = Path(args.results)
    runs, notes = choose_runs(results, suite, args.latest)
    rounds = read_rounds(results)
    algorithms = sorted({run.summary["algorithm"] for run in runs})
    comparisons, alpha, looks = design(args.vs or [], suite, rounds, algorithms)
    baseline = None
    if args.baseline:
        baseline = leaderboard([run.summary for run in load_runs(Path(args.baseline))])
    report = build_report(
        results, runs, comparisons, alpha, looks, rounds, baseline, notes, read_executions(results)
    )
    out = Path(args.out) if args.out else default_out(results)
    if out != results / "report" and not args.out:
        console.print(f"{results} is committed: the report goes to {out} (--out chooses)")
    plots = []
    if not args.no_plots:
        from benchsuite.report.plots import write_plots

        with console.status(f"drawing the plots into {out}"):
            plots = write_plots(out, runs, report)
    markdown = to_markdown(report, [p.name for p in plots])
    write_text(out / "report.md", markdown)
    write_json(out / "report.json", report)
    if args.format == "markdown":
        print(markdown, end="")
    elif args.format == "csv":
        from benchsuite.report.render import leaderboard_csv

        print(leaderboard_csv(report["leaderboard"]), end="")
    elif args.format == "json":
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        from benchsuite.report.render import print_report

        print_report(console, report)
        console.print(
            f"written to {out}: report.md, report.json"
            + (f", {len(plots)} plots" if plots else ""),
            highlight=False,
        )
    return 0


def cmd_perf(args: argparse.Namespace) -> int:
    from pathlib import Path

    from benchsuite.perf import compare
    from benchsuite.runner.store import write_json

    task = TASKS.get(args.task)
    result = compare(task, args.warmup, args.steps, args.rounds, args.seed, progress=console.log)
    table = Table(
        title=f"training speed on {task.name}, {args.steps} steps after {args.warmup}, "
        f"{args.rounds} alternating rounds, 1 thread"
    )
    for column in ("learner", "env-steps/s", "rounds"):
        table.add_column(column)
    table.add_row(
        f"pvp (SharedControl, default human, human share {result['pvp_human_share']:.2f})",
        f"{result['pvp_steps_per_s']:.1f}",
        ", ".join(f"{r:.1f}" for r in result["pvp_rounds"]),
    )
    table.add_row(
        "stock SB3 TD3 (bare env)",
        f"{result['sb3_td3_steps_per_s']:.1f}",
        ", ".join(f"{r:.1f}" for r in result["sb3_td3_rounds"]),
    )
    console.print(table)
    console.print(f"ratio pvp / sb3 td3: [bold]{result['ratio']:.2f}[/]")
    console.print(
        f"pvp: an update {result['update_ms']:.2f} ms (GEMM {result['gemm_ms']:.2f} ms: "
        f"{result['gemm_mflop']:.0f} MFLOP at {result['gemm_gflops']:.0f} GFLOPS measured here, "
        f"the rest {result['update_other_ms']:.2f} ms); per env step: env {result['env_ms']:.2f} "
        f"ms, human {result['human_ms']:.2f} ms, other {result['other_ms']:.2f} ms",
        highlight=False,
    )
    console.print(
        f"limit (GEMM + env + human): {result['limit_steps_per_s']:.0f} env-steps/s; pvp at "
        f"[bold]{result['fraction_of_limit']:.2f}[/] of it"
    )
    write_json(Path(args.out), result)
    console.print(f"written to {args.out}")
    return 0


def cmd_study_run(args: argparse.Namespace) -> int:

    from benchsuite.datasets.store import datasets_root, use_root
    from benchsuite.studies.config import load_study

    suite, _ = load_study(args.study, args.set)
    with use_root(datasets_root(args.results)):  # for this command and its workers
        if not _ensure_datasets(suite, args.workers):
            return 1
        return _run_study(args)


def _run_study(args: argparse.Namespace) -> int:
    from pathlib import Path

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
        args.device,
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
    from pathlib import Path

    from benchsuite.studies.config import load_study
    from benchsuite.studies.driver import load_existing, storage_for
    from benchsuite.studies.output import study_state, trials_table

    suite, spec = load_study(args.study, args.set)
    storage, name = storage_for(suite.name, Path(args.results).resolve(), args.storage)
    study = load_existing(suite.name, storage)
    if args.json:
        print(json.dumps(study_state(study, name), indent=2))
        return 0
    console.print(trials_table(study, spec))
    _print_study_state(study, name)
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


def _device_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--device",
        choices=DEVICES,
        default="cpu",
        help="where the torch learners compute (default: cpu; auto: CUDA where torch sees a "
        "GPU, else the CPU); recorded in each run's repro.json, not part of its id",
    )


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number above 0, got {text}") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be a number above 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="benchsuite", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    listing = commands.add_parser("list", help="registered algorithms, humans and tasks")
    listing.add_argument("--json", action="store_true")
    listing.set_defaults(handler=cmd_list)

    experts = commands.add_parser("experts", help="measure each task's scripted expert")
    experts.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    experts.add_argument("--episodes", type=_positive_int, default=10)
    experts.add_argument("--horizon", type=_positive_int, default=None)
    experts.add_argument("--json", action="store_true")
    experts.set_defaults(handler=cmd_experts)

    human = commands.add_parser("human", help="simulated humans").add_subparsers(
        dest="human_command", required=True, metavar="COMMAND"
    )
    inspect = human.add_parser("inspect", help="a human over a stand-in agent: its figures")
    inspect.add_argument("--task", required=True)
    _add_human_flags(inspect)

    inspect.add_argument("--agent", choices=AGENTS, default="random")
    inspect.add_argument(
        "--agent-scale",
        type=float,
        default=None,
        help="noise std of noisy-expert (0.1), action scale of slow-expert (0.5)",
    )
    inspect.add_argument("--steps", type=_positive_int, default=2000)
    inspect.add_argument("--seed", type=int, default=0)
    inspect.add_argument("--horizon", type=_positive_int, default=None)
    inspect.add_argument("--gamma", type=float, default=0.99)
    inspect.add_argument("--json", action="store_true")
    inspect.set_defaults(handler=cmd_human_inspect)

    calibrate = human.add_parser(
        "calibrate", help="intervention rates over random, expert, noisy and slow agents, per task"
    )
    calibrate.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    _add_human_flags(calibrate)
    calibrate.add_argument("--steps", type=_positive_int, default=1000)
    calibrate.add_argument("--seed", type=int, default=0)
    calibrate.add_argument("--format", choices=("table", "markdown", "json"), default="table")
    calibrate.set_defaults(handler=cmd_human_calibrate)

    validate = commands.add_parser("validate", help="check a suite file; exit 2 if invalid")
    validate.add_argument("file")
    validate.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a value, e.g. budget.env_steps=2000",
    )
    validate.set_defaults(handler=cmd_validate)

    run = commands.add_parser("run", help="run a suite (resumable); results in RESULTS/NAME")
    run.add_argument("suite")
    run.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="local worker processes (default: the number of cores)",
    )
    run.add_argument("--executor", choices=("local", "ray"), default="local")
    run.add_argument("--address", help="an existing Ray cluster (with --executor ray)")
    run.add_argument("--results", default="results")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    run.add_argument("--dry-run", action="store_true", help="print the plan, run nothing")
    run.add_argument("--force", action="store_true", help="redo every run")
    run.add_argument("--retry-failed", action="store_true", help="redo the failed runs")
    _device_argument(run)
    run.set_defaults(handler=cmd_run)

    collect = commands.add_parser(
        "collect", help="record a dataset of human interventions (Minari) from one training run"
    )
    collect.add_argument("--task", required=True)
    collect.add_argument("--name", required=True, help="the dataset's name, NAME-vN (pvp-v0)")
    collect.add_argument("--algorithm", default="{algo: pvp}", help="default: '{algo: pvp}'")
    collect.add_argument("--human", help="a simulated human, e.g. '{epsilon: 0.05, kappa: 0.1}'")
    collect.add_argument("--env-steps", type=_positive_int, default=10_000)
    collect.add_argument("--eval-every", type=_positive_int, default=2_000)
    collect.add_argument("--eval-episodes", type=_positive_int, default=10)
    collect.add_argument("--horizon", type=_positive_int, default=None)
    collect.add_argument(
        "--end-on-success",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="training episodes end at their first success (default: on)",
    )
    collect.add_argument("--seed", type=int, default=0)
    collect.add_argument("--results", default="results", help="datasets go to RESULTS/datasets")
    collect.add_argument("--force", action="store_true", help="replace an existing dataset")
    collect.set_defaults(handler=cmd_collect)

    dataset = commands.add_parser("dataset", help="datasets of human interventions").add_subparsers(
        dest="dataset_command", required=True, metavar="COMMAND"
    )
    dataset_inspect = dataset.add_parser("inspect", help="a dataset's data-quality figures")
    dataset_inspect.add_argument("dataset", help="TASK/NAME-vN, e.g. reach-v3/pvp-v0")
    dataset_inspect.add_argument(
        "--tolerance", type=_positive_float, default=0.1, help="expert agreement: L-inf distance"
    )
    dataset_inspect.add_argument(
        "--radius",
        type=_positive_float,
        default=0.05,
        help="goal coverage: distance to a played goal",
    )
    dataset_list = dataset.add_parser("list", help="the datasets in RESULTS/datasets")
    for sub in (dataset_inspect, dataset_list):
        sub.add_argument("--results", default="results")
        sub.add_argument("--json", action="store_true")
    dataset_inspect.set_defaults(handler=cmd_dataset_inspect)
    dataset_list.set_defaults(handler=cmd_dataset_list)

    report = commands.add_parser(
        "report", help="the leaderboard, comparisons and plots of a results folder"
    )
    report.add_argument("results", help="a suite's results folder, e.g. results/smoke")
    report.add_argument(
        "--format",
        choices=("table", "markdown", "csv", "json"),
        default="table",
        help="what is printed (report.md and report.json are written in any case)",
    )
    report.add_argument(
        "--vs",
        action="append",
        metavar="ALGO",
        help="compare every other algorithm with ALGO (repeatable); default: the suite's decide:",
    )
    report.add_argument(
        "--baseline",
        metavar="DIR",
        help="a baseline results folder: its intervals beside the new ones",
    )
    report.add_argument(
        "--out", metavar="OUT", help="where report.md, report.json and plots go (RESULTS/report)"
    )
    report.add_argument("--no-plots", action="store_true", help="write no plots")
    report.add_argument("--suite", metavar="FILE", help="report exactly the runs FILE plans now")
    report.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    report.add_argument(
        "--latest", action="store_true", help="the newest config of each label, the rest dropped"
    )
    report.set_defaults(handler=cmd_report)

    study = commands.add_parser("study", help="Optuna studies").add_subparsers(
        dest="study_command", required=True, metavar="COMMAND"
    )
    study_run = study.add_parser("run", help="run or resume a study (STUDY.yaml)")
    study_show = study.add_parser("show", help="the state of a study; runs nothing")
    for sub in (study_run, study_show):
        sub.add_argument("study")
        sub.add_argument(
            "--storage", help="an SQLAlchemy URL or journal:PATH (default: RESULTS/studies/NAME.db)"
        )
        sub.add_argument("--results", default="results")
        sub.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    study_run.add_argument(
        "--n-trials",
        type=_positive_int,
        default=None,
        help="run until the study holds N finished trials in all (default: the file's n_trials)",
    )
    study_run.add_argument("--workers", type=_positive_int, default=1, help="worker processes")
    _device_argument(study_run)
    study_run.set_defaults(handler=cmd_study_run)
    study_show.add_argument("--json", action="store_true")
    study_show.set_defaults(handler=cmd_study_show)

    evaluation = commands.add_parser(
        "evaluate", help="a finished run's saved policy on its fixed evaluation goals again"
    )
    evaluation.add_argument("run", help="a run folder, e.g. results/bench/RUN_ID")
    evaluation.add_argument(
        "--episodes", type=_positive_int, help="goals to play (default: the run's eval_episodes)"
    )
    evaluation.add_argument(
        "--until-success",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="end each episode at its first success (default: the run's eval_until_success)",
    )
    evaluation.add_argument("--json", action="store_true")
    evaluation.set_defaults(handler=cmd_evaluate)

    training = commands.add_parser("train", help="train one algorithm on one task and seed")
    training.add_argument("--task", required=True)
    training.add_argument("--algorithm", required=True, help="a mapping, e.g. '{algo: pvp}'")
    training.add_argument("--human", help="a mapping, e.g. '{epsilon: 0.05, kappa: 0.1}'")
    training.add_argument("--env-steps", type=_positive_int, default=10_000)
    training.add_argument("--eval-every", type=_positive_int, default=2_000)
    training.add_argument("--eval-episodes", type=_positive_int, default=10)
    training.add_argument("--horizon", type=_positive_int, default=None)
    training.add_argument(
        "--end-on-success",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="training episodes end at their first success (default: on for the algorithms "
        "that learn from a human, off for td3)",
    )
    training.add_argument("--seed", type=int, default=0)
    training.add_argument("--save", help="write the final policy to this path")
    _device_argument(training)
    training.add_argument("--json", action="store_true")
    training.set_defaults(handler=cmd_train)

    perf = commands.add_parser("perf", help="training speed of PVP-TD3 against stock SB3 TD3")
    perf.add_argument("--task", default="reach-v3")
    perf.add_argument("--warmup", type=_positive_int, default=1000)
    perf.add_argument("--steps", type=_positive_int, default=3000)
    perf.add_argument("--rounds", type=_positive_int, default=2)
    perf.add_argument("--seed", type=int, default=0)
    perf.add_argument("--out", default="results/perf.json")
    perf.set_defaults(handler=cmd_perf)
    return parser


def _add_human_flags(parser: argparse.ArgumentParser) -> None:
    for name, kind in HUMAN_FLAGS.items():
        parser.add_argument("--" + name.replace("_", "-"), type=kind, default=None)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except BadInput as error:
        if args.debug:
            traceback.print_exc()
        errors.print(f"[bold red]error:[/] {error}", highlight=False)
        return 2


if __name__ == "__main__":
    sys.exit(main())
