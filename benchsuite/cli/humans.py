"""`human inspect` (a simulated human over a stand-in agent: its figures) and `human
calibrate` (its intervention rates over stand-in agents, per task)."""

import argparse
import json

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
    seed_flag,
)
from benchsuite.cli.render import FIGURE_MEANINGS, console, fmt
from benchsuite.errors import BadInput
from benchsuite.humans import make_human
from benchsuite.humans.simulated import task_rule
from benchsuite.inspection import AGENTS
from benchsuite.registry import TASKS


def cmd_human_inspect(args: argparse.Namespace) -> int:
    from benchsuite.inspection import inspect_human

    task = TASKS.get(args.task)
    spec = human_spec(args)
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
        table.add_row(key, fmt(report[key]), meaning)
    console.print(table)
    return 0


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


def _describe_spec(spec: dict) -> str:
    return (
        ", ".join(f"{key}={value}" for key, value in spec.items() if key != "model") or "defaults"
    )


def add_human(commands) -> None:
    """`benchsuite human inspect|calibrate`."""
    human = group(commands, "human", "simulated humans, measured", "human_command")
    inspect = command(human, "inspect", "a human over a stand-in agent: its figures")
    inspect.add_argument("--task", required=True, help="a task name (benchsuite list)")
    human_flags(inspect)
    inspect.add_argument(
        "--agent", choices=AGENTS, default="random", help="the stand-in agent that proposes"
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
