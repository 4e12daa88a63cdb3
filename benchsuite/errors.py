"""Errors that mean "the input is wrong": the CLI prints them without a traceback and exits 2."""

import difflib
from collections.abc import Iterable


class BadInput(Exception):
    """A user-facing error in a name, a flag, a file or a value. The message says what to fix."""


class UnknownName(BadInput, KeyError):
    """A name that is not registered (a task, algorithm or human), with the close matches."""

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        self.kind, self.name = kind, name
        self.known = sorted(known)
        self.close = difflib.get_close_matches(name, self.known, n=3, cutoff=0.6)
        message = f"unknown {kind} {name!r}"
        if self.close:
            message += f"; did you mean {', '.join(map(repr, self.close))}?"
        else:
            shown = ", ".join(self.known[:12]) + (", ..." if len(self.known) > 12 else "")
            message += f"; known {kind}s: {shown or '(none registered)'}"
        super().__init__(message)

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]


def from_validation_error(error, where: str) -> BadInput:
    """A pydantic ValidationError as one readable BadInput: each field path, what was wrong."""
    lines = []
    for problem in error.errors():
        path = ".".join(str(part) for part in problem["loc"]) or "(top level)"
        message = problem["msg"]
        if problem["type"] == "extra_forbidden":
            message = "unknown key"
        if problem["type"] == "literal_error":
            message = f"{message.replace('Input should be', 'expected')}"
        given = problem.get("input")
        shown = "" if problem["type"] in ("missing", "extra_forbidden") else f" (got {given!r})"
        lines.append(f"{where}.{path}: {message}{shown}")
    return BadInput("\n".join(lines))
