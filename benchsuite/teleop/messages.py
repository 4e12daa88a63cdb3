"""The messages the page sends, checked before they reach the run.

    {"type": "command", "takeover": true, "action": [dx, dy, dz, grip]}   every change, and
                                                                          a few times a second
    {"type": "pause"} / {"type": "resume"}

Anything else (not JSON, not an object, an unknown type, wrong types, NaN or infinite
numbers, values outside the action box, the wrong number of them, more than MAX_BYTES) is a
RejectedMessage: the server logs it and counts it, the run goes on.
"""

import json
import math
from dataclasses import dataclass
from typing import Literal

MAX_BYTES = 4096
"""The longest message read; the server refuses longer frames before parsing them."""


class RejectedMessage(ValueError):
    """A message that is not one of the page's: its reason is logged."""


@dataclass(frozen=True)
class Command:
    """The person's latest command: whether they hold the takeover key, and their action."""

    takeover: bool
    action: tuple[float, ...]


@dataclass(frozen=True)
class Control:
    """A pause or resume button."""

    kind: Literal["pause", "resume"]


def _no_constant(name: str) -> float:
    raise RejectedMessage(f"non-finite number {name}")


def parse(data: str | bytes, action_dim: int) -> Command | Control:
    """The page's message `data` as a Command or a Control; a RejectedMessage otherwise."""
    if len(data) > MAX_BYTES:
        raise RejectedMessage(f"message of {len(data)} bytes (at most {MAX_BYTES})")
    try:
        message = json.loads(data, parse_constant=_no_constant)
    except RejectedMessage:
        raise
    except (ValueError, UnicodeDecodeError) as error:
        raise RejectedMessage(f"not JSON ({error})") from None
    if not isinstance(message, dict):
        raise RejectedMessage(f"not a JSON object but {type(message).__name__}")
    kind = message.get("type")
    if kind in ("pause", "resume") and len(message) == 1:
        return Control(kind)
    if kind != "command":
        raise RejectedMessage(f"unknown message type {str(kind)[:40]!r}")
    if set(message) != {"type", "takeover", "action"}:
        raise RejectedMessage(f"a command has takeover and action, got {sorted(message)[:8]}")
    takeover, action = message["takeover"], message["action"]
    if not isinstance(takeover, bool):
        raise RejectedMessage(f"takeover is not true or false but {type(takeover).__name__}")
    if not isinstance(action, list) or len(action) != action_dim:
        raise RejectedMessage(f"action is not a list of {action_dim} numbers")
    values = []
    for value in action:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise RejectedMessage(f"action holds a {type(value).__name__}, not a number")
        value = float(value)
        if not math.isfinite(value) or not -1.0 <= value <= 1.0:
            raise RejectedMessage(f"action value {value} outside [-1, 1]")
        values.append(value)
    return Command(takeover, tuple(values))
