"""Located YAML: configs read with the line of each key, and pydantic's errors rendered as
'FILE:LINE: field.path: what was wrong (got X); did you mean ...? (allowed: ...)'.

Suites (benchsuite.config), studies (benchsuite.studies.config) and the configs given on the
command line (`--algorithm '{algo: pvp}'`, `--human '{...}'`) are validated through it, so a
typo reads the same wherever it is made: in a file its line leads the message, on the command
line the flag does (`--algorithm.ratoi: unknown key 'ratoi'; did you mean 'ratio'? ...`).

    data, lines = read_yaml(path, ["budget.env_steps=2000"])  # `extends:` and `--set` applied
    problems = problems_of(Suite, data, path, lines)           # one message per problem
"""

import difflib
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, Tag, ValidationError

from benchsuite.errors import BadInput

Lines = dict[tuple, str]
"""Where each key path of a config is written: 'FILE:LINE', or '--set KEY=VALUE'."""


# ---------------------------------------------------------------------------------- reading


def read_yaml(path: Path, overrides: Sequence[str] = ()) -> tuple[dict, Lines]:
    """The file's data with its `extends:` base merged in and the overrides applied, and
    where each key path is written ('FILE:LINE', or '--set KEY=VALUE')."""
    data, lines = _read_with_extends(path)
    for override in overrides:
        key, value = _parse_override(override)
        _set_path(data, key, value)
        for located in [loc for loc in lines if loc[: len(key)] == tuple(key)]:
            del lines[located]  # the file's lines no longer hold what is under this key
        lines[tuple(key)] = f"--set {override}"
    return data, lines


def _read_with_extends(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict]:
    data, lines = _read_one(path)
    base = data.pop("extends", None)
    if base is None:
        return data, lines
    if not isinstance(base, str):
        raise BadInput(f"{lines.get(('extends',), path)}: extends: expected a file name")
    base_path = (path.parent / base).resolve()
    if base_path in seen:
        raise BadInput(f"{path}: extends: {base} extends itself (a cycle)")
    base_data, base_lines = _read_with_extends(base_path, (*seen, path.resolve()))
    return _merge(base_data, data), {**base_lines, **lines}


