"""The records a run makes, one typed definition each: its spec (spec.yaml, what planning
decided), a point of its learning curve (a row of curve.csv, what `on_evaluation` sees) and
its summary (summary.json). Planning builds the spec, training the curve points, the runner
the summary from them; the report, studies and the runner's display read the typed objects.
docs/suites.md ("Per run") describes the same fields.

Pydantic, frozen: a summary is read back from files that older versions wrote (validated,
migrated), as the project's other schemas are; both records are values, never changed.

The files keep their form: summary.json has the fields in this order, null where a figure does
not apply, `error` only for a failed run; curve.csv has a column per field of the curve point,
`cost` only on a task with a safety cost, then the algorithm's extras.
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from benchsuite import __version__
from benchsuite.budget import Budget
from benchsuite.files import read_json, write_csv, write_json
from benchsuite.located import validate

LABELS_BEFORE = {"algorithm_name": "algorithm_label", "human_name": "human_label"}
"""The label keys of spec.yaml files written before the glossary, and their names now."""


@dataclass(frozen=True)
class RunSpec:
    """One planned run: the suite's labels of its algorithm and human with their full configs
    (plain data, as spec.yaml holds them), its task, seed and budget, and the package version
    that planned it."""

    suite: str
    task: str
    algorithm_label: str
    algorithm_config: dict
    human_label: str | None  # None when the algorithm uses no human
    human_config: dict | None
    seed: int
    budget: Budget
    version: str = __version__

    def resolved(self) -> dict:
        """What the run's result depends on: hashed into its id."""
        return {
            "task": self.task,
            "seed": self.seed,
            "budget": self.budget.recorded(),
            "algorithm": self.algorithm_config,
            "human": self.human_config,
            "benchsuite": self.version,
        }

    @property
    def digest(self) -> str:
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def run_id(self) -> str:
        human = self.human_label or "no-human"
        return f"{self.task}.{self.algorithm_label}.{human}.s{self.seed}-{self.digest[:10]}"

    def as_record(self) -> dict:
        """The content of the run's spec.yaml."""
        return {
            "suite": self.suite,
            "run_id": self.run_id,
            "algorithm_label": self.algorithm_label,
            "human_label": self.human_label,
            **self.resolved(),
        }

    @classmethod
    def from_record(cls, record: dict) -> "RunSpec":
        """The run of a spec.yaml's content, of this version or an earlier one
        (LABELS_BEFORE)."""
        record = {LABELS_BEFORE.get(key, key): value for key, value in record.items()}
        return cls(
            suite=record["suite"],
            task=record["task"],
            algorithm_label=record["algorithm_label"],
            algorithm_config=record["algorithm"],
            human_label=record["human_label"],
            human_config=record["human"],
            seed=record["seed"],
            budget=Budget.model_validate(record["budget"]),
            version=record["benchsuite"],
        )


SUMMARY_FILE = "summary.json"
CURVE_FILE = "curve.csv"


class CurvePoint(BaseModel):
    """One evaluation of the agent alone on the task's fixed goals during training."""

    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)

    env_steps: int  # env steps trained when the policy was evaluated
    success: float  # the share of the evaluation episodes that succeeded
    mean_return: float = Field(alias="return")  # their mean return (the column `return`)
    human_steps: int | None  # human-controlled steps so far (None: no human in the loop)
    intervention_rate: float | None  # psi since the previous point
    # (None: no human, or no step since the previous point)
    train_success: float | None = None  # the share of the training episodes ended since the
    # previous point that succeeded, the human in the loop where the run has one (None: none
    # ended)
    train_s: float  # wall seconds of the run so far, its evaluations left out
    cost: float | None = None  # mean safety cost per episode (None, and no column: the task
    # has no safety cost)
    extras: dict[str, float] = {}  # the algorithm's figures (`curve_extras`: pvp's ratio),
    # columns after the others

    def row(self) -> dict[str, Any]:
        """The point as a row of curve.csv (column name -> value), in the file's order: the one
        way to reach a curve's figures by column name (tensorboard's scalars, `train --json`)."""
        row = self.model_dump(by_alias=True, exclude={"cost", "extras"})
        if self.cost is not None:
            row["cost"] = self.cost
        return {**row, **self.extras}


def write_curve(run_dir: Path, curve: list[CurvePoint]) -> None:
    write_csv(run_dir / CURVE_FILE, [point.row() for point in curve])


Status = Literal["done", "failed", "pruned", "claimed", "pending"]
"""A run's status: summary.json holds done, failed or pruned; `claimed` (another command trains
the run) and `pending` (not trained yet) are never written."""


