"""`human inspect` (a simulated human over a stand-in agent: its figures), `human
calibrate` (its intervention rates over stand-in agents, per task), `human judge` (the
figures of the human, a person or a simulated one, who made a dataset) and `human fit` (a
simulated human fitted to that dataset, and whether the fit holds)."""

import argparse
import json
from pathlib import Path

from rich.table import Table

from benchsuite.cli.catalog import installed_tasks
from benchsuite.cli.flags import (
    command,
    group,
    horizon_flag,
    human_flags,
    human_spec,
    json_flag,
    positive_int,
    results_flag,
    seed_flag,
)
from benchsuite.cli.render import FIGURE_MEANINGS, console, fmt
from benchsuite.errors import BadInput
from benchsuite.humans import make_human
from benchsuite.humans.rules import RULES
from benchsuite.humans.simulated import task_rule
from benchsuite.inspection import AGENTS
from benchsuite.registry import TASKS


def cmd_human_inspect(args: argparse.Namespace) -> int:
    from benchsuite.inspection import inspect_human

    task = TASKS.get(args.task)
    spec = human_spec(args)
    agent, policy = args.agent, None
    if args.agent_run is not None:
        agent, policy = f"run {args.agent_run}", _saved_agent(Path(args.agent_run), task)
    with console.status(f"running the human over a {agent} agent on {task.name}"):
        report = inspect_human(
            task,
            spec,
            agent,
            args.agent_scale,
            args.steps,
            args.seed,
            args.horizon,
            args.gamma,
            policy,
        )
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    human = (
        ", ".join(f"{key}={value}" for key, value in spec.items() if key != "model") or "defaults"
    )
    table = Table(
        title=f"simulated human ({human}) over a {agent} agent on {task.name}, "
        f"{report['steps']} steps, seed {args.seed}"
    )
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_column("meaning")
    for key, meaning in FIGURE_MEANINGS.items():
        table.add_row(key, fmt(report[key]), meaning)
    console.print(table)
    return 0


def _saved_agent(run_dir: Path, task):
    """The deterministic policy a finished run on `task` saved."""
    from benchsuite.saved import load_policy

    algorithm, run_task, _ = load_policy(run_dir)
    if run_task.name != task.name:
        raise BadInput(f"--agent-run {run_dir}: a run on {run_task.name}, not on {task.name}")
    return algorithm.act


def cmd_human_calibrate(args: argparse.Namespace) -> int:
    from benchsuite.inspection import calibrate

    spec = human_spec(args)
    if args.tasks:
        tasks = [TASKS.get(name) for name in args.tasks]
    else:  # the tasks whose actions the human's rule can judge
        tasks = [t for t in installed_tasks() if task_rule(spec.get("rule"), t) in t.rules]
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
            fmt(row["slow-expert_success"]),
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


JUDGE_FIGURES = {
    "steps": "recorded steps",
    "intervention_rate": "psi: share of the steps in the human's control",
    "takeovers": "takeovers started",
    "epsilon_hat": "the human's own violating actions, per step in control",
    "kappa_hat": "violating proposals let through, per free decision on one",
    "false_alarm_hat": "takeovers on a compliant proposal, per free decision on one",
    "takeover_length_mean": "steps per takeover (mean)",
    "takeover_length_max": "steps of the longest takeover",
    "reaction_delay_mean": "steps from the first violating proposal to the takeover (mean)",
    "delay_read": "the reaction delay the decisions are read with",
    "violations_discounted": "S: discounted violations per episode",
    "bound": "(kappa + epsilon psi) / (1 - gamma)",
}


def _dataset_and_task(args: argparse.Namespace):
    from benchsuite.datasets.store import datasets_root, read_dataset

    dataset = read_dataset(args.dataset, datasets_root(args.results))
    return dataset, TASKS.get(dataset.task)


def cmd_human_judge(args: argparse.Namespace) -> int:
    from benchsuite.datasets.judge import judge

    dataset, task = _dataset_and_task(args)
    with console.status(f"judging {dataset.id} with the intention rule of {task.name}"):
        report = judge(dataset, task, args.rule, args.threshold, args.windows, args.delay)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    table = Table(
        title=f"the human of {dataset.id}, judged by rule {report['rule']} "
        f"(threshold {fmt(report['threshold'])})"
    )
    for column in ("figure", "value", "meaning"):
        table.add_column(column, justify="right" if column == "value" else "left")
    for key, meaning in JUDGE_FIGURES.items():
        table.add_row(key, fmt(report[key]), meaning)
    console.print(table)
    windows = Table(title="per stretch of the run (fatigue shows as a drift)")
    keys = ("intervention_rate", "epsilon_hat", "kappa_hat", "false_alarm_hat")
    for column in ("from step", *keys):
        windows.add_column(column, justify="right")
    for window in report["windows"]:
        windows.add_row(str(window["first_step"]), *(fmt(window[key]) for key in keys))
    console.print(windows)
    for key, drift in report["drift"].items():
        if drift["slope"] is None:
            verdict = f"too few outcomes ({drift['n']}) for a trend"
        else:
            found = "drift detected" if drift["detected"] else "no drift detected"
            verdict = (
                f"slope {drift['slope']:+.3f} [{drift['low']:+.3f}, {drift['high']:+.3f}] "
                f"from the run's start to its end: {found}"
            )
        console.print(f"{key}: {verdict}", highlight=False)
    return 0


