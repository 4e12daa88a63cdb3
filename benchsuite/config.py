"""Suites: the YAML schema as pydantic models and the checks across its sections; read with
`extends:` and `--set` overrides, and their errors named by file, line, field path, what was
expected and close names, through benchsuite.located.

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
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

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
from benchsuite.budget import Budget
from benchsuite.datasets.recipe import DatasetRecipe
from benchsuite.datasets.store import NAME_PATTERN
from benchsuite.errors import BadInput, UnknownName
from benchsuite.humans import human_class
from benchsuite.humans.simulated import SimulatedHumanConfig, on_task
from benchsuite.located import Lines, describe, dotted, locate, problems_of, read_yaml
from benchsuite.registry import TASKS
from benchsuite.verdicts.error import look_alphas
from benchsuite.verdicts.signflip import smallest_p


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
    """One comparison the report decides: `algorithm` minus `vs` in the task-balanced mean of
    final success. A side that lists several algorithms stands for the best of them."""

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
    """The comparisons a suite is run to decide, and how (docs/suites.md, "Verdicts")."""

    model_config = ConfigDict(extra="forbid")

    alpha: float = Field(
        0.05, gt=0.0, lt=1.0, description="family-wise error rate over comparisons and looks"
    )
    vs: str | None = Field(None, description="every other algorithm against this one")
    comparisons: list[Comparison] = Field(default_factory=list)
    delta: float | None = Field(
        None,
        gt=0.0,
        le=1.0,
        description="the smallest difference in success that matters: within it, equivalent",
    )
    power: float = Field(0.8, gt=0.0, lt=1.0, description="the power seeds are planned for")
    spending: Literal["obrien-fleming", "pocock"] = Field(
        "obrien-fleming", description="how alpha is spent over rounds of seeds (Lan-DeMets)"
    )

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
        if isinstance(self.seeds, SeedRounds):
            return list(range(self.seeds.min))
        assert isinstance(self.seeds, list), "the validator turns a count into a list"
        return self.seeds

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


def load_suite(path: Path | str, overrides: Sequence[str] = ()) -> Suite:
    """Reads, merges (`extends:`), overrides (`--set KEY=VALUE`) and validates a suite."""
    data, lines = read_yaml(Path(path), overrides)
    return validate_suite(data, Path(path), lines)


def validate_suite(data: dict, path: Path, lines: Lines | None = None) -> Suite:
    lines = lines or {}
    problems: list[str] = []
    suite: Suite | None = None
    try:
        suite = Suite.model_validate(data)
    except ValidationError as error:
        problems += [describe(problem, path, lines, Suite) for problem in error.errors()]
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
                    message = f"{dotted(where)}: {recipe['algorithm']['algo']} uses no human"
                    found = [locate(path, lines, where, message + ": nothing to record")]
                problems += found
    if suite is not None and not problems:
        problems += _check_recorded_humans(suite, path, lines)
        problems += _check_rules_fit_tasks(suite, path, lines)
        problems += _check_decide(suite, path, lines)
        if not problems and not suite.humans:
            problems += _check_humans_given(suite, path, lines)
    if problems or suite is None:
        raise BadInput("\n".join(problems))
    return suite


def _check_humans_given(suite: Suite, path: Path, lines: Lines) -> list[str]:
    """A suite without humans may only hold algorithms that use none."""
    return [
        locate(
            path,
            lines,
            ("algorithms", name),
            f"algorithms.{name}: {spec['algo']} learns from a human; humans: is empty",
        )
        for name, spec in suite.algorithms.items()
        if algorithm_class(spec).uses_human
    ]


def _check_recorded_humans(suite: Suite, path: Path, lines: dict) -> list[str]:
    """Every algorithm that learns from a human must take in a recorded human's dataset."""
    recorded = [name for name, spec in suite.humans.items() if human_class(spec).dataset_name(spec)]
    if not recorded:
        return []
    problems = []
    for name, spec in suite.algorithms.items():
        cls = algorithm_class(spec)
        if cls.uses_human and not cls.preloads_datasets:
            message = (
                f"algorithms.{name}: {spec['algo']} cannot learn from a recorded human's "
                f"dataset (humans: {', '.join(recorded)})"
            )
            problems.append(locate(path, lines, ("algorithms", name), message))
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
                on_task(config, TASKS.get(task))
            except BadInput as error:
                problem = locate(path, lines, where, f"{dotted(where)}: {error}")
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
            return [locate(path, lines, ("seeds",), message)]
        return []
    known = list(suite.algorithms)
    problems = []

    def unknown(name: str, where: tuple) -> None:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=2, cutoff=0.5)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            message = (
                f"{dotted(where)}: unknown algorithm {name!r}{hint} (known: {', '.join(known)})"
            )
            problems.append(locate(path, lines, where, message))

    if suite.seed_rounds is not None and suite.decide.delta is None:
        message = (
            "decide.delta: rounds of seeds need the smallest difference that matters, to stop "
            "at equivalence and to plan their seeds (for example delta: 0.1)"
        )
        problems.append(locate(path, lines, ("decide",), message))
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
            problems.append(locate(path, lines, where, f"{dotted(where)}: {shared} on both sides"))
    return problems or _check_decidable(suite, path, lines)


