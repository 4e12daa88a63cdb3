"""Another code's runs of the same experiment beside a results folder's (`report --reference
[LABEL=]DIR`, repeatable): the literature's own curves, reproduced or not. With LABEL the
reference stands beside that algorithm's runs only (a shell-style pattern, such as
`pvp4real*`, beside every label it matches); without, beside every algorithm's.

A reference folder holds `README.md` (its provenance; the first `# ` heading names it) and one
curve file per seed, `seedN.csv`, with the columns of curve.csv that it has: at least
`env_steps` and `success`, and optionally `intervention_rate` and `train_success`.

Each side's final success gets its mean and a 95% Student-t interval over its seeds. The two
sides are not paired (each code draws its own seeds), so their difference is tested by the
exact permutation test of the two samples (scipy.stats.permutation_test, every split of the
seeds), two-sided.

With `episodes`, each label also gets a row of its final success on its first `episodes`
fixed goals, from its runs' kept evaluations (RUN/evaluate-N.json, N >= episodes): more goals
than the curve's final point played, against the same reference.
"""

import csv
import math
import re
from fnmatch import fnmatchcase
from pathlib import Path

import numpy as np
from scipy import stats

from benchsuite.errors import BadInput
from benchsuite.files import read_curve
from benchsuite.report.evaluation_size import kept_evaluation
from benchsuite.report.runs import Run

SEED_FILE = re.compile(r"^seed(\d+)\.csv$")
LEVEL = 0.95


def read_reference(folder: Path) -> dict:
    """{name, folder, curves: {seed: {column: array}}} of a reference folder."""
    readme = folder / "README.md"
    if not readme.is_file():
        raise BadInput(f"reference {folder}: no README.md (its provenance)")
    titles = [line[2:].strip() for line in readme.read_text().splitlines() if line.startswith("# ")]
    curves = {}
    for path in sorted(folder.glob("seed*.csv")):
        match = SEED_FILE.match(path.name)
        if match:
            curves[int(match.group(1))] = _columns(path)
    if not curves:
        raise BadInput(f"reference {folder}: no seedN.csv curve files")
    for seed, curve in curves.items():
        if not {"env_steps", "success"} <= curve.keys():
            raise BadInput(f"reference {folder}/seed{seed}.csv: needs env_steps and success")
    return {"name": titles[0] if titles else folder.name, "folder": str(folder), "curves": curves}


def _columns(path: Path) -> dict[str, np.ndarray]:
    rows = list(csv.DictReader(path.open()))
    return {
        key: np.array([float(row[key]) if row[key] != "" else math.nan for row in rows])
        for key in rows[0]
    }


def mean_interval(values: np.ndarray) -> tuple[float, float | None, float | None]:
    """The mean and its 95% Student-t interval, clipped to [0, 1] (one value: no interval)."""
    mean = float(np.mean(values))
    if len(values) < 2:
        return mean, None, None
    half = stats.t.ppf(0.5 + LEVEL / 2, len(values) - 1) * stats.sem(values)
    return mean, max(0.0, mean - half), min(1.0, mean + half)


def unpaired_p(x: np.ndarray, y: np.ndarray) -> float | None:
    """The two-sided exact permutation p of the difference of the means of x and y (None
    with fewer than 2 values on a side)."""
    if min(len(x), len(y)) < 2:
        return None
    result = stats.permutation_test(
        (x, y),
        lambda a, b: np.mean(a) - np.mean(b),
        permutation_type="independent",
        n_resamples=math.inf,
        alternative="two-sided",
    )
    return float(result.pvalue)


def _final(name: str, seeds: list[int], final: np.ndarray, n_steps: int) -> dict:
    """A row of final success alone: no curve points, no training figures."""
    mean, low, high = mean_interval(final)
    return {
        "name": name,
        "seeds": seeds,
        "success_at": [None] * n_steps,
        "final": final.tolist(),
        "final_mean": mean,
        "final_low": low,
        "final_high": high,
        "intervention_rate": None,
        "train_success": None,
    }


