"""The search space: params are dotted paths into the algorithm's config
(`ratio.human_to_agent`), sampled in the order of the file; a param with `when` is sampled only
when the earlier params it names took the given values (conditional spaces: the schedule's
end points only when `ratio.mode` is scheduled)."""

import copy
import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from benchsuite.algorithms import validate_algorithm


class _Param(BaseModel):
    model_config = ConfigDict(extra="forbid")

    when: dict[str, Any] = Field(
        default_factory=dict,
        description="sampled only when these earlier params hold these values (or lists of them)",
    )


class FloatParam(_Param):
    type: Literal["float"]
    low: float
    high: float
    log: bool = False
    step: float | None = Field(None, gt=0.0)

    @model_validator(mode="after")
    def _range(self) -> "FloatParam":
        if self.low >= self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        if self.log and (self.low <= 0.0 or self.step is not None):
            raise ValueError("log: needs low > 0 and no step")
        return self


class IntParam(_Param):
    type: Literal["int"]
    low: int
    high: int
    log: bool = False
    step: int = Field(1, ge=1)

    @model_validator(mode="after")
    def _range(self) -> "IntParam":
        if self.low >= self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        if self.log and (self.low <= 0 or self.step != 1):
            raise ValueError("log: needs low > 0 and step 1")
        return self


class CategoricalParam(_Param):
    type: Literal["categorical"]
    choices: list[str | bool | int | float] = Field(min_length=1)


Param = Annotated[FloatParam | IntParam | CategoricalParam, Field(discriminator="type")]


def active(param, chosen: dict[str, Any]) -> bool:
    for path, wanted in param.when.items():
        options = wanted if isinstance(wanted, list) else [wanted]
        if path not in chosen or chosen[path] not in options:
            return False
    return True


def suggest(trial, params: dict) -> dict[str, Any]:
    """The values of this trial for the active params, drawn from the trial's sampler."""
    chosen: dict[str, Any] = {}
    for path, param in params.items():
        if not active(param, chosen):
            continue
        if isinstance(param, FloatParam):
            chosen[path] = trial.suggest_float(
                path, param.low, param.high, log=param.log, step=param.step
            )
        elif isinstance(param, IntParam):
            chosen[path] = trial.suggest_int(
                path, param.low, param.high, log=param.log, step=param.step
            )
        else:
            chosen[path] = trial.suggest_categorical(path, param.choices)
    return chosen


def outside(params: dict, values: dict[str, Any]) -> str | None:
    """Why `values` (an enqueued trial) is not a point of the space, or None."""
    for path, value in values.items():
        param = params[path]
        if isinstance(param, CategoricalParam):
            if value not in param.choices:
                return f"{path}: {value!r} is not one of the choices {param.choices}"
        elif not isinstance(value, int | float) or not param.low <= value <= param.high:
            return f"{path}: {value!r} is outside [{param.low}, {param.high}]"
    return None


def apply(spec: dict, chosen: dict[str, Any]) -> dict:
    """A copy of the algorithm spec with each chosen value written at its path."""
    spec = copy.deepcopy(spec)
    for path, value in chosen.items():
        node = spec
        *parents, leaf = path.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return spec


def base_values(params: dict, spec: dict) -> dict[str, Any]:
    """The values the base algorithm config (defaults filled in) has for the active params:
    the study's first trial, so that the configured default (the paper's 2:1) is measured."""
    resolved = validate_algorithm(spec).model_dump(mode="json")
    chosen: dict[str, Any] = {}
    for path, param in params.items():
        node: Any = resolved
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if node is not None and active(param, chosen):
            chosen[path] = node
    return chosen


def grid(params: dict) -> dict[str, list]:
    """The grid sampler's search space: every value of every param."""
    space = {}
    for path, param in params.items():
        if isinstance(param, CategoricalParam):
            space[path] = list(param.choices)
        else:
            count = math.floor((param.high - param.low) / param.step + 1e-9) + 1
            values = [param.low + i * param.step for i in range(count)]
            space[path] = (
                [int(v) for v in values]
                if isinstance(param, IntParam)
                else [round(v, 12) for v in values]
            )
    return space
