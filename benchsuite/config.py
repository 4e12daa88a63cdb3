"""Suites: the YAML schema as pydantic models, loading with `extends:` and `--set` overrides,
and errors that name the file, the line, the field path, what was expected and close names.

    name: smoke                       # results go to <results>/<name>/
    description: one line
    extends: base.yaml                # optional: a base suite this one overrides, key by key
    seeds: [0, 1, 2]                  # or a count (3 means [0, 1, 2]), or rounds of seeds:
                                      # {min: 5, max: 20, step: 5} with decide: (docs/suites.md)
    budget: {env_steps: 10000, eval_every: 2000, eval_episodes: 10, human_steps: null}
    tasks: [reach-v3, drawer-close-v3]
    humans:     {careful: {model: simulated, epsilon: 0.0, kappa: 0.0}}
    algorithms:
      pvp: {algo: pvp}
      pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
    datasets:                         # optional: recipes of the datasets recorded humans read
      pvp-imperfect-v0: {algorithm: {algo: pvp}, human: {epsilon: 0.05, kappa: 0.1}, seed: 0}
    decide:                           # optional: the comparisons the suite is run to decide
      alpha: 0.05                     # family-wise error rate over comparisons and rounds
      comparisons: [{algorithm: pvp_2to1, vs: pvp}]

Nothing runs until the whole suite is valid: `load_suite` raises one BadInput listing every
problem found.
"""

import difflib
import typing
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StrictInt,
    StringConstraints,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from benchsuite.algorithms import algorithm_class
from benchsuite.algorithms.base import Algorithm
from benchsuite.budget import Budget
from benchsuite.datasets.recipe import DatasetRecipe
from benchsuite.datasets.store import NAME_PATTERN
from benchsuite.errors import BadInput, UnknownName
from benchsuite.humans import human_class
from benchsuite.humans.simulated import SimulatedHumanConfig, with_task_rule
from benchsuite.registry import TASKS


def _known_task(name: str) -> str:
    try:
        reason = TASKS.get(name).unavailable()
    except UnknownName as error:
        raise ValueError(str(error)) from None
    if reason is not None:
        raise ValueError(reason)
    return name


TaskName = Annotated[str, AfterValidator(_known_task)]


class SeedRounds(BaseModel):
    """Seeds in rounds: `min` seeds first, then `step` more to every cell until each of the
    suite's comparisons (`decide:`) is resolved or `max` seeds are run. Seeds are 0 .. n-1."""

    model_config = ConfigDict(extra="forbid")

    min: int = Field(gt=0, description="seeds of the first round")
    max: int = Field(gt=0, description="the most seeds a cell gets")
    step: int = Field(gt=0, description="seeds added to every cell per round")

    @model_validator(mode="after")
    def _ordered(self) -> "SeedRounds":
        if self.max < self.min:
            raise ValueError(f"max ({self.max}) must not be below min ({self.min})")
        return self

    def counts(self) -> list[int]:
        """The number of seeds of each round: min, min + step, ..., max."""
        return [*range(self.min, self.max, self.step), self.max]


class Comparison(BaseModel):
    """One comparison the report decides: `algorithm` minus `vs` in IQM of final success. A
    side that lists several algorithms stands for the best of them (the highest IQM, chosen
    again in every bootstrap resample)."""

    model_config = ConfigDict(extra="forbid")

    algorithm: str | list[str] = Field(description="an algorithm of the suite, or a group")
    vs: str | list[str] = Field(description="the reference: an algorithm, or a group")
    name: str | None = Field(None, description="how the report calls it")

    def members(self) -> tuple[list[str], list[str]]:
        return _as_list(self.algorithm), _as_list(self.vs)

    @property
    def label(self) -> str:
        if self.name:
            return self.name
        x, y = self.members()
        return f"{_side_label(x)} vs {_side_label(y)}"


def _as_list(side: str | list[str]) -> list[str]:
    return [side] if isinstance(side, str) else list(side)


def _side_label(members: list[str]) -> str:
    return members[0] if len(members) == 1 else f"best of ({', '.join(members)})"


class Decide(BaseModel):
    """The comparisons a suite is run to decide, and their family-wise error rate."""

    model_config = ConfigDict(extra="forbid")

    alpha: float = Field(0.05, gt=0.0, lt=1.0, description="family-wise error rate")
    vs: str | None = Field(None, description="every other algorithm against this one")
    comparisons: list[Comparison] = Field(default_factory=list)

    @model_validator(mode="after")
    def _something(self) -> "Decide":
        if self.vs is None and not self.comparisons:
            raise ValueError("name a reference (vs: ALGO) or comparisons: [...]")
        return self

    def expanded(self, algorithms: list[str]) -> list[Comparison]:
        """The comparisons, `vs` spelt out against each other algorithm."""
        if self.vs is None:
            return list(self.comparisons)
        against = [Comparison(algorithm=a, vs=self.vs) for a in algorithms if a != self.vs]
        return against + self.comparisons


