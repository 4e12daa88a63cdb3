"""The plots of a report (matplotlib, PNG), with rliable's plot_utils where it has them:

- aggregates.png: IQM, mean, median and optimality gap of final success per algorithm, with
  95% stratified bootstrap intervals;
- performance_profile.png: the share of runs above each success level, with intervals;
- probability_of_improvement.png: P(X > Y) of each paired comparison, with its 95% interval;
- success_curve.png, return_curve.png: evaluation success and return against env steps, one
  panel per task, the mean over seeds with a 95% bootstrap band (success clipped to [0, 1] by
  construction: the band is a set of resampled means); a learner whose curve stops early
  (BC's demonstrations) is drawn as its points and a dashed line to the end;
- success_vs_human_steps.png: success against the human steps each run has had so far
  (online and dataset);
- intervention_rate.png: the share of steps in human control between evaluation points;
- diagnostics.png: the train.csv columns each algorithm declares (`Algorithm.diagnostics`:
  PVP's Q of human and agent actions, its losses, the ratio in force), per task;
- success_per_ratio.png: final success per fixed human:agent ratio, per task;
- human_noise.png: final success and S with eq. 7's bound against epsilon, one line per kappa.

One function per figure, each of a Canvas (canvas.py: the colours, title, panels and legend
they share); a figure with nothing to show returns None. Pure drawing: every number comes from
the runs' files and the report.
"""

import warnings
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from rliable import plot_utils

from benchsuite.algorithms import validate_algorithm
from benchsuite.errors import BadInput
from benchsuite.files import read_csv_columns, read_curve
from benchsuite.registry import ALGORITHMS
from benchsuite.report import stats
from benchsuite.report.canvas import Canvas, aligned, band, color, error_bars
from benchsuite.report.leaderboard import score_matrix
from benchsuite.report.runs import Run


def write_plots(out: Path, runs: list[Run], report: dict) -> list[Path]:
    done = [run for run in runs if run.summary.status == "done"]
    if not done:
        return []
    out.mkdir(parents=True, exist_ok=True)
    canvas = Canvas(out, done, report)
    drawn = [figure(canvas) for figure in FIGURES]
    return [path for path in drawn if path is not None]


# ----------------------------------------------------------------------- rliable's figures


def _matrices(canvas: Canvas) -> dict[str, np.ndarray]:
    """Each label's (seeds, tasks) final success; a label without a seed on every task has
    none, so it is left out."""
    matrices = {
        label: score_matrix([run.summary for run in runs])
        for label, runs in canvas.by_label(canvas.runs).items()
    }
    return {label: scores for label, scores in matrices.items() if len(scores)}


def aggregates(canvas: Canvas) -> Path:
    matrices = _matrices(canvas)
    points, intervals = {}, {}
    for label, scores in matrices.items():
        estimates = [stats.interval(scores, statistic) for statistic in stats.AGGREGATES.values()]
        points[label] = np.array([estimate for estimate, _, _ in estimates])
        intervals[label] = np.array(
            [[low for _, low, _ in estimates], [high for *_, high in estimates]]
        )
    figure, _ = plot_utils.plot_interval_estimates(
        points,
        intervals,
        metric_names=list(stats.AGGREGATES),
        algorithms=list(matrices),
        colors=canvas.colors,
        xlabel="final success (95% stratified bootstrap intervals)",
        subfigure_width=3.6,
        row_height=0.5,
        xlabel_y_coordinate=-0.12,
        max_ticks=3,
        wspace=0.2,
    )
    # above the panels' own titles, which rliable puts just over the axes
    figure.suptitle(canvas.title, y=1 + 0.5 / figure.get_figheight(), fontsize="large")
    return canvas.save_pyplot(figure, "aggregates.png")


def performance_profile(canvas: Canvas) -> Path:
    taus = np.linspace(0.0, 1.0, 101)
    profiles, intervals = {}, {}
    for label, scores in _matrices(canvas).items():
        profiles[label], intervals[label] = stats.performance_profile(scores, taus)
    figure = Figure(figsize=(7, 4.5))
    ax = figure.subplots()
    plot_utils.plot_performance_profiles(
        profiles,
        taus,
        performance_profile_cis=intervals,
        colors=canvas.colors,
        xlabel=r"final success $\tau$",
        ylabel=r"share of runs with success > $\tau$",
        ax=ax,
        labelsize="medium",
        ticklabelsize="medium",
    )
    return canvas.save(figure, "performance_profile.png", [ax], canvas.runs)


