"""Study files: a suite (the base runs: tasks, humans, one algorithm, seeds, budget) with a
`study:` section: the search space over the algorithm's config, the objectives, how many
trials, the sampler and the pruner. Validated like suites (file, line, field path, close
names; exit code 2), `extends:` and `--set` included.

    name: ratio-study
    extends: base/meta-world.yaml
    humans: {imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}}
    algorithms: {pvp_reweight: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}}
    study:
      n_trials: 12
      objectives: [{metric: final_success, direction: maximize}]
      sampler: {type: tpe, seed: 0}
      pruner: {type: median}
      params:
        ratio.human_to_agent: {type: float, low: 0.5, high: 8.0, log: true}
"""

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from benchsuite.algorithms import validate_algorithm
from benchsuite.config import Suite, validate_suite
from benchsuite.errors import BadInput
from benchsuite.located import describe, locate, read_yaml
from benchsuite.studies.space import FloatParam, Param, apply, base_values, outside, suggest

SUCCESS_METRICS = ("final_success", "success_auc")
"""The metrics a trial's intermediate reports (its running mean success) can stand for."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Objective(_Strict):
    metric: Literal["final_success", "success_auc", "human_steps", "violations"] = Field(
        description="final_success: IQM of the runs' final success (the leaderboard's); "
        "success_auc: mean area under the success curve over env steps, in [0, 1]; "
        "human_steps: mean human-controlled steps per run; violations: mean discounted S"
    )
    direction: Literal["maximize", "minimize"]


class Sampler(_Strict):
    type: Literal["tpe", "gp", "grid", "random"] = "tpe"
    seed: int | None = 0


class Pruner(_Strict):
    type: Literal["median", "successive_halving", "threshold", "none"] = "median"
    n_startup_trials: int = Field(2, ge=0, description="median: trials before it prunes")
    n_warmup_steps: int = Field(0, ge=0, description="median, threshold: steps before it prunes")
    min_resource: int = Field(1, ge=1, description="successive_halving")
    reduction_factor: int = Field(3, ge=2, description="successive_halving")
    lower: float | None = Field(None, description="threshold: prune below this value")


class StudySpec(_Strict):
    n_trials: int = Field(ge=1, description="finished trials (complete or pruned) to reach")
    timeout: float | None = Field(None, gt=0.0, description="seconds; no trial starts after")
    objectives: list[Objective] = Field(
        default_factory=lambda: [Objective(metric="final_success", direction="maximize")],
        min_length=1,
    )
    sampler: Sampler = Field(default_factory=Sampler)
    pruner: Pruner | None = Field(None, description="default: median; none with 2+ objectives")
    params: dict[str, Param] = Field(min_length=1)
    enqueue_base: bool = Field(True, description="first trial: the base algorithm's values")
    enqueue: list[dict[str, Any]] = Field(default_factory=list)

    @model_validator(mode="after")
    def _consistent(self) -> "StudySpec":
        several = len(self.objectives) > 1
        (first, *_) = self.objectives
        on_success = first.metric in SUCCESS_METRICS and first.direction == "maximize"
        if self.pruner is None:
            self.pruner = Pruner(type="median" if on_success and not several else "none")
        elif several and self.pruner.type != "none":
            raise ValueError("pruner: Optuna cannot prune a multi-objective study; use none")
        elif not on_success and self.pruner.type != "none":
            raise ValueError(
                "pruner: a trial reports its running mean success, so pruning needs the "
                "objective final_success or success_auc, maximised; use none"
            )
        if self.pruner.type == "threshold" and self.pruner.lower is None:
            raise ValueError("pruner: threshold needs lower")
        names = list(self.params)
        for index, (name, param) in enumerate(self.params.items()):
            for condition in param.when:
                if condition not in names[:index]:
                    raise ValueError(
                        f"params.{name}.when: {condition!r} is not a param listed before it"
                    )
        if self.sampler.type == "grid":
            for name, param in self.params.items():
                if isinstance(param, FloatParam) and param.step is None:
                    raise ValueError(f"params.{name}: the grid sampler needs a step (or choices)")
                if param.when:
                    raise ValueError(f"params.{name}: the grid sampler takes no conditional params")
            for index, trial in enumerate(self.enqueue):
                if set(trial) != set(names):
                    raise ValueError(f"enqueue[{index}]: the grid sampler needs every param")
        for index, trial in enumerate(self.enqueue):
            unknown = sorted(set(trial) - set(names))
            if unknown:
                raise ValueError(f"enqueue[{index}]: not params of the study: {unknown}")
        return self

    @property
    def prunes(self) -> bool:
        return self.pruner is not None and self.pruner.type != "none"


def load_study(path: Path | str, overrides: Sequence[str] = ()) -> tuple[Suite, StudySpec]:
    """(the base suite, the study section) of a study file; every problem at once."""
    path = Path(path)
    data, lines = read_yaml(path, overrides)
    section = data.pop("study", None)
    problems: list[str] = []
    if not isinstance(section, dict):
        problems.append(
            locate(
                path,
                lines,
                ("study",),
                "study: missing or not a mapping (a study file is a suite with a study: "
                "section: params, objectives, n_trials; see docs/studies.md)",
            )
        )
    suite: Suite | None = None
    try:
        suite = validate_suite(data, path, lines)
    except BadInput as error:
        problems.append(str(error))
    if suite is not None and suite.seed_rounds is not None:
        problems.append(
            locate(
                path,
                lines,
                ("seeds",),
                "seeds: rounds of seeds are for `benchsuite run`; a study's trials run a fixed "
                "list of seeds (seeds: N or [..])",
            )
        )
    if suite is not None and len(suite.algorithms) != 1:
        problems.append(
            locate(
                path,
                lines,
                ("algorithms",),
                f"algorithms: a study tunes one algorithm configuration, got "
                f"{len(suite.algorithms)} ({', '.join(suite.algorithms)})",
            )
        )
    spec: StudySpec | None = None
    if isinstance(section, dict):
        try:
            spec = StudySpec.model_validate(section)
        except ValidationError as error:
            problems += [
                describe(problem, path, lines, StudySpec, ("study",)) for problem in error.errors()
            ]
    if problems or suite is None or spec is None:
        raise BadInput("\n".join(problems))
    _check_first_trials(suite, spec, path, lines)
    return suite, spec


PROBES = 32


def _check_first_trials(suite: Suite, spec: StudySpec, path: Path, lines: dict) -> None:
    """The trials enqueued up front must make valid algorithm configs, in the search space;
    and the space must be able to make one (a misspelt path never does)."""
    import optuna

    ((name, base),) = suite.algorithms.items()
    checks: list[tuple[tuple, dict]] = []
    if spec.enqueue_base:
        checks.append((("algorithms", name), base_values(spec.params, base)))
    checks += [(("study", "enqueue", i), values) for i, values in enumerate(spec.enqueue)]
    for where, values in checks:
        try:
            validate_algorithm(apply(base, values), f"algorithms.{name} with {values}")
        except BadInput as error:
            raise BadInput(locate(path, lines, where, str(error))) from None
        problem = outside(spec.params, values)
        if problem:
            raise BadInput(locate(path, lines, where, f"{values}: {problem}"))
    probe = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    errors = []
    for _ in range(PROBES):
        values = suggest(probe.ask(), spec.params)
        try:
            validate_algorithm(apply(base, values), f"algorithms.{name} with {values}")
            return
        except BadInput as error:
            errors.append(str(error))
    raise BadInput(
        locate(
            path,
            lines,
            ("study", "params"),
            f"study.params: none of {PROBES} random points of the space makes a valid "
            f"config of algorithms.{name}, for example: {errors[0]}",
        )
    )