def _merge(base: dict, override: dict) -> dict:
    """Mappings merge key by key; any other value of `override` replaces the base's."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _read_one(path: Path) -> tuple[dict, Lines]:
    """The file's mapping and, for each key path, 'FILE:LINE' where it is written."""
    if not path.is_file():
        raise BadInput(f"{path}: no such file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise BadInput(f"{path}: cannot be read as UTF-8 text ({error})") from None
    try:
        node = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        raise BadInput(f"{where}: not valid YAML: {getattr(error, 'problem', error)}") from None
    if data is None:
        raise BadInput(
            f"{path}: the file is empty; a suite is a mapping (name, seeds, budget, ...)"
        )
    if not isinstance(data, dict):
        raise BadInput(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    lines: Lines = {}
    _index_lines(node, (), path, lines)
    return data, lines


def _index_lines(node, loc: tuple, path: Path, lines: dict) -> None:
    lines[loc] = f"{path}:{node.start_mark.line + 1}"
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            _index_lines(value, (*loc, key.value), path, lines)
            lines[(*loc, key.value)] = f"{path}:{key.start_mark.line + 1}"
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _index_lines(item, (*loc, i), path, lines)


def _parse_override(text: str) -> tuple[list[str], Any]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise BadInput(f"--set {text}: expected KEY=VALUE, for example budget.env_steps=2000")
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        raise BadInput(f"--set {text}: the value is not valid YAML") from None
    return key.strip().split("."), parsed


def _set_path(data: dict, key: list[str], value) -> None:
    node = data
    for part in key[:-1]:
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise BadInput(f"--set {'.'.join(key)}: {part} is not a mapping")
        node = child
    node[key[-1]] = value


# ------------------------------------------------------------------------------- validating


def validate(model: type[BaseModel], data: dict, where: str):
    """`data` validated by `model`, or one BadInput listing every problem, each field path
    led by `where` (a flag, or the config's place in a suite: `algorithms.pvp`)."""
    try:
        return model.model_validate(data)
    except ValidationError as error:
        problems = [describe(problem, None, {}, model, (where,)) for problem in error.errors()]
        raise BadInput("\n".join(problems)) from None


def problems_of(
    model: type[BaseModel], data, path: Path, lines: Lines, prefix: tuple = ()
) -> list[str]:
    """What is wrong with `data` as a `model`, written at `prefix` of the file: one message
    per problem, none if it is valid."""
    try:
        model.model_validate(data)
    except ValidationError as error:
        return [describe(problem, path, lines, model, prefix) for problem in error.errors()]
    return []


def describe(
    problem: Mapping[str, Any], path: Path | None, lines: Lines, model, prefix: tuple = ()
) -> str:
    """One problem as 'FILE:LINE: field.path: what was wrong (got X); did you mean ...'."""
    loc = _data_path(problem["loc"], model)
    full = (*prefix, *loc)
    kind = problem["type"]
    if kind == "extra_forbidden":
        allowed = _keys_at(model, loc[:-1])
        message = f"unknown key {loc[-1]!r}"
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=3, cutoff=0.5)
        message += f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        message += f" (allowed: {', '.join(allowed)})" if allowed else ""
    elif kind == "missing":
        message = "missing (required)"
    else:
        message = problem["msg"].replace("Input should be", "expected").replace("Value error, ", "")
        if kind.startswith("literal") or "enum" in kind:
            message = message.replace("expected", "expected one of", 1)
        if kind != "value_error":
            message += f" (got {problem.get('input')!r})"
    return locate(path, lines, full, f"{dotted(full) or '(top level)'}: {message}")


def _data_path(loc: tuple, model) -> tuple:
    """pydantic's error location less the tags it adds for unions (`fixed` of a ratio)."""
    path, current = [], model
    for part in loc:
        options = _models_in(current)
        if (
            isinstance(part, str)
            and part not in _field_names(options)
            and (_is_tag(part, options) or part in _union_tags(current))
        ):
            continue
        path.append(part)
        if isinstance(part, str) and part in _field_names(options):
            current = _field_annotation(options, part)
        else:
            current = _item_annotation(current)
    return tuple(path)


def _item_annotation(annotation):
    """What a key of a dict (or an index of a list) holds: dict[str, X] and list[X] give X."""
    for arg in (annotation, *typing.get_args(annotation)):
        origin = typing.get_origin(arg)
        if origin in (dict, list):
            return typing.get_args(arg)[-1]
    return None


def _keys_at(model, loc: tuple) -> list[str]:
    current = model
    for part in loc:
        current = _field_annotation(_models_in(current), part)
    return sorted(_field_names(_models_in(current)))


def _models_in(annotation) -> list[type[BaseModel]]:
    """The pydantic models an annotation may hold (unions, Optional, Annotated, lists, dicts)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    found: list[type[BaseModel]] = []
    for arg in typing.get_args(annotation):
        found += _models_in(arg)
    return found


def _field_names(models: list[type[BaseModel]]) -> set[str]:
    return {name for model in models for name in model.model_fields}


def _field_annotation(models: list[type[BaseModel]], part):
    for model in models:
        if isinstance(part, str) and part in model.model_fields:
            return model.model_fields[part].annotation
    return None


def _union_tags(annotation) -> set[str]:
    """The tags of a union whose members are told apart by a function (`seeds:`)."""
    return {
        meta.tag
        for arg in typing.get_args(annotation)
        for meta in getattr(arg, "__metadata__", ())
        if isinstance(meta, Tag)
    }


def _is_tag(part: str, models: list[type[BaseModel]]) -> bool:
    """Whether `part` is the discriminator value of one of the union members."""
    for model in models:
        for field in model.model_fields.values():
            args = typing.get_args(field.annotation)
            if typing.get_origin(field.annotation) is typing.Literal and part in args:
                return True
    return False


def dotted(loc: tuple) -> str:
    return ".".join(f"[{part}]" if isinstance(part, int) else str(part) for part in loc).replace(
        ".[", "["
    )


def locate(path: Path | None, lines: Lines, loc: tuple, message: str) -> str:
    """Prefixes `message` with FILE:LINE of the nearest located ancestor of `loc`, else with
    the file (no file: a config of the command line, whose `where` leads its field paths)."""
    for depth in range(len(loc), -1, -1):
        where = lines.get(tuple(loc[:depth]))
        if where is not None:
            return f"{where}: {message}"
    return message if path is None else f"{path}: {message}"