def probability_of_improvement(canvas: Canvas) -> Path | None:
    entries = [e for e in canvas.report["comparisons"] if e["prob_improvement"] is not None]
    if not entries:
        return None
    names = [_pair_name(entry) for entry in entries]
    figure = Figure(figsize=(7, 1 + 0.45 * len(entries)))
    ax = figure.subplots()
    plot_utils.plot_probability_of_improvement(
        dict(zip(names, (e["prob_improvement"] for e in entries), strict=True)),
        dict(zip(names, (np.array([e["prob_low"], e["prob_high"]]) for e in entries), strict=True)),
        pair_separator=" ; ",
        ax=ax,
        colors=[canvas.colors.get(_best_label(entry, canvas), "gray") for entry in entries],
        xlabel="P(X > Y), unpaired, 95% paired-bootstrap interval",
        left_ylabel="X",
        right_ylabel="Y",
        labelsize="medium",
        ticklabelsize="medium",
    )
    ax.axvline(0.5, color="black", linewidth=0.8, linestyle=":")
    return canvas.save(figure, "probability_of_improvement.png", [ax], [])


# ---------------------------------------------------------------------------------- curves


def success_curve(canvas: Canvas) -> Path | None:
    return _evaluation_curve(canvas, "success")


def return_curve(canvas: Canvas) -> Path | None:
    return _evaluation_curve(canvas, "return")


def _evaluation_curve(canvas: Canvas, metric: str) -> Path | None:
    """Evaluation `metric` against env steps; a learner whose curve stops before the budget
    (BC's demonstrations) goes on as a dashed line at its last mean."""
    if not canvas.curved:
        return None
    figure, axes = canvas.panels(len(canvas.tasks))
    for ax, task in zip(axes, canvas.tasks, strict=True):
        on_task = [run for run in canvas.curved if run.task == task]
        for label, runs in canvas.by_label(on_task).items():
            x, values = aligned([read_curve(run.path) for run in runs], metric)
            mean = band(ax, x, values, canvas.colors[label])
            budget = runs[0].spec.budget.env_steps if runs[0].spec else x[-1]
            if x[-1] < budget:
                _demonstrations_only(ax, runs[0], label, x[-1], mean[-1], budget, canvas)
        ylabel = f"evaluation {metric}"
        if metric == "return" and canvas.report["return_to_first_success"]:
            ylabel += " (to first success)"
        ax.set(title=task, xlabel="env steps", ylabel=ylabel)
        if metric == "success":
            ax.set_ylim(-0.02, 1.02)
    return canvas.save(figure, f"{metric}_curve.png", axes, canvas.curved)


def _demonstrations_only(ax, run: Run, label: str, last, mean, budget, canvas: Canvas) -> None:
    color = canvas.colors[label]
    ax.hlines(mean, last, budget, colors=color, linestyles="--")
    if run.summary.intervention_rate == 1.0:
        ax.annotate(
            f"{label}: {last:.0f} demonstration steps",
            (last, mean),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize=7,
            color=color,
        )


def success_with_the_human(canvas: Canvas) -> Path | None:
    """Per task, the training episodes' success with the human in the loop (dashed) beside
    the evaluation's success of the agent alone (solid): their gap is what the agent still
    owes the human."""
    curves_of = {
        run.path: curve
        for run in canvas.curved
        if run.summary.intervention_rate is not None
        and "train_success" in (curve := read_curve(run.path))
    }
    assisted = [run for run in canvas.curved if run.path in curves_of]
    if not assisted:
        return None
    figure, axes = canvas.panels(len(canvas.tasks))
    for ax, task in zip(axes, canvas.tasks, strict=True):
        for label, runs in canvas.by_label([r for r in assisted if r.task == task]).items():
            curves = [curves_of[run.path] for run in runs]
            for metric, style in (("success", "-"), ("train_success", "--")):
                x, values = aligned(curves, metric, first=1)
                band(ax, x, values, canvas.colors[label], style)
        ax.set(title=task, xlabel="env steps", ylabel="success", ylim=(-0.02, 1.02))
    styles = [
        Line2D([], [], color="gray", linestyle="-", label="agent alone (evaluation)"),
        Line2D([], [], color="gray", linestyle="--", label="with the human (training)"),
    ]
    for ax in axes:
        ax.legend(handles=styles, fontsize=7, loc="upper left")
    return canvas.save(figure, "success_with_the_human.png", axes, assisted)