def _seeds_kind(value) -> str:
    """Which form `seeds:` takes, so that an error speaks of that form only."""
    if isinstance(value, dict | SeedRounds):
        return "rounds"
    return "count" if isinstance(value, int) else "list"


class Suite(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    seeds: Annotated[
        Annotated[list[StrictInt], Tag("list")]
        | Annotated[StrictInt, Tag("count")]
        | Annotated[SeedRounds, Tag("rounds")],
        Discriminator(_seeds_kind),
    ]
    budget: Budget
    tasks: list[TaskName] = Field(min_length=1)
    humans: dict[str, dict[str, Any]] = Field(default_factory=dict)
    algorithms: dict[str, dict[str, Any]] = Field(min_length=1)
    datasets: dict[Annotated[str, StringConstraints(pattern=NAME_PATTERN)], DatasetRecipe] = Field(
        default_factory=dict, description="recipes of the datasets that recorded humans read"
    )
    decide: Decide | None = Field(None, description="the comparisons the suite decides")

    @property
    def seed_rounds(self) -> SeedRounds | None:
        return self.seeds if isinstance(self.seeds, SeedRounds) else None

    @property
    def seed_list(self) -> list[int]:
        """The seeds a plan of the suite runs (the first round's with rounds of seeds)."""
        rounds = self.seed_rounds
        return list(range(rounds.min)) if rounds else self.seeds

    def with_seeds(self, count: int) -> "Suite":
        """The suite with seeds 0 .. count-1 (one round of a suite with rounds of seeds)."""
        return self.model_copy(update={"seeds": list(range(count))})

    def comparisons(self) -> list[Comparison]:
        return self.decide.expanded(list(self.algorithms)) if self.decide else []

    @field_validator("tasks")
    @classmethod
    def _distinct_tasks(cls, tasks: list[str]) -> list[str]:
        repeated = sorted({task for task in tasks if tasks.count(task) > 1})
        if repeated:
            raise ValueError(f"tasks listed twice: {', '.join(repeated)}")
        return tasks

    @field_validator("seeds")
    @classmethod
    def _seed_list(cls, seeds: list[int] | int | SeedRounds) -> list[int] | SeedRounds:
        if isinstance(seeds, SeedRounds):
            return seeds
        if isinstance(seeds, int):
            if seeds < 1:
                raise ValueError("a seed count must be at least 1")
            return list(range(seeds))
        if not seeds or len(set(seeds)) != len(seeds):
            raise ValueError("seeds must be a non-empty list of distinct integers")
        return seeds


def load_suite(path: Path | str, overrides: list[str] = ()) -> Suite:
    """Reads, merges (`extends:`), overrides (`--set KEY=VALUE`) and validates a suite."""
    data, lines = read_suite_file(Path(path), overrides)
    return validate_suite(data, Path(path), lines)


def read_suite_file(path: Path, overrides: list[str] = ()) -> tuple[dict, dict[tuple, str]]:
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


def validate_suite(data: dict, path: Path, lines: dict[tuple, Any] | None = None) -> Suite:
    lines = lines or {}
    problems: list[str] = []
    try:
        suite = Suite.model_validate(data)
    except ValidationError as error:
        problems += [_describe(problem, path, lines, Suite) for problem in error.errors()]
        suite = None
    for section, check in (("humans", _check_human), ("algorithms", _check_algorithm)):
        entries = data.get(section)
        if isinstance(entries, dict):
            for name, spec in entries.items():
                problems += check(spec, (section, name), path, lines)
    recipes = data.get("datasets")
    if isinstance(recipes, dict):
        for name, recipe in recipes.items():
            if isinstance(recipe, dict) and isinstance(recipe.get("algorithm"), dict):
                where = ("datasets", name, "algorithm")
                found = _check_algorithm(recipe["algorithm"], where, path, lines)
                if not found and not algorithm_class(recipe["algorithm"]).uses_human:
                    message = f"{_dotted(where)}: {recipe['algorithm']['algo']} uses no human"
                    found = [_located(path, lines, where, message + ": nothing to record")]
                problems += found
    if not problems:
        problems += _check_recorded_humans(suite, path, lines)
        problems += _check_rules_fit_tasks(suite, path, lines)
        problems += _check_decide(suite, path, lines)
    if not problems and not suite.humans:
        for name, spec in suite.algorithms.items():
            if algorithm_class(spec).uses_human:
                problems.append(
                    _located(
                        path,
                        lines,
                        ("algorithms", name),
                        f"algorithms.{name}: {spec['algo']} learns from a human; humans: is empty",
                    )
                )
    if problems:
        raise BadInput("\n".join(problems))
    return suite


def _check_recorded_humans(suite: Suite, path: Path, lines: dict) -> list[str]:
    """Every algorithm that learns from a human must take in a recorded human's dataset."""
    recorded = [name for name, spec in suite.humans.items() if human_class(spec).dataset(spec)]
    if not recorded:
        return []
    problems = []
    for name, spec in suite.algorithms.items():
        cls = algorithm_class(spec)
        if cls.uses_human and cls.preload is Algorithm.preload:
            message = (
                f"algorithms.{name}: {spec['algo']} cannot learn from a recorded human's "
                f"dataset (humans: {', '.join(recorded)})"
            )
            problems.append(_located(path, lines, ("algorithms", name), message))
    return problems


def _check_rules_fit_tasks(suite: Suite, path: Path, lines: dict) -> list[str]:
    """Every simulated human's rule (its own or each task's default), the recipes' humans
    included, must judge each task's actions, with a threshold in that rule's range."""
    humans = []
    for name, spec in suite.humans.items():
        humans += [
            (("humans", name, *where), inner)
            for where, inner in human_class(spec).simulated_specs(spec)
        ]
    humans += [
        (("datasets", name, "human"), recipe.human.model_dump())
        for name, recipe in suite.datasets.items()
    ]
    problems: list[str] = []
    for where, spec in humans:
        config = SimulatedHumanConfig.model_validate(spec)
        for task in suite.tasks:
            try:
                with_task_rule(config, TASKS.get(task))
            except BadInput as error:
                problem = _located(path, lines, where, f"{_dotted(where)}: {error}")
                if problem not in problems:  # one per family for a threshold
                    problems.append(problem)
    return problems


def _check_decide(suite: Suite, path: Path, lines: dict) -> list[str]:
    """The comparisons name algorithms of the suite, and no side holds its other side's;
    rounds of seeds need comparisons to decide."""
    if suite.decide is None:
        if suite.seed_rounds is not None:
            message = (
                "seeds: rounds of seeds add seeds until the suite's comparisons are decided; "
                "name them in decide: (for example decide: {vs: ALGO})"
            )
            return [_located(path, lines, ("seeds",), message)]
        return []
    known = list(suite.algorithms)
    problems = []

    def unknown(name: str, where: tuple) -> None:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=2, cutoff=0.5)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            message = (
                f"{_dotted(where)}: unknown algorithm {name!r}{hint} (known: {', '.join(known)})"
            )
            problems.append(_located(path, lines, where, message))

    if suite.decide.vs is not None:
        unknown(suite.decide.vs, ("decide", "vs"))
    for index, comparison in enumerate(suite.decide.comparisons):
        where = ("decide", "comparisons", index)
        x, y = comparison.members()
        for side, members in (("algorithm", x), ("vs", y)):
            for name in members:
                unknown(name, (*where, side))
        if set(x) & set(y):
            shared = ", ".join(sorted(set(x) & set(y)))
            problems.append(
                _located(path, lines, where, f"{_dotted(where)}: {shared} on both sides")
            )
    return problems


