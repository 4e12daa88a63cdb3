"""The `benchsuite` command: parses arguments, calls the modules, prints with rich.

Exit codes: 0 success; 1 some runs failed; 2 bad input (no traceback unless --debug).
"""

import argparse
import dataclasses
import json
import multiprocessing
import signal
import sys
import traceback
import types
import typing
from pathlib import Path

from rich.console import Console
from rich.table import Table

from benchsuite.budget import Budget
from benchsuite.devices import DEVICES, resolve_device
from benchsuite.errors import BadInput, UnknownName
from benchsuite.humans import make_human
from benchsuite.humans.simulated import SimulatedHumanConfig, task_rule
from benchsuite.inspection import AGENTS
from benchsuite.registry import ALGORITHMS, HUMANS, TASKS

console = Console()
errors = Console(stderr=True, soft_wrap=True)  # messages stay one line per problem


def _entry_summary(obj) -> str:
    """A task's own description, or the first paragraph of a class's docstring, whole."""
    if not isinstance(obj, type) and callable(getattr(obj, "describe", None)):
        return obj.describe()
    paragraph = (obj.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(paragraph.split())


REGISTRIES = (ALGORITHMS, HUMANS, TASKS)


def cmd_list(args: argparse.Namespace) -> int:
    if args.name:
        return _show_entry(args.name, args.json)
    listing = {
        registry.kind + "s": [
            {
                "name": name,
                "origin": registry.origin(name),
                "summary": _entry_summary(registry.get(name)),
            }
            for name in registry.names()
        ]
        for registry in REGISTRIES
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
    console.print("One entry's config keys: benchsuite list NAME", highlight=False)
    return 0


def _show_entry(name: str, as_json: bool) -> int:
    """Every registered entry called `name`: its summary and its config keys (types, defaults,
    what they mean), or a task's properties."""
    found = [registry for registry in REGISTRIES if name in registry]
    if not found:
        raise UnknownName("name", name, [n for registry in REGISTRIES for n in registry.names()])
    entries = []
    for registry in found:
        obj = registry.get(name)
        entry = {"kind": registry.kind, "name": name, "origin": registry.origin(name)}
        entry["summary"] = _entry_summary(obj)
        if hasattr(obj, "Config"):
            entry["fields"] = config_fields(obj.Config)
        else:
            entry["properties"] = task_properties(obj)
        entries.append(entry)
    if as_json:
        print(json.dumps(entries, indent=2, default=str))
        return 0
    for entry in entries:
        console.print(
            f"[bold]{entry['name']}[/] ({entry['kind']}, from {entry['origin']}): "
            f"{entry['summary']}"
        )
        if "fields" in entry:
            table = Table("key", "type", "default", "meaning", title_justify="left")
            for field in entry["fields"]:
                table.add_row(field["key"], field["type"], _fmt_default(field), field["doc"])
        else:
            table = Table("property", "value")
            for key, value in entry["properties"].items():
                table.add_row(key, str(value))
        console.print(table)
    return 0


def config_fields(model) -> list[dict]:
    """A pydantic config model's keys: name, type, default (None: required) and description."""
    fields = []
    for key, field in model.model_fields.items():
        if field.is_required():
            default, required = None, True
        else:
            default, required = field.get_default(call_default_factory=True), False
        if hasattr(default, "model_dump"):
            default = default.model_dump()
        fields.append(
            {
                "key": key,
                "type": _type_name(field.annotation),
                "default": default,
                "required": required,
                "doc": field.description or "",
            }
        )
    return fields


def _type_name(annotation) -> str:
    if isinstance(annotation, type) and not typing.get_args(annotation):
        return annotation.__name__
    return str(annotation).replace("typing.", "").replace("benchsuite.", "")


def _fmt_default(field: dict) -> str:
    return "(required)" if field["required"] else json.dumps(field["default"], default=str)


def task_properties(task) -> dict:
    properties = {
        "family": task.family,
        "horizon": task.default_horizon,
        "intention rules": ", ".join(task.rules),
        "default rule": task.default_rule,
        "has a cost signal": task.has_cost,
    }
    properties.update(getattr(task, "config", {}))
    reason = task.unavailable()
    if reason:
        properties["unavailable"] = reason
    return properties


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


def cmd_human_inspect(args: argparse.Namespace) -> int:
    from benchsuite.inspection import inspect_human

    task = TASKS.get(args.task)
    spec = _human_spec(args)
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
    from benchsuite.inspection import calibrate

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
    """The simulated human of the command's human flags (those given; the rest default)."""
    spec = {"model": "simulated"}
    spec.update({key: getattr(args, key) for key in HUMAN_KEYS if getattr(args, key) is not None})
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
    from benchsuite.training import train

    task = TASKS.get(args.task)
    algorithm = _mapping(args.algorithm, "--algorithm")
    human = _mapping(args.human, "--human") if args.human else {}
    validate_algorithm(algorithm, "--algorithm")
    make_human(human, task, args.seed)  # validates before training
    budget = _budget(args)
    device = resolve_device(args.device)
    with console.status(
        f"training {algorithm['algo']} on {task.name}, seed {args.seed}, on {device}"
    ):
        model, result = train(task, algorithm, human, budget, args.seed, device=device)
    if args.save:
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
        f"({budget.eval_episodes} fixed goals, agent alone)"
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
    from benchsuite.evaluation import mean_return, success_rate
    from benchsuite.saved import evaluate_saved

    run_dir = Path(args.run)
    episodes, seconds = evaluate_saved(run_dir, args.episodes, args.until_success, args.goals)
    summary_file = run_dir / "summary.json"
    recorded = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    report = {
        "run": str(run_dir),
        "episodes": len(episodes),
        "success": success_rate(episodes),
        "return": mean_return(episodes),
        "steps": sum(episode.length for episode in episodes),
        "seconds": seconds,
        "goals": args.goals,
        "run_final_success": recorded.get("final_success"),
        "per_episode": [dataclasses.asdict(episode) for episode in episodes],
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    where = "fixed goals" if args.goals == "fixed" else "first training goals"
    table = Table(title=f"{run_dir.name}: its saved policy on {len(episodes)} {where}")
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
        f"success {report['success']:.2f} (the run's final evaluation, on its fixed goals: "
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
            code = _run_suite(args, suite)
        else:
            code = _run_rounds(args, suite)
    if not args.dry_run:
        folder = Path(args.results) / suite.name
        console.print(
            f"next: benchsuite report {folder}   (its leaderboard, comparisons and plots)",
            highlight=False,
        )
    return code


def _run_rounds(args: argparse.Namespace, suite) -> int:
    """A suite that decides comparisons: its rounds of seeds, the verdicts after each."""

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
    import os

    from benchsuite.plan import plan
    from benchsuite.report.document import describe_execution
    from benchsuite.report.runs import conflicts_with_folder
    from benchsuite.runner.display import execute_shown
    from benchsuite.runner.execute import RunOptions, log_execution, status_of, to_execute

    options = RunOptions(args.device, args.tensorboard)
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
    outcome = execute_shown(
        console, chosen, results, args.executor, workers, sys.argv, args.address, options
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


def _ensure_datasets(suite, workers: int) -> bool:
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


def cmd_collect(args: argparse.Namespace) -> int:
    from benchsuite.datasets.quality import quality
    from benchsuite.datasets.recipe import DatasetRecipe
    from benchsuite.datasets.store import datasets_root
    from benchsuite.located import validate
    from benchsuite.runner.collect import collect

    task = TASKS.get(args.task)
    budget = _budget(args)
    recipe = {
        "algorithm": _mapping(args.algorithm, "--algorithm"),
        "human": _mapping(args.human, "--human") if args.human else {},
        "env_steps": budget.env_steps,
        "seed": args.seed,
    }
    recipe = validate(DatasetRecipe, recipe, "collect")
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
    from benchsuite.report.make import make_report

    if args.suite and args.latest:
        raise BadInput("--suite and --latest choose the runs two ways: give one of them")
    if args.set and not args.suite:
        raise BadInput("--set overrides a value of --suite FILE: give the suite too")
    suite = None
    if args.suite:
        from benchsuite.config import load_suite

        suite = load_suite(args.suite, args.set)
    results = Path(args.results)
    written = make_report(
        results,
        suite,
        args.latest,
        args.vs or [],
        Path(args.baseline) if args.baseline else None,
        Path(args.out) if args.out else None,
        plots=not args.no_plots,
        drawing=console.status,
    )
    report, out, plots = written.report, written.out, written.plots
    if out != results / "report" and not args.out:
        console.print(f"{results} is committed: the report goes to {out} (--out chooses)")
    if args.format == "markdown":
        print(written.markdown, end="")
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

    from benchsuite.files import write_json
    from benchsuite.perf import compare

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


DESCRIPTION = """\
benchsuite: which way of learning from a human who steps in (PVP, PVP with reweighted
human:agent data, behaviour cloning, HG-DAgger, Sirius) gives the best policy, for how much
human effort and how safely, with simulated humans of known error and miss rates, on
Meta-World and MetaDrive tasks.

A first look (about a minute):   benchsuite run suites/smoke.yaml
                                 benchsuite report results/smoke
What can be combined:            benchsuite list, benchsuite list NAME
Help on a command:               benchsuite COMMAND --help"""

EPILOG = "Exit codes: 0 done; 1 some runs failed; 2 bad input; 130 interrupted."

HUMAN_KEYS = [key for key in SimulatedHumanConfig.model_fields if key != "model"]


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Every flag's help ends with its default, where it has one to show."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "default" in text or default in (None, False, [], argparse.SUPPRESS):
            return text
        if not action.option_strings:
            return text
        return f"{text} (default: {default})"


def _command(commands, name: str, text: str) -> argparse.ArgumentParser:
    return commands.add_parser(name, help=text, description=text, formatter_class=_HelpFormatter)


def _group(commands, name: str, text: str, dest: str):
    return _command(commands, name, text).add_subparsers(
        dest=dest, required=True, metavar="COMMAND"
    )


def _json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")


def _set_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a value of the file, e.g. budget.env_steps=2000 (repeatable)",
    )


def _results_flag(parser: argparse.ArgumentParser, text: str = "the results folder") -> None:
    parser.add_argument("--results", default="results", metavar="DIR", help=text)


def _seed_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="the random seed")


def _horizon_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--horizon", type=_positive_int, help="steps per episode (default: the task's)"
    )


COMMAND_BUDGET = {"env_steps": 10_000, "eval_every": 2_000}
"""What `train` and `collect` take for the budget keys that a suite must give."""


def _budget_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per key of the budget, with its meaning and default from the model."""
    for key, field in Budget.model_fields.items():
        flag = "--" + key.replace("_", "-")
        default = COMMAND_BUDGET.get(key, field.default)
        if bool in (field.annotation, *typing.get_args(field.annotation)):
            shown = "" if default is None else f" (default: {'on' if default else 'off'})"
            parser.add_argument(
                flag, action=argparse.BooleanOptionalAction, help=field.description + shown
            )
        else:
            shown = "" if default is None else f" (default: {default})"
            parser.add_argument(flag, type=_positive_int, help=field.description + shown)


def _budget(args: argparse.Namespace) -> Budget:
    """The budget of the command's flags: those given, COMMAND_BUDGET, the model's defaults."""
    given = {key: getattr(args, key) for key in Budget.model_fields}
    return Budget(**{**COMMAND_BUDGET, **{k: v for k, v in given.items() if v is not None}})


def _device_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--device",
        choices=DEVICES,
        default="cpu",
        help="where the torch learners compute (default: cpu; auto: CUDA where torch sees a "
        "GPU, else the CPU); recorded in each run's repro.json, not part of its id",
    )


def _tensorboard_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tensorboard",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write each run's curve and training log as TensorBoard events to "
        "RUN_DIR/tensorboard/ (tensorboard --logdir RESULTS)",
    )


def _human_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per key of the simulated human's config, with its meaning and default."""
    for key in HUMAN_KEYS:
        field = SimulatedHumanConfig.model_fields[key]
        flag = "--" + key.replace("_", "-")
        kind = field.annotation
        if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
            kind = next(k for k in typing.get_args(kind) if k is not type(None))  # X | None
        if typing.get_origin(kind) is typing.Literal:
            options = {"choices": typing.get_args(kind)}
        elif kind in (int, float):
            options = {"type": kind}
        else:  # a nested config, given as a YAML mapping
            options = {"type": _mapping_argument, "metavar": "MAPPING"}
        default = field.get_default(call_default_factory=True)
        shown = "" if default is None else f" (default: {default})"  # None: told by the text
        parser.add_argument(flag, **options, help=f"{field.description}{shown}")


def _mapping_argument(text: str) -> dict:
    """A nested config of the human given as a YAML mapping, e.g. '{rate: 0.02}'."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = None
    if not isinstance(value, dict):  # argparse names the flag and exits 2
        raise argparse.ArgumentTypeError(
            f"expected a YAML mapping like '{{rate: 0.02}}', got {text!r}"
        )
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="benchsuite",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=_HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"benchsuite {_version()}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of bad input")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    listing = _command(commands, "list", "registered algorithms, humans and tasks")
    listing.add_argument(
        "name", nargs="?", help="one entry: its config keys, types, defaults and meanings"
    )
    _json_flag(listing)
    listing.set_defaults(handler=cmd_list)

    run = _command(commands, "run", "run a suite (resumable); results in RESULTS/NAME")
    run.add_argument("suite", help="a suite file, e.g. suites/smoke.yaml")
    run.add_argument(
        "--workers",
        type=_positive_int,
        help="local worker processes, or Ray CPUs (default: the number of cores)",
    )
    run.add_argument(
        "--executor", choices=("local", "ray"), default="local", help="where the runs execute"
    )
    run.add_argument("--address", help="an existing Ray cluster (with --executor ray)")
    _results_flag(run, "the results folder; the suite's runs go to RESULTS/NAME")
    _set_flag(run)
    run.add_argument("--dry-run", action="store_true", help="print the plan, run nothing")
    run.add_argument("--force", action="store_true", help="redo every run")
    run.add_argument("--retry-failed", action="store_true", help="redo the failed runs")
    _device_flag(run)
    _tensorboard_flag(run)
    run.set_defaults(handler=cmd_run)

    report = _command(
        commands, "report", "the leaderboard, comparisons and plots of a results folder"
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
        "--out",
        metavar="OUT",
        help="where report.md, report.json and plots go (default: RESULTS/report)",
    )
    report.add_argument("--no-plots", action="store_true", help="write no plots")
    report.add_argument("--suite", metavar="FILE", help="report exactly the runs FILE plans now")
    _set_flag(report)
    report.add_argument(
        "--latest", action="store_true", help="the newest config of each label, the rest dropped"
    )
    report.set_defaults(handler=cmd_report)

    validate = _command(commands, "validate", "check a suite file; exit 2 if invalid")
    validate.add_argument("file", help="a suite file")
    _set_flag(validate)
    validate.set_defaults(handler=cmd_validate)

    evaluation = _command(
        commands, "evaluate", "a finished run's saved policy on its fixed evaluation goals again"
    )
    evaluation.add_argument("run", help="a run folder, e.g. results/bench/RUN_ID")
    evaluation.add_argument(
        "--episodes", type=_positive_int, help="goals to play (default: the run's eval_episodes)"
    )
    evaluation.add_argument(
        "--until-success",
        action=argparse.BooleanOptionalAction,
        help="end each episode at its first success (default: the run's eval_until_success)",
    )
    evaluation.add_argument(
        "--goals",
        choices=("fixed", "train"),
        default="fixed",
        help="fixed: the held-out evaluation goals every run of the task plays (the run's "
        "final success); train: the first goals of the run's training env, its own seed",
    )
    _json_flag(evaluation)
    evaluation.set_defaults(handler=cmd_evaluate)

    training = _command(commands, "train", "train one algorithm on one task and seed")
    training.add_argument("--task", required=True, help="a task name (benchsuite list)")
    training.add_argument("--algorithm", required=True, help="a mapping, e.g. '{algo: pvp}'")
    training.add_argument(
        "--human", help="a mapping, e.g. '{epsilon: 0.05, kappa: 0.1}' (default: a perfect one)"
    )
    _budget_flags(training)
    _seed_flag(training)
    training.add_argument("--save", metavar="PATH", help="write the final policy to this path")
    _device_flag(training)
    _json_flag(training)
    training.set_defaults(handler=cmd_train)

    study = _group(commands, "study", "Optuna studies of a suite's settings", "study_command")
    study_run = _command(study, "run", "run or resume a study (STUDY.yaml)")
    study_show = _command(study, "show", "the state of a study; runs and creates nothing")
    for sub in (study_run, study_show):
        sub.add_argument("study", help="a study file, e.g. suites/ratio-study.yaml")
        sub.add_argument(
            "--storage", help="an SQLAlchemy URL or journal:PATH (default: RESULTS/studies/NAME.db)"
        )
        _results_flag(sub, "the results folder of the trials' runs")
        _set_flag(sub)
    study_run.add_argument(
        "--n-trials",
        type=_positive_int,
        help="run until the study holds N finished trials in all (default: the file's n_trials)",
    )
    study_run.add_argument("--workers", type=_positive_int, default=1, help="worker processes")
    _device_flag(study_run)
    _tensorboard_flag(study_run)
    study_run.set_defaults(handler=cmd_study_run)
    _json_flag(study_show)
    study_show.set_defaults(handler=cmd_study_show)

    human = _group(commands, "human", "simulated humans, measured", "human_command")
    inspect = _command(human, "inspect", "a human over a stand-in agent: its figures")
    inspect.add_argument("--task", required=True, help="a task name (benchsuite list)")
    _human_flags(inspect)
    inspect.add_argument(
        "--agent", choices=AGENTS, default="random", help="the stand-in agent that proposes"
    )
    inspect.add_argument(
        "--agent-scale",
        type=float,
        help="noise std of noisy-expert (default 0.1), action scale of slow-expert (default 0.5)",
    )
    inspect.add_argument("--steps", type=_positive_int, default=2000, help="env steps to play")
    _seed_flag(inspect)
    _horizon_flag(inspect)
    inspect.add_argument(
        "--gamma", type=float, default=0.99, help="the discount of the bound's 1 / (1 - gamma)"
    )
    _json_flag(inspect)
    inspect.set_defaults(handler=cmd_human_inspect)

    calibrate = _command(
        human,
        "calibrate",
        "intervention rates over random, expert, noisy and slow agents, per task",
    )
    calibrate.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    _human_flags(calibrate)
    calibrate.add_argument(
        "--steps", type=_positive_int, default=1000, help="env steps per task and agent"
    )
    _seed_flag(calibrate)
    calibrate.add_argument(
        "--format", choices=("table", "markdown", "json"), default="table", help="what is printed"
    )
    calibrate.set_defaults(handler=cmd_human_calibrate)

    collect = _command(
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
    _budget_flags(collect)
    _seed_flag(collect)
    _results_flag(collect, "datasets go to RESULTS/datasets")
    collect.add_argument("--force", action="store_true", help="replace an existing dataset")
    collect.set_defaults(handler=cmd_collect)

    dataset = _group(commands, "dataset", "datasets of human interventions", "dataset_command")
    dataset_inspect = _command(dataset, "inspect", "a dataset's data-quality figures")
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
    dataset_list = _command(dataset, "list", "the datasets in RESULTS/datasets")
    for sub in (dataset_inspect, dataset_list):
        _results_flag(sub, "the results folder whose datasets/ holds them")
        _json_flag(sub)
    dataset_inspect.set_defaults(handler=cmd_dataset_inspect)
    dataset_list.set_defaults(handler=cmd_dataset_list)

    experts = _command(commands, "experts", "measure each task's scripted expert")
    experts.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    experts.add_argument(
        "--episodes", type=_positive_int, default=10, help="episodes per task, one per fixed goal"
    )
    _horizon_flag(experts)
    _json_flag(experts)
    experts.set_defaults(handler=cmd_experts)

    perf = _command(commands, "perf", "training speed of PVP-TD3 against stock SB3 TD3")
    perf.add_argument("--task", default="reach-v3", help="the task both train on")
    perf.add_argument(
        "--warmup", type=_positive_int, default=1000, help="env steps before the timing"
    )
    perf.add_argument("--steps", type=_positive_int, default=3000, help="timed env steps per round")
    perf.add_argument(
        "--rounds", type=_positive_int, default=2, help="alternating rounds of each (A B A B)"
    )
    _seed_flag(perf)
    perf.add_argument("--out", default="results/perf.json", help="the JSON file written")
    perf.set_defaults(handler=cmd_perf)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("benchsuite")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "(not installed)"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _interrupt)
    try:
        return args.handler(args)
    except BadInput as error:
        if args.debug:
            traceback.print_exc()
        errors.print(f"[bold red]error:[/] {error}", highlight=False)
        return 2
    except KeyboardInterrupt:
        errors.print(
            "interrupted: the finished runs are kept; the runs in flight are left pending "
            "(the same command resumes them)",
            highlight=False,
        )
        return 130


def _interrupt(signum, frame) -> None:
    """Ctrl-C, or SIGTERM (what `timeout` and cluster schedulers send): the processes this
    command started (workers, the progress queue's manager) are killed first, so that nothing
    outlives the command and no with-block waits for a run to finish; the runs in flight write
    no summary and stay pending."""
    for child in multiprocessing.active_children():
        child.kill()
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.exit(main())
