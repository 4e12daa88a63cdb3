"""Result files, written atomically: a temporary file in the same folder, then a rename, so a
reader (or a killed process) never sees half a file."""

import csv
import io
import json
import os
import socket
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


UMASK = _umask()  # read once, at import, before any thread could create a file meanwhile


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path beside `path` to write; it replaces `path` when the block ends, or is
    removed if the block raises. The file gets the mode a plain open() gives (0666 less the
    umask): mkstemp's 0600 would hide results from the other users of a shared folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + path.suffix
    )
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        temporary.chmod(0o666 & ~UMASK)
        temporary.replace(path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    with replacing(path) as temporary, temporary.open("w") as file:
        file.write(text)
        file.flush()
        os.fsync(file.fileno())


def write_json(path: Path, data) -> None:
    write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_csv(path: Path, rows: list[dict]) -> None:
    """Rows as CSV, the union of their keys as columns (None as an empty cell)."""
    columns: list[str] = []
    for row in rows:
        columns += [key for key in row if key not in columns]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, buffer.getvalue())


def write_yaml(path: Path, data) -> None:
    write_text(path, yaml.safe_dump(data, sort_keys=False))


def read_curve(run_dir: Path) -> dict[str, np.ndarray]:
    """A run's curve.csv as one array per column (an empty cell as NaN)."""
    return read_csv_columns(run_dir / "curve.csv")


def read_csv_columns(path: Path) -> dict[str, np.ndarray]:
    """A CSV file of numbers as one array per column (an empty cell as NaN; no file: {})."""
    if not path.is_file():
        return {}
    with path.open() as file:
        rows = list(csv.DictReader(file))
    if not rows:
        return {}
    return {
        key: np.array([float(row[key]) if row[key] not in ("", None) else np.nan for row in rows])
        for key in rows[0]
    }


def read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def append_json_line(path: Path, record: dict) -> None:
    """Adds a record to a JSON-lines log with one append-mode write call (on a local file
    system the lines of two commands do not mix); a last line that a kill cut short is ended
    first, so it spoils no other record."""
    path.parent.mkdir(parents=True, exist_ok=True)
    line = json.dumps(record, allow_nan=False) + "\n"
    descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        if os.fstat(descriptor).st_size and not path.read_bytes().endswith(b"\n"):
            line = "\n" + line
        os.write(descriptor, line.encode())
    finally:
        os.close(descriptor)


def read_json_lines(path: Path) -> list[dict]:
    """A JSON-lines log's records ([] if there is none; a line cut short is left out)."""
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return []
    records = []
    for line in lines:
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


CLAIM_POLL_S = 2.0
"""How often a process that waits for another one's claim looks again (seconds)."""


class Claim:
    """A run's claim file, created exclusively: two `run` commands on one results folder
    train each run once between them. A claim whose process is gone (killed, even by
    kill -9) on this host is stale and taken over."""

    def __init__(self, run_dir: Path):
        self.path = run_dir / "claim"

    def acquire(self) -> bool:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                handle = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                if not self._stale():
                    return False
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(handle, "w") as file:
                json.dump(this_process(), file)
            return True
        return False

    def release(self) -> None:
        self.path.unlink(missing_ok=True)

    def _stale(self) -> bool:
        owner = read_json(self.path)
        # being written right now, or unreadable: not ours to take
        return bool(owner) and owner_gone(owner)


def this_process() -> dict:
    """Who owns a claim or a running trial: {"host", "pid"}."""
    return {"pid": os.getpid(), "host": socket.gethostname()}


def owner_gone(owner: dict) -> bool:
    """Whether the owner ({"host", "pid"}) ran on this host and its process is gone; an
    owner on another host is never taken for gone."""
    if owner.get("host") != socket.gethostname():
        return False
    try:
        os.kill(int(owner["pid"]), 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False