def success_vs_human_steps(canvas: Canvas) -> Path | None:
    human_runs = [r for r in canvas.curved if r.summary.intervention_rate is not None]
    if not human_runs:
        return None
    figure, axes = canvas.panels(len(canvas.tasks))
    for ax, task in zip(axes, canvas.tasks, strict=True):
        for label, runs in canvas.by_label([r for r in human_runs if r.task == task]).items():
            for run in runs:
                curve = read_curve(run.path)
                dataset = run.summary.dataset_human_steps or 0
                ax.plot(
                    curve["human_steps"] + dataset,
                    curve["success"],
                    marker=".",
                    alpha=0.6,
                    color=canvas.colors[label],
                )
        ax.set(title=task, xlabel="human steps (online + dataset)", ylabel="evaluation success")
        ax.set_ylim(-0.02, 1.02)
    return canvas.save(figure, "success_vs_human_steps.png", axes, human_runs)


def intervention_rate(canvas: Canvas) -> Path | None:
    online = [r for r in canvas.curved if (r.summary.intervention_rate or 0) > 0]
    if not online:
        return None
    figure, axes = canvas.panels(len(canvas.tasks))
    for ax, task in zip(axes, canvas.tasks, strict=True):
        for label, runs in canvas.by_label([r for r in online if r.task == task]).items():
            x, values = aligned([read_curve(run.path) for run in runs], "intervention_rate", 1)
            if len(x):
                band(ax, x, values, canvas.colors[label])
        ax.set(
            title=task,
            xlabel="env steps",
            ylabel="intervention rate since the last point",
            ylim=(-0.02, 1.02),
        )
    return canvas.save(figure, "intervention_rate.png", axes, online)


def diagnostics(canvas: Canvas) -> Path | None:
    logged = [r for r in canvas.runs if _diagnostics(r.summary.algorithm_name)]
    logs = {id(run): read_csv_columns(run.path / "train.csv") for run in logged}
    logged = [run for run in logged if logs[id(run)]]
    if not logged:
        return None
    keys = list(
        dict.fromkeys(k for run in logged for k in _diagnostics(run.summary.algorithm_name))
    )
    figure = Figure(figsize=(3.2 * len(keys), 2.8 * len(canvas.tasks)))
    grid = figure.subplots(len(canvas.tasks), len(keys), squeeze=False)
    for row, task in enumerate(canvas.tasks):
        for label, runs in canvas.by_label([r for r in logged if r.task == task]).items():
            for column, key in enumerate(keys):
                x, mean = _mean_log([logs[id(run)] for run in runs], key)
                if x is not None:
                    grid[row][column].plot(x, mean, color=canvas.colors[label], linewidth=1)
        for column, key in enumerate(keys):
            grid[row][column].set(title=f"{task}: {key}", xlabel="env steps")
    return canvas.save(figure, "diagnostics.png", list(grid.ravel()), logged)


# --------------------------------------------------------------- final success per setting


def success_per_ratio(canvas: Canvas) -> Path | None:
    """Final success per fixed human:agent ratio (pvp counts as 1:1), when ratios vary."""
    ratios = {id(run): ratio for run in canvas.runs if (ratio := _fixed_ratio(run)) is not None}
    if len(set(ratios.values())) < 2:
        return None
    figure, axes = canvas.panels(len(canvas.tasks))
    for ax, task in zip(axes, canvas.tasks, strict=True):
        by_ratio: dict[float, list[float]] = defaultdict(list)
        for run in canvas.runs:
            if run.task == task and id(run) in ratios:
                by_ratio[ratios[id(run)]].append(run.summary.score)
        x = sorted(by_ratio)
        means, errors = error_bars([by_ratio[ratio] for ratio in x])
        ax.bar([f"{r:g}:1" for r in x], means, yerr=errors, capsize=4, color="C0")
        ax.set(
            title=task,
            xlabel="human:agent ratio",
            ylabel="final success (mean, 95% bootstrap)",
            ylim=(0, 1.05),
        )
    return canvas.save(figure, "success_per_ratio.png", axes, [])


NOISE_FIGURES = ("final_success", "violations_discounted", "bound")
"""What human_noise draws of each run's summary."""


