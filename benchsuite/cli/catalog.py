"""`list` (the registered algorithms, humans and tasks, one entry's config keys) and
`experts` (each task's scripted expert, measured)."""

import argparse
import json
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from rich.table import Table

from benchsuite.cli.flags import (
    command,
    horizon_flag,
    json_flag,
    positive_int,
)
from benchsuite.cli.render import console
from benchsuite.errors import UnknownName
from benchsuite.registry import ALGORITHMS, HUMANS, TASKS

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
        entry: dict[str, Any] = {
            "kind": registry.kind,
            "name": name,
            "origin": registry.origin(name),
        }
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


def _entry_summary(obj) -> str:
    """A task's own description, or the first paragraph of a class's docstring, whole."""
    if not isinstance(obj, type) and callable(getattr(obj, "describe", None)):
        return obj.describe()
    paragraph = (obj.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(paragraph.split())


def config_fields(model) -> list[dict]:
    """A pydantic config model's keys: name, type, default (None: required) and description."""
    fields = []
    for key, field in model.model_fields.items():
        if field.is_required():
            default, required = None, True
        else:
            default, required = field.get_default(call_default_factory=True), False
        if isinstance(default, BaseModel):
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


def installed_tasks() -> list:
    """The registered tasks that can run here (an optional extra may be missing)."""
    return [task for task in map(TASKS.get, TASKS.names()) if task.unavailable() is None]


def cmd_experts(args: argparse.Namespace) -> int:
    from benchsuite.experts import measure_expert

    tasks = [TASKS.get(name) for name in args.tasks] if args.tasks else installed_tasks()
    reports = []
    with console.status("measuring experts") as status:
        for task in tasks:
            status.update(f"measuring the expert on {task.name}")
            reports.append(
                measure_expert(
                    task, args.episodes, args.horizon, args.checkpoint, args.action, args.seed
                )
            )
    if args.json:
        print(json.dumps([r.as_dict() for r in reports], indent=2))
        return 0
    expert = "scripted experts" if args.checkpoint is None else f"expert {args.checkpoint}"
    table = Table(
        title=f"{expert} ({args.action} action), {args.episodes} fixed evaluation goals per task"
    )
    columns = {
        "task": lambda r: r.task,
        "success": lambda r: f"{r.success_rate:.2f}",
        "steps to success (mean / max)": lambda r: (
            "-"
            if r.mean_steps_to_success is None
            else f"{r.mean_steps_to_success:.0f} / {r.max_steps_to_success}"
        ),
        "steps": lambda r: f"{r.mean_steps:.0f}",
        "return": lambda r: f"{r.mean_return:.0f}",
        "cost": lambda r: "-" if r.mean_cost is None else f"{r.mean_cost:.1f}",
        "route": lambda r: "-" if r.route_completion is None else f"{r.route_completion:.2f}",
        "std 10/50/90%": lambda r: (
            "-"
            if r.std_quantiles is None
            else "; ".join("/".join(f"{q:.3f}" for q in dim) for dim in r.std_quantiles)
        ),
        "steps/s": lambda r: f"{r.steps_per_s:.0f}",
    }
    measured = {
        "cost": any(r.mean_cost is not None for r in reports),
        "route": any(r.route_completion is not None for r in reports),
        "std 10/50/90%": any(r.std_quantiles is not None for r in reports),
    }
    shown = [name for name in columns if measured.get(name, True)]
    for column in shown:
        table.add_column(column, justify="left" if column == "task" else "right")
    for r in reports:
        style = None if r.success_rate >= 0.9 else "yellow"
        table.add_row(*(columns[name](r) for name in shown), style=style)
    console.print(table)
    return 0


def add_list(commands) -> None:
    """`benchsuite list [NAME]`."""
    listing = command(commands, "list", "registered algorithms, humans and tasks")
    listing.add_argument(
        "name", nargs="?", help="one entry: its config keys, types, defaults and meanings"
    )
    json_flag(listing)
    listing.set_defaults(handler=cmd_list)


def add_experts(commands) -> None:
    """`benchsuite experts`."""
    experts = command(commands, "experts", "measure each task's expert alone")
    experts.add_argument("--tasks", nargs="+", metavar="TASK", help="default: all tasks")
    experts.add_argument(
        "--episodes", type=positive_int, default=10, help="episodes per task, one per fixed goal"
    )
    experts.add_argument(
        "--checkpoint",
        type=Path,
        metavar="PATH",
        help="an SB3 PPO file as the expert (a simulated human's expert: {checkpoint: PATH}); "
        "default: each task's own",
    )
    experts.add_argument(
        "--action",
        choices=("mean", "sample"),
        default="mean",
        help="act with the expert's action, or a draw from its Gaussian (default: mean)",
    )
    experts.add_argument("--seed", type=int, default=0, help="the draws' seed (default: 0)")
    horizon_flag(experts)
    json_flag(experts)
    experts.set_defaults(handler=cmd_experts)