class RunSummary(BaseModel):
    """A run's labels, status and final figures (summary.json); figures that do not apply, or
    that a failed or unfinished run lacks, are None."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    run_id: str  # TASK.ALGORITHM.HUMAN.sSEED-HASH (the run's folder)
    suite: str  # the suite's name
    algorithm_label: str  # the suite's label for the algorithm entry
    algorithm_name: str  # the registered algorithm (the entry's `algo`)
    task: str  # the task's name
    human_label: str | None  # the suite's label for the human (None: the algorithm uses none)
    seed: int
    status: Status
    env_steps: int | None = None  # env steps trained (a pruned run's, up to its last point)
    final_success: float | None = None  # success rate at the final evaluation
    best_success: float | None = None  # the highest success rate of the curve
    final_return: float | None = None  # mean return at the final evaluation
    train_success: float | None = None  # the training episodes' success in the last interval
    # of the curve, the human in the loop where the run has one
    dependence: float | None = None  # train_success - final_success, with a human in the
    # loop: the success the agent still owes the human
    human_steps: int | None = None  # steps in the online human's control
    dataset_human_steps: int | None = None  # human steps of a recorded human's dataset
    total_human_steps: int | None = None  # human_steps + dataset_human_steps
    takeovers: int | None = None  # the online human's takeovers
    intervention_rate: float | None = None  # psi: the share of steps in human control
    epsilon_hat: float | None = None  # the human's error rate in control (humans.md)
    kappa_hat: float | None = None  # the share of the agent's proposals that violate
    kappa_joint_hat: float | None = None  # violating proposals the human let through, per step
    violations_discounted: float | None = None  # S: discounted violations per episode (eq. 2)
    bound: float | None = None  # eq. 7's plug-in bound on S
    bound_holds: bool | None = None  # S <= bound
    epsilon_hat_discounted: float | None = None  # eq. 7 with discounted shares ...
    kappa_joint_hat_discounted: float | None = None
    intervention_rate_discounted: float | None = None
    bound_discounted: float | None = None
    bound_discounted_holds: bool | None = None  # ... S <= bound_discounted (must hold)
    intervention_rate_by_fifth: list[float] | None = None  # psi in each fifth of training
    train_cost: float | None = None  # the task's safety cost over training (MetaDrive's)
    eval_cost: float | None = None  # its cost per episode at the final evaluation
    wall_s: float | None = None  # the run's wall time
    time_s: dict[str, float] | None = None  # wall_s by part (training.TIME_PARTS)
    env_steps_per_s: float | None = None  # env steps per second of training
    error: str | None = None  # a failed run's error (the key only in a failed run's file)

    @classmethod
    def of_spec(cls, spec: RunSpec, status: Status, **figures) -> "RunSummary":
        """The summary of the run `spec` describes, with `figures`."""
        return cls(
            run_id=spec.run_id,
            suite=spec.suite,
            algorithm_label=spec.algorithm_label,
            algorithm_name=spec.algorithm_config["algo"],
            task=spec.task,
            human_label=spec.human_label,
            seed=spec.seed,
            status=status,
            **figures,
        )

    @property
    def score(self) -> float:
        """The final success that the leaderboard and the comparisons rank: a finished run's
        (done or pruned) always has one."""
        if self.final_success is None:
            raise ValueError(f"run {self.run_id} ({self.status}) has no final success")
        return self.final_success

    def to_file(self) -> dict:
        """The content of summary.json: the keys of KEYS_WHERE_SET only where set."""
        data = self.model_dump()
        for key in KEYS_WHERE_SET:
            if data[key] is None:
                del data[key]
        return data


KEYS_WHERE_SET = ("train_success", "dependence", "error")
"""summary.json keys written only where set: a failed run's error; the training episodes'
success, which runs before it was recorded lack."""


LABELS = (
    "run_id",
    "suite",
    "algorithm_label",
    "algorithm_name",
    "task",
    "human_label",
    "seed",
    "status",
)
SUMMARY_FIGURES = tuple(
    name for name in RunSummary.model_fields if name not in LABELS and name != "error"
)
"""The figures of summary.json, in its order: a summary's figure by name is getattr(summary,
name)."""


def write_summary(run_dir: Path, summary: RunSummary) -> None:
    write_json(run_dir / SUMMARY_FILE, summary.to_file())


def read_summary(run_dir: Path) -> RunSummary | None:
    """The run's summary.json in today's schema (older ones migrated); None when it has none
    (never run, killed half-way, unreadable)."""
    data = read_json(run_dir / SUMMARY_FILE)
    if not data:
        return None
    return validate(RunSummary, _current_schema(data), str(run_dir / SUMMARY_FILE))


SUMMARY_LABELS_BEFORE = {
    "algorithm": "algorithm_label",
    "algo": "algorithm_name",
    "human": "human_label",
}
"""The label keys of summary.json files written before the glossary, and their names now."""


def _current_schema(summary: dict) -> dict:
    """A summary in today's keys: files written before the glossary name the labels
    `algorithm`, `algo` and `human`; files written before `total_human_steps` existed
    (2026-12-16) counted a recorded human's dataset in `human_steps`, today the online
    human's alone. (The figures added since are None in older files.)"""
    summary = {SUMMARY_LABELS_BEFORE.get(key, key): value for key, value in summary.items()}
    if "total_human_steps" in summary or summary.get("human_steps") is None:
        return summary
    dataset = summary.get("dataset_human_steps") or 0
    return {
        **summary,
        "human_steps": summary["human_steps"] - dataset,
        "dataset_human_steps": dataset,
        "total_human_steps": summary["human_steps"],
    }