def human_noise(canvas: Canvas) -> Path | None:
    """Per task, final success and violations S with eq. 7's bound (dashed) against the
    simulated human's epsilon, one line per kappa, one column per algorithm: when the
    suite's humans differ in epsilon or kappa (mean over seeds, 95% bootstrap)."""
    cells = _noise_cells(canvas.runs)
    algorithms = sorted({key[1] for key in cells})
    kappas = sorted({key[2] for key in cells})
    epsilons = sorted({key[3] for key in cells})
    if len(kappas) * len(epsilons) < 2:
        return None
    figure = Figure(figsize=(4 * len(algorithms), 3.5 * 2 * len(canvas.tasks)))
    axes = figure.subplots(2 * len(canvas.tasks), len(algorithms), squeeze=False)
    for block, task in enumerate(canvas.tasks):
        success_axes, violation_axes = axes[2 * block], axes[2 * block + 1]
        for column, algorithm in enumerate(algorithms):
            for line, kappa in enumerate(kappas):
                points = [(e, cells[(task, algorithm, kappa, e)]) for e in epsilons]
                points = [(e, cell) for e, cell in points if cell["final_success"]]
                if not points:  # no finished run of this algorithm with this kappa (yet)
                    continue
                x = [e for e, _ in points]
                for ax, key in (
                    (success_axes[column], "final_success"),
                    (violation_axes[column], "violations_discounted"),
                ):
                    means, errors = error_bars([cell[key] for _, cell in points])
                    ax.errorbar(x, means, yerr=errors, marker="o", capsize=3, color=color(line))
                bounds = [np.mean(c["bound"]) if c["bound"] else np.nan for _, c in points]
                violation_axes[column].plot(x, bounds, linestyle="--", color=color(line))
            success_axes[column].set(
                title=f"{algorithm}, {task}",
                xlabel="epsilon",
                ylabel="final success",
                ylim=(-0.02, 1.05),
            )
            violation_axes[column].set(xlabel="epsilon", ylabel="S (dashed: eq. 7 bound)")
    legend = [f"kappa {kappa:g}" for kappa in kappas]
    handles = [Line2D([], [], color=color(i), marker="o") for i in range(len(kappas))]
    return canvas.save(figure, "human_noise.png", list(axes.ravel()), [], (handles, legend))


def _noise_cells(runs: list[Run]) -> dict[tuple, dict[str, list]]:
    """NOISE_FIGURES of the runs with a simulated human, per (task, algorithm label, kappa,
    epsilon)."""
    cells: dict[tuple, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        human = run.spec.human_config if run.spec else None
        if not human or human.get("model") != "simulated":
            continue
        key = (run.task, run.summary.algorithm_label, human["kappa"], human["epsilon"])
        for figure_key in NOISE_FIGURES:
            value = getattr(run.summary, figure_key)
            if value is not None:
                cells[key][figure_key].append(value)
    return cells


FIGURES: tuple[Callable[[Canvas], Path | None], ...] = (
    aggregates,
    performance_profile,
    probability_of_improvement,
    success_curve,
    return_curve,
    success_with_the_human,
    success_vs_human_steps,
    intervention_rate,
    diagnostics,
    success_per_ratio,
    human_noise,
)
"""Every figure of a report, in the order they are drawn."""


# -------------------------------------------------------------------------------- helpers


def _mean_log(logs: list[dict[str, np.ndarray]], key: str):
    """The mean over runs of a train.csv column, on the first run's env steps."""
    series = [log[key] for log in logs if key in log and not np.all(np.isnan(log[key]))]
    if not series:
        return None, None
    length = min(len(s) for s in series)
    x = next(log["env_steps"] for log in logs if key in log)[:length]
    with warnings.catch_warnings():  # a point no run logged is a gap in the line, not news
        warnings.simplefilter("ignore", RuntimeWarning)
        return x, np.nanmean(np.array([s[:length] for s in series]), axis=0)


def _diagnostics(algo: str) -> tuple[str, ...]:
    """The training-log columns the algorithm declares for the report (none: unknown here)."""
    return ALGORITHMS.get(algo).diagnostics if algo in ALGORITHMS else ()


def _fixed_ratio(run: Run) -> float | None:
    """The run's fixed human:agent ratio, as its algorithm declares it (None: none, or a
    config this version cannot read)."""
    if run.spec is None:
        return None
    try:
        return validate_algorithm(run.spec.algorithm_config).fixed_human_to_agent
    except BadInput:
        return None


def _pair_name(entry: dict) -> str:
    x = entry["algorithm_best"] if isinstance(entry["algorithm"], list) else entry["algorithm"]
    y = entry["vs_best"] if isinstance(entry["vs"], list) else entry["vs"]
    human = f" ({entry['human']})" if entry["human"] and entry["human"] != "None" else ""
    return f"{x}{human} ; {y}"


def _best_label(entry: dict, canvas: Canvas) -> str:
    x = entry["algorithm_best"] or entry["algorithm"]
    return f"{x} / {entry['human']}" if canvas.several else x