def _check_decidable(suite: Suite, path: Path, lines: dict) -> list[str]:
    """Each comparison can be decided at some look: seeds x tasks pairs whose exact test's
    smallest p reaches the look's alpha at Holm's first step (a side of several algorithms
    divides it by the pairs of its members)."""
    decide = suite.decide
    assert decide is not None
    comparisons = suite.comparisons()
    tested = len(comparisons) * max(1, len(suite.humans))
    groups = max(len(c.members()[0]) * len(c.members()[1]) for c in comparisons)

    def decidable(counts: list[int]) -> bool:
        alphas = look_alphas(counts, decide.alpha, decide.spending)
        return any(
            groups * smallest_p(count * len(suite.tasks)) <= alpha / tested
            for count, alpha in zip(counts, alphas, strict=True)
        )

    rounds = suite.seed_rounds
    counts = rounds.counts() if rounds else [len(suite.seed_list)]
    if decidable(counts):
        return []
    fewest = next(
        n for n in range(counts[-1] + 1, 10_000) if decidable([*counts[:-1], n] if rounds else [n])
    )
    pairs = counts[-1] * len(suite.tasks)
    message = (
        f"seeds: {counts[-1]} seeds x {len(suite.tasks)} task{'s' * (len(suite.tasks) > 1)} "
        f"give at most {pairs} pairs, where the exact test's smallest p "
        f"({groups * smallest_p(pairs):.3g}) cannot reach the level of "
        f"{tested} comparison{'s' * (tested > 1)} (alpha {decide.alpha:g}): no "
        f"verdict is possible; the fewest seeds that could give one: {fewest}"
        + (" (as max)" if rounds else "")
    )
    return [locate(path, lines, ("seeds",), message)]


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
        return [locate(path, lines, where, f"{dotted(where)}: expected a mapping")]
    try:
        cls = human_class(spec)
    except UnknownName as error:
        return [locate(path, lines, (*where, "model"), f"{dotted(where)}.model: {error}")]
    return problems_of(cls.Config, spec, path, lines, where)


def _check_algorithm(spec, where: tuple, path: Path, lines: dict) -> list[str]:
    if not isinstance(spec, dict):
        return [locate(path, lines, where, f"{dotted(where)}: expected a mapping")]
    try:
        cls = algorithm_class(spec, dotted(where))
    except UnknownName as error:
        return [locate(path, lines, (*where, "algo"), f"{dotted(where)}.algo: {error}")]
    except BadInput as error:
        return [locate(path, lines, where, str(error))]
    return problems_of(cls.Config, spec, path, lines, where)