def run_count(suite: Suite) -> int:
    """tasks x humans x algorithms x seeds, an algorithm without a human counted once per
    task and seed."""
    per_task_seed = sum(
        len(suite.humans) if algorithm_class(spec).uses_human else 1
        for spec in suite.algorithms.values()
    )
    return per_task_seed * len(suite.tasks) * len(suite.seed_list)


def _check_human(spec, where: tuple, path: Path, lines: dict) -> list[str]:
    if not isinstance(spec, dict):
        return [_located(path, lines, where, f"{_dotted(where)}: expected a mapping")]
    try:
        cls = human_class(spec)
    except UnknownName as error:
        return [_located(path, lines, (*where, "model"), f"{_dotted(where)}.model: {error}")]
    return _validate_with(cls.Config, spec, where, path, lines)


def _check_algorithm(spec, where: tuple, path: Path, lines: dict) -> list[str]:
    if not isinstance(spec, dict):
        return [_located(path, lines, where, f"{_dotted(where)}: expected a mapping")]
    try:
        cls = algorithm_class(spec, _dotted(where))
    except UnknownName as error:
        return [_located(path, lines, (*where, "algo"), f"{_dotted(where)}.algo: {error}")]
    except BadInput as error:
        return [_located(path, lines, where, str(error))]
    return _validate_with(cls.Config, spec, where, path, lines)


def _validate_with(model: type[BaseModel], spec: dict, where: tuple, path, lines) -> list[str]:
    try:
        model.model_validate(spec)
    except ValidationError as error:
        return [_describe(problem, path, lines, model, where) for problem in error.errors()]
    return []


def _describe(problem: dict, path: Path, lines: dict, model, prefix: tuple = ()) -> str:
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
    return _located(path, lines, full, f"{_dotted(full) or '(top level)'}: {message}")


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


def _dotted(loc: tuple) -> str:
    return ".".join(f"[{part}]" if isinstance(part, int) else str(part) for part in loc).replace(
        ".[", "["
    )


def _located(path: Path, lines: dict, loc: tuple, message: str) -> str:
    """Prefixes `message` with FILE:LINE of the nearest located ancestor of `loc`."""
    for depth in range(len(loc), -1, -1):
        where = lines.get(tuple(loc[:depth]))
        if where is not None:
            return f"{where}: {message}"
    return f"{path}: {message}"


# ----------------------------------------------------------------------- reading the YAML


def _read_with_extends(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict]:
    data, lines = _read_yaml(path)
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


def _read_yaml(path: Path) -> tuple[dict, dict[tuple, str]]:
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
    lines: dict[tuple, str] = {}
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