def cmd_human_fit(args: argparse.Namespace) -> int:
    from benchsuite.datasets.fit import fit
    from benchsuite.datasets.fit_check import fit_holds

    dataset, task = _dataset_and_task(args)
    fatigue = {"auto": None, "yes": True, "no": False}[args.fatigue]
    with console.status(f"fitting a simulated human to {dataset.id}"):
        config = fit(dataset, task, args.rule, args.threshold, args.windows, fatigue)
        check = None if args.no_check else fit_holds(dataset, task, config, args.seed)
    fitted = config.model_dump(mode="json", exclude_defaults=True)
    if args.json:
        print(json.dumps({"config": {"model": "simulated", **fitted}, "check": check}, indent=2))
        return 0
    flow = ", ".join(f"{key}: {json.dumps(_rounded(value))}" for key, value in fitted.items())
    console.print(f"human: {{model: simulated, {flow}}}", highlight=False, soft_wrap=True)
    if check is None:
        return 0
    table = Table(
        title=f"the fit replayed over the {check['episodes']} recorded episodes' proposals "
        f"(seed {check['seed']}): fitted minus person, {check['level']:.0%} intervals for "
        "all figures together"
    )
    for column in ("figure", "person", "fitted", "interval", "within"):
        table.add_column(column, justify="left" if column == "figure" else "right")
    for name, entry in check["figures"].items():
        interval = "-" if entry["low"] is None else f"[{entry['low']:+.3f}, {entry['high']:+.3f}]"
        within = {True: "yes", False: "NO", None: "-"}[entry["within"]]
        table.add_row(name, fmt(entry["person"]), fmt(entry["fitted"]), interval, within)
    console.print(table)
    console.print("the fit holds" if check["holds"] else "the fit does NOT hold on every figure")
    return 0


def _rounded(value):
    """A fitted value as printed for a suite: floats to 4 decimals (--json gives them whole)."""
    if isinstance(value, float):
        return round(value, 4)
    if isinstance(value, dict):
        return {key: _rounded(item) for key, item in value.items()}
    return value


def _dataset_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", help="TASK/NAME-vN, as `benchsuite dataset list` shows them")
    results_flag(parser, "the results folder whose datasets/ holds it")
    parser.add_argument(
        "--rule",
        choices=sorted(RULES),
        help="the intention rule C that judges (default: the one the dataset's human used)",
    )
    parser.add_argument(
        "--threshold", type=float, help="the rule's threshold (default: the dataset's)"
    )
    parser.add_argument(
        "--windows",
        type=positive_int,
        default=5,
        help="equal stretches of the run whose figures show fatigue (default: 5)",
    )


def _describe_spec(spec: dict) -> str:
    return (
        ", ".join(f"{key}={value}" for key, value in spec.items() if key != "model") or "defaults"
    )


def add_human(commands) -> None:
    """`benchsuite human inspect|calibrate|judge|fit`."""
    human = group(
        commands,
        "human",
        "humans measured: simulated ones, and those behind a dataset",
        "human_command",
    )
    inspect = command(human, "inspect", "a human over a stand-in agent: its figures")
    inspect.add_argument("--task", required=True, help="a task name (benchsuite list)")
    human_flags(inspect)
    inspect.add_argument(
        "--agent", choices=AGENTS, default="random", help="the stand-in agent that proposes"
    )
    inspect.add_argument(
        "--agent-run",
        metavar="RUN_DIR",
        help="a finished run on --task: its saved policy proposes, in place of --agent",
    )
    inspect.add_argument(
        "--agent-scale",
        type=float,
        help="noise std of noisy-expert (default 0.1), action scale of slow-expert (default 0.5)",
    )
    inspect.add_argument("--steps", type=positive_int, default=2000, help="env steps to play")
    seed_flag(inspect)
    horizon_flag(inspect)
    inspect.add_argument(
        "--gamma", type=float, default=0.99, help="the discount of the bound's 1 / (1 - gamma)"
    )
    json_flag(inspect)
    inspect.set_defaults(handler=cmd_human_inspect)

    calibrate = command(
        human,
        "calibrate",
        "intervention rates over random, expert, noisy and slow agents, per task",
    )
    calibrate.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    human_flags(calibrate)
    calibrate.add_argument(
        "--steps", type=positive_int, default=1000, help="env steps per task and agent"
    )
    seed_flag(calibrate)
    calibrate.add_argument(
        "--format", choices=("table", "markdown", "json"), default="table", help="what is printed"
    )
    calibrate.set_defaults(handler=cmd_human_calibrate)

    judged = command(
        human,
        "judge",
        "the figures of the human who made a dataset (a person's or a simulated human's)",
    )
    _dataset_flags(judged)
    judged.add_argument(
        "--delay",
        type=int,
        help="the reaction delay to read decisions with (default: the most frequent one)",
    )
    json_flag(judged)
    judged.set_defaults(handler=cmd_human_judge)

    fitted = command(human, "fit", "a simulated human fitted to a dataset, and its check")
    _dataset_flags(fitted)
    fitted.add_argument(
        "--fatigue",
        choices=("auto", "yes", "no"),
        default="auto",
        help="fit fatigue: where the judge detects a rise of epsilon or kappa (auto), "
        "always, never (default: auto)",
    )
    fitted.add_argument(
        "--no-check", action="store_true", help="skip the replay that checks the fit"
    )
    fitted.add_argument(
        "--seed", type=int, help="the replay's seed (default: one past the dataset's own)"
    )
    json_flag(fitted)
    fitted.set_defaults(handler=cmd_human_fit)
