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