def _side(name: str, curves: list[dict[str, np.ndarray]], seeds: list[int], steps) -> dict:
    """One row: the mean success at each of `steps` (None where a curve lacks it) and the
    final figures (each curve's last point)."""
    final = np.array([curve["success"][-1] for curve in curves])

    def at(curve: dict[str, np.ndarray], step: int) -> float | None:
        hits = np.flatnonzero(curve["env_steps"] == step)
        return float(curve["success"][hits[0]]) if len(hits) else None

    def last(column: str) -> float | None:
        values = [float(c[column][-1]) for c in curves if column in c]
        values = [value for value in values if not math.isnan(value)]
        return float(np.mean(values)) if values else None

    success_at = []
    for step in steps:
        values = [at(curve, step) for curve in curves]
        found = [value for value in values if value is not None]
        success_at.append(float(np.mean(found)) if len(found) == len(values) else None)
    return {
        **_final(name, seeds, final, len(steps)),
        "success_at": success_at,
        "intervention_rate": last("intervention_rate"),
        "train_success": last("train_success"),
    }


def _kept_final(runs: list[Run], episodes: int) -> np.ndarray:
    """Each run's success on its first `episodes` fixed goals, from its kept evaluation."""
    final = []
    for run in runs:
        kept = kept_evaluation(run, episodes)
        if kept is None:
            raise BadInput(
                f"{run.path}: no kept evaluation of {episodes} fixed goals (evaluate-N.json, "
                f"N >= {episodes}); `benchsuite evaluate RUN --episodes {episodes} --json > "
                f"RUN/evaluate-{episodes}.json` keeps one"
            )
        final.append(np.mean([episode["success"] for episode in kept["per_episode"]]))
    return np.array(final)


def _against(row: dict, theirs: dict) -> dict:
    """The row with the exact unpaired p of its final success against the reference's, and
    whether its mean lies in the reference's interval."""
    low, high = theirs["final_low"], theirs["final_high"]
    return {
        **row,
        "p_value": unpaired_p(np.array(row["final"]), np.array(theirs["final"])),
        "within": None if low is None else bool(low <= row["final_mean"] <= high),
    }


def compare_to_reference(
    reference: dict, runs: list[Run], algorithm: str | None = None, episodes: int | None = None
) -> dict:
    """The reference's row and one per label of the finished runs (of the labels that the
    pattern `algorithm` matches, when given; per task, where they span several), each with
    the exact unpaired p of its final success against the reference's, and whether its mean
    lies in the reference's interval; with `episodes`, a second row per label of its final
    success on that many fixed goals, from its runs' kept evaluations."""
    seeds = sorted(reference["curves"])
    curves = [reference["curves"][seed] for seed in seeds]
    steps = [int(step) for step in curves[0]["env_steps"]]
    theirs = _side(reference["name"], curves, seeds, steps)
    rows = []
    chosen = [
        run
        for run in runs
        if algorithm is None or fnmatchcase(run.summary.algorithm_label, algorithm)
    ]
    if not chosen:
        raise BadInput(f"reference {reference['folder']}: no runs of algorithm {algorithm!r}")

    def key(run: Run) -> tuple[str, str, str]:
        return run.summary.algorithm_label, run.summary.human_label or "", run.summary.task

    several_tasks = len({run.summary.task for run in chosen}) > 1
    for label in sorted({key(run) for run in chosen}):
        done = sorted(
            (r for r in chosen if key(r) == label and r.summary.status == "done"),
            key=lambda r: r.summary.seed,
        )
        if not done:
            continue
        algorithm_label, human_label, task = label
        name = " / ".join(part for part in (algorithm_label, human_label) if part)
        if several_tasks:
            name += f" on {task}"
        seeds_done = [r.summary.seed for r in done]
        rows.append(
            _against(_side(name, [read_curve(r.path) for r in done], seeds_done, steps), theirs)
        )
        if episodes:
            kept = _final(
                f"{name}, first {episodes} goals",
                seeds_done,
                _kept_final(done, episodes),
                len(steps),
            )
            rows.append(_against(kept, theirs))
    return {
        "name": reference["name"],
        "folder": reference["folder"],
        "episodes": episodes,
        "env_steps": steps,
        "reference": theirs,
        "rows": rows,
    }
