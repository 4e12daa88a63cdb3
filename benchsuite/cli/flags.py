"""The flags several commands share, the help formatter, and the reading of the values
they give (mappings, budgets, simulated humans)."""

import argparse
import types
import typing
from typing import Any

from benchsuite.budget import Budget
from benchsuite.devices import DEVICES
from benchsuite.errors import BadInput
from benchsuite.humans.simulated import SimulatedHumanConfig


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Every flag's help ends with its default, where it has one to show."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "default" in text or default in (None, False, [], argparse.SUPPRESS):
            return text
        if not action.option_strings:
            return text
        return f"{text} (default: {default})"


def command(commands, name: str, text: str) -> argparse.ArgumentParser:
    return commands.add_parser(name, help=text, description=text, formatter_class=HelpFormatter)


def group(commands, name: str, text: str, dest: str):
    return command(commands, name, text).add_subparsers(dest=dest, required=True, metavar="COMMAND")


def json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")


def set_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a value of the file, e.g. budget.env_steps=2000 (repeatable)",
    )


def results_flag(parser: argparse.ArgumentParser, text: str = "the results folder") -> None:
    parser.add_argument("--results", default="results", metavar="DIR", help=text)


def seed_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="the random seed")


def horizon_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--horizon", type=positive_int, help="steps per episode (default: the task's)"
    )


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number above 0, got {text}") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be a number above 0, got {text}")
    return value


def probability(text: str) -> float:
    """A number strictly between 0 and 1 (a level, a power)."""
    value = positive_float(text)
    if not value < 1.0:
        raise argparse.ArgumentTypeError(f"must be a number between 0 and 1, got {text}")
    return value


COMMAND_BUDGET = {"env_steps": 10_000, "eval_every": 2_000}
"""What `train` and `collect` take for the budget keys that a suite must give."""


def budget_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per key of the budget, with its meaning and default from the model."""
    for key, field in Budget.model_fields.items():
        flag = "--" + key.replace("_", "-")
        default = COMMAND_BUDGET.get(key, field.default)
        text = field.description or key
        if bool in (field.annotation, *typing.get_args(field.annotation)):
            shown = "" if default is None else f" (default: {'on' if default else 'off'})"
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, help=text + shown)
        else:
            shown = "" if default is None else f" (default: {default})"
            parser.add_argument(flag, type=positive_int, help=text + shown)


def budget_of(args: argparse.Namespace) -> Budget:
    """The budget of the command's flags: those given, COMMAND_BUDGET, the model's defaults."""
    given = {key: getattr(args, key) for key in Budget.model_fields}
    return Budget(**{**COMMAND_BUDGET, **{k: v for k, v in given.items() if v is not None}})


def device_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--device",
        choices=DEVICES,
        default="cpu",
        help="where the torch learners compute (default: cpu; auto: CUDA where torch sees a "
        "GPU, else the CPU); recorded in each run's repro.json, not part of its id",
    )


def tensorboard_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tensorboard",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write each run's curve and training log as TensorBoard events to "
        "RUN_DIR/tensorboard/ (tensorboard --logdir RESULTS)",
    )


HUMAN_KEYS = [key for key in SimulatedHumanConfig.model_fields if key != "model"]


def human_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per key of the simulated human's config, with its meaning and default."""
    for key in HUMAN_KEYS:
        field = SimulatedHumanConfig.model_fields[key]
        flag = "--" + key.replace("_", "-")
        kind = field.annotation
        if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
            kind = next(k for k in typing.get_args(kind) if k is not type(None))  # X | None
        options: dict[str, Any]
        if typing.get_origin(kind) is typing.Literal:
            options = {"choices": typing.get_args(kind)}
        elif kind in (int, float):
            options = {"type": kind}
        elif typing.get_origin(kind) is list:  # of numbers: --std-floor 0.1 0.4
            options = {"type": typing.get_args(kind)[0], "nargs": "+"}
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


def human_spec(args: argparse.Namespace) -> dict:
    """The simulated human of the command's human flags (those given; the rest default)."""
    spec = {"model": "simulated"}
    spec.update({key: getattr(args, key) for key in HUMAN_KEYS if getattr(args, key) is not None})
    return spec


def parse_mapping(text: str, flag: str) -> dict:
    """A YAML/JSON mapping given on the command line, e.g. '{algo: pvp_reweight}'."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise BadInput(f"{flag}: not a YAML mapping ({error.problem})") from None
    if not isinstance(value, dict):
        raise BadInput(f"{flag}: expected a mapping like '{{algo: pvp}}', got {text!r}")
    return value


def video_flags(parser: argparse.ArgumentParser, episodes_flag: str, episodes_help: str) -> None:
    """--video PATH and how it is rendered; `episodes_flag`: the flag of how many episodes."""
    parser.add_argument(
        "--video",
        metavar="PATH",
        help="render the episodes offscreen to this MP4, who was in control marked on every "
        "frame (needs EGL or OSMesa: docs/video.md)",
    )
    parser.add_argument(
        episodes_flag, type=positive_int, default=1, metavar="N", help=episodes_help
    )
    parser.add_argument(
        "--frame-every",
        type=positive_int,
        default=1,
        metavar="K",
        help="render every K-th step (a 320x240 frame costs about 0.25 s of CPU: docs/video.md)",
    )
    parser.add_argument(
        "--video-size", default="320x240", metavar="WxH", help="frame size in pixels, both even"
    )
