"""What a study shows: its state (what `study show --json` prints), a rich table of its trials,
the best trial or the Pareto front, and plots (PNG) from Optuna's matplotlib visualisations:
optimisation history, objective against each param, param importances, Pareto front."""

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
from rich.table import Table

from benchsuite.files import replacing
from benchsuite.studies.config import StudySpec

State = optuna.trial.TrialState


def _best(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    """The best trial (one objective) or the Pareto front (several); [] before any completes."""
    if not study.get_trials(deepcopy=False, states=(State.COMPLETE,)):
        return []
    return list(study.best_trials) if len(study.directions) > 1 else [study.best_trial]


def study_state(study: optuna.Study, storage: str) -> dict:
    trials = study.get_trials(deepcopy=False)
    best = _best(study)
    several = len(study.directions) > 1

    def count(state) -> int:
        return sum(trial.state == state for trial in trials)

    return {
        "study_name": study.study_name,
        "storage": storage,
        "directions": [direction.name.lower() for direction in study.directions],
        "n_trials": len(trials),
        "n_complete": count(State.COMPLETE),
        "n_pruned": count(State.PRUNED),
        "n_failed": count(State.FAIL),
        "n_running": count(State.RUNNING),
        "n_waiting": count(State.WAITING),
        # one objective: the best trial's; several: one entry per trial of the Pareto front
        "best_params": [t.params for t in best] if several else (best[0].params if best else None),
        "best_values": [t.values for t in best] if several else (best[0].values if best else None),
        "best_trials": [t.number for t in best],
    }


def trials_table(study: optuna.Study, spec: StudySpec) -> Table:
    names = [f"{o.metric} ({o.direction[:3]})" for o in spec.objectives]
    best = {trial.number for trial in _best(study)}
    table = Table(title=f"study {study.study_name}: trials", title_justify="left")
    for column in ("trial", "state", *spec.params, *names, "seconds", "runs"):
        table.add_column(column, justify="right" if column != "state" else "left")
    for trial in study.get_trials(deepcopy=False):
        values = trial.values or [None] * len(names)
        seconds = trial.duration.total_seconds() if trial.duration else None
        mark = " *" if trial.number in best else ""
        table.add_row(
            f"{trial.number}{mark}",
            trial.state.name.lower(),
            *(_cell(trial.params.get(name)) for name in spec.params),
            *(_cell(value) for value in values),
            _cell(seconds, "{:.0f}"),
            str(len(trial.user_attrs.get("runs", []))),
        )
    table.caption = "* " + ("the Pareto front" if len(names) > 1 else "the best trial")
    return table


def _cell(value, pattern: str = "{:.4g}") -> str:
    if value is None:
        return "-"
    return pattern.format(value) if isinstance(value, float) else str(value)


def write_plots(study: optuna.Study, spec: StudySpec, folder: Path) -> list[Path]:
    """The plots that the study's trials allow, as PNG files in `folder`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as vis

    complete = study.get_trials(deepcopy=False, states=(State.COMPLETE,))
    if not complete:
        return []
    folder.mkdir(parents=True, exist_ok=True)
    names: list[str] = [objective.metric for objective in spec.objectives]
    plots: list[tuple[str, Callable[..., Any], Callable | None, str]] = []
    for index, name in enumerate(names):
        target = (lambda t, i=index: t.values[i]) if len(names) > 1 else None
        suffix = f"_{name}" if len(names) > 1 else ""
        plots.append((f"history{suffix}.png", vis.plot_optimization_history, target, name))
        plots.append((f"objective_vs_params{suffix}.png", vis.plot_slice, target, name))
        if len(complete) > 1:
            plots.append((f"importances{suffix}.png", vis.plot_param_importances, target, name))
    written: list[Path] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna marks its matplotlib plots experimental
        for file, plot, target, name in plots:
            kwargs = {"target": target, "target_name": name} if target else {"target_name": name}
            _save(plt, plot(study, **kwargs), folder / file, written)
        if len(names) > 1:
            axes = vis.plot_pareto_front(study, target_names=names)
            _save(plt, axes, folder / "pareto_front.png", written)
    return written


def _save(plt, axes, path: Path, written: list[Path]) -> None:
    figure = (axes.flat[0] if hasattr(axes, "flat") else axes).figure
    figure.set_size_inches(max(figure.get_size_inches()[0], 6), 4.5)
    figure.tight_layout()
    with replacing(path) as temporary:
        figure.savefig(temporary, dpi=110)
    plt.close(figure)
    written.append(path)
