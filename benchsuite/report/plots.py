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
- human_share.png: the human's share of steps between evaluation points;
- diagnostics.png: the train.csv columns each algorithm declares (`Algorithm.diagnostics`:
  PVP's Q of human and agent actions, its losses, the ratio in force), per task;
- success_per_ratio.png: final success per fixed human:agent ratio, per task;
- human_noise.png: final success and S with eq. 7's bound against epsilon, one line per kappa.

Every figure gives one algorithm one colour, carries one legend outside its panels, and a title
naming the suite, its humans and its seeds. Pure drawing: every number comes from the runs'
files and the report.
"""

from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # rliable draws with pyplot: no GUI backend

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from rliable import (
    plot_utils,
)

from benchsuite.algorithms import validate_algorithm
from benchsuite.errors import BadInput
from benchsuite.files import read_csv_columns, read_curve, replacing
from benchsuite.registry import ALGORITHMS
from benchsuite.report.leaderboard import score_matrix, several_humans
from benchsuite.report.runs import Run
from benchsuite.report.stats import AGGREGATES, interval, performance_profile

BAND_REPS = 1000
"""Bootstrap resamples of a curve's band at each evaluation point (seeded)."""


def write_plots(out: Path, runs: list[Run], report: dict) -> list[Path]:
    done = [run for run in runs if run.summary.status == "done"]
    if not done:
        return []
    out.mkdir(parents=True, exist_ok=True)
    figures = _Figures(out, done, report)
    drawn = [
        figures.aggregates(),
        figures.performance_profile(),
        figures.probability_of_improvement(),
        figures.curve("success"),
        figures.curve("return"),
        figures.success_with_the_human(),
        figures.success_vs_human_steps(),
        figures.human_share(),
        figures.diagnostics(),
        figures.success_per_ratio(),
        figures.human_noise(),
    ]
    return [path for path in drawn if path is not None]


class _Figures:
    def __init__(self, out: Path, runs: list[Run], report: dict):
        self.out = out
        self.runs = runs
        self.several = several_humans([run.summary for run in runs])
        order = [self.label(row) for row in report["leaderboard"] if row["iqm_success"] is not None]
        self.labels = [label for label in order if any(self.label_of(r) == label for r in runs)]
        self.colors = {label: _color(i) for i, label in enumerate(self.labels)}
        self.tasks = sorted({run.task for run in runs})
        self.curved = [run for run in runs if (run.path / "curve.csv").is_file()]
        self.report = report
        seeds = report["seeds"]
        span = f"seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"seed {seeds[0]}"
        humans = "; ".join(report["humans"]) or "no human"
        self.title = f"{report['suite'] or out.name}: {humans}; {span} ({len(seeds)})"

    def label(self, row: dict) -> str:
        """A leaderboard row's label in the plots."""
        return self._label(row["algorithm"], row["human"])

    def label_of(self, run: Run) -> str:
        return self._label(run.summary.algorithm, run.summary.human)

    def _label(self, algorithm: str, human: str | None) -> str:
        return f"{algorithm} / {human}" if self.several else algorithm

    def by_label(self, runs: list[Run] | None = None) -> dict[str, list[Run]]:
        groups: dict[str, list[Run]] = defaultdict(list)
        for run in runs if runs is not None else self.runs:
            groups[self.label_of(run)].append(run)
        return {label: groups[label] for label in self.labels if label in groups}

    # ------------------------------------------------------------------- rliable's figures

    def _matrices(self) -> dict[str, np.ndarray]:
        return {
            label: score_matrix([run.summary for run in runs])
            for label, runs in self.by_label().items()
        }

    def aggregates(self) -> Path:
        matrices = self._matrices()
        points, intervals = {}, {}
        for label, scores in matrices.items():
            estimates = [interval(scores, statistic) for statistic in AGGREGATES.values()]
            points[label] = np.array([estimate for estimate, _, _ in estimates])
            intervals[label] = np.array(
                [[low for _, low, _ in estimates], [high for *_, high in estimates]]
            )
        figure, _ = plot_utils.plot_interval_estimates(
            points,
            intervals,
            metric_names=list(AGGREGATES),
            algorithms=list(matrices),
            colors=self.colors,
            xlabel="final success (95% stratified bootstrap intervals)",
            subfigure_width=3.6,
            row_height=0.5,
            xlabel_y_coordinate=-0.12,
            max_ticks=3,
            wspace=0.2,
        )
        # above the panels' own titles, which rliable puts just over the axes
        figure.suptitle(self.title, y=1 + 0.5 / figure.get_figheight(), fontsize="large")
        return self._save_pyplot(figure, "aggregates.png")

    def performance_profile(self) -> Path:
        taus = np.linspace(0.0, 1.0, 101)
        profiles, intervals = {}, {}
        for label, scores in self._matrices().items():
            profiles[label], intervals[label] = performance_profile(scores, taus)
        figure = Figure(figsize=(7, 4.5))
        ax = figure.subplots()
        plot_utils.plot_performance_profiles(
            profiles,
            taus,
            performance_profile_cis=intervals,
            colors=self.colors,
            xlabel=r"final success $\tau$",
            ylabel=r"share of runs with success > $\tau$",
            ax=ax,
            labelsize="medium",
            ticklabelsize="medium",
        )
        return self._save(figure, "performance_profile.png", [ax], self.labels)

    def probability_of_improvement(self) -> Path | None:
        entries = [e for e in self.report["comparisons"] if e["prob_improvement"] is not None]
        if not entries:
            return None
        names = [_pair_name(entry) for entry in entries]
        figure = Figure(figsize=(7, 1 + 0.45 * len(entries)))
        ax = figure.subplots()
        plot_utils.plot_probability_of_improvement(
            dict(zip(names, (e["prob_improvement"] for e in entries), strict=True)),
            dict(
                zip(
                    names, (np.array([e["prob_low"], e["prob_high"]]) for e in entries), strict=True
                )
            ),
            pair_separator=" ; ",
            ax=ax,
            colors=[self.colors.get(_best_label(entry, self), "gray") for entry in entries],
            xlabel="P(X > Y), unpaired, 95% paired-bootstrap interval",
            left_ylabel="X",
            right_ylabel="Y",
            labelsize="medium",
            ticklabelsize="medium",
        )
        ax.axvline(0.5, color="black", linewidth=0.8, linestyle=":")
        return self._save(figure, "probability_of_improvement.png", [ax], [])

    # ------------------------------------------------------------------------ curves

    def curve(self, metric: str) -> Path | None:
        if not self.curved:
            return None
        figure, axes = self._panels(len(self.tasks))
        for ax, task in zip(axes, self.tasks, strict=True):
            for label, runs in self.by_label([r for r in self.curved if r.task == task]).items():
                curves = [read_curve(run.path) for run in runs]
                length = min(len(curve["env_steps"]) for curve in curves)
                x = curves[0]["env_steps"][:length]
                values = np.array([curve[metric][:length] for curve in curves])
                mean, low, high = _mean_band(values)
                color = self.colors[label]
                ax.plot(x, mean, marker="o", markersize=3, color=color)
                ax.fill_between(x, low, high, color=color, alpha=0.15)
                budget = runs[0].spec["budget"]["env_steps"] if runs[0].spec else x[-1]
                if x[-1] < budget:  # demonstrations only: the learner trains no further
                    ax.hlines(mean[-1], x[-1], budget, colors=color, linestyles="--")
                    if runs[0].summary.intervention_rate == 1.0:
                        ax.annotate(
                            f"{label}: {x[-1]:.0f} demonstration steps",
                            (x[-1], mean[-1]),
                            textcoords="offset points",
                            xytext=(4, 4),
                            fontsize=7,
                            color=color,
                        )
            ylabel = f"evaluation {metric}"
            if metric == "return" and self.report["return_to_first_success"]:
                ylabel += " (to first success)"
            ax.set(title=task, xlabel="env steps", ylabel=ylabel)
            if metric == "success":
                ax.set_ylim(-0.02, 1.02)
        labels = [label for label in self.labels if label in self.by_label(self.curved)]
        return self._save(figure, f"{metric}_curve.png", axes, labels)

    def success_with_the_human(self) -> Path | None:
        """Per task, the training episodes' success with the human in the loop (dashed) beside
        the evaluation's success of the agent alone (solid): their gap is what the agent still
        owes the human."""
        curves_of = {
            run.path: curve
            for run in self.curved
            if run.summary.intervention_rate is not None
            and "train_success" in (curve := read_curve(run.path))
        }
        assisted = [run for run in self.curved if run.path in curves_of]
        if not assisted:
            return None
        figure, axes = self._panels(len(self.tasks))
        for ax, task in zip(axes, self.tasks, strict=True):
            for label, runs in self.by_label([r for r in assisted if r.task == task]).items():
                curves = [curves_of[run.path] for run in runs]
                length = min(len(curve["env_steps"]) for curve in curves)
                x = curves[0]["env_steps"][1:length]
                for metric, style in (("success", "-"), ("train_success", "--")):
                    values = np.array([curve[metric][1:length] for curve in curves])
                    _band(ax, x, values, self.colors[label], style)
            ax.set(title=task, xlabel="env steps", ylabel="success", ylim=(-0.02, 1.02))
        labels = [label for label in self.labels if label in self.by_label(assisted)]
        styles = [
            plt.Line2D([], [], color="gray", linestyle="-", label="agent alone (evaluation)"),
            plt.Line2D([], [], color="gray", linestyle="--", label="with the human (training)"),
        ]
        for ax in axes:
            ax.legend(handles=styles, fontsize=7, loc="upper left")
        return self._save(figure, "success_with_the_human.png", axes, labels)

    def success_vs_human_steps(self) -> Path | None:
        human_runs = [r for r in self.curved if r.summary.intervention_rate is not None]
        if not human_runs:
            return None
        figure, axes = self._panels(len(self.tasks))
        for ax, task in zip(axes, self.tasks, strict=True):
            for label, runs in self.by_label([r for r in human_runs if r.task == task]).items():
                for run in runs:
                    curve = read_curve(run.path)
                    dataset = run.summary.dataset_human_steps or 0
                    ax.plot(
                        curve["human_steps"] + dataset,
                        curve["success"],
                        marker=".",
                        alpha=0.6,
                        color=self.colors[label],
                    )
            ax.set(title=task, xlabel="human steps (online + dataset)", ylabel="evaluation success")
            ax.set_ylim(-0.02, 1.02)
        labels = [label for label in self.labels if label in self.by_label(human_runs)]
        return self._save(figure, "success_vs_human_steps.png", axes, labels)

    def human_share(self) -> Path | None:
        online = [r for r in self.curved if (r.summary.intervention_rate or 0) > 0]
        if not online:
            return None
        figure, axes = self._panels(len(self.tasks))
        for ax, task in zip(axes, self.tasks, strict=True):
            for label, runs in self.by_label([r for r in online if r.task == task]).items():
                curves = [read_curve(run.path) for run in runs]
                length = min(len(curve["env_steps"]) for curve in curves)
                if length < 2:
                    continue
                x = curves[0]["env_steps"][1:length]
                values = np.array([curve["intervention_rate"][1:length] for curve in curves])
                _band(ax, x, values, self.colors[label])
            ax.set(
                title=task,
                xlabel="env steps",
                ylabel="human share of the steps since the last point",
                ylim=(-0.02, 1.02),
            )
        labels = [label for label in self.labels if label in self.by_label(online)]
        return self._save(figure, "human_share.png", axes, labels)

    def diagnostics(self) -> Path | None:
        logged = [r for r in self.runs if _diagnostics(r.summary.algo)]
        logs = {id(run): read_csv_columns(run.path / "train.csv") for run in logged}
        logged = [run for run in logged if logs[id(run)]]
        if not logged:
            return None
        keys = list(dict.fromkeys(k for run in logged for k in _diagnostics(run.summary.algo)))
        figure = Figure(figsize=(3.2 * len(keys), 2.8 * len(self.tasks)))
        grid = figure.subplots(len(self.tasks), len(keys), squeeze=False)
        for row, task in enumerate(self.tasks):
            for label, runs in self.by_label([r for r in logged if r.task == task]).items():
                for column, key in enumerate(keys):
                    x, mean = _mean_log([logs[id(run)] for run in runs], key)
                    if x is not None:
                        grid[row][column].plot(x, mean, color=self.colors[label], linewidth=1)
            for column, key in enumerate(keys):
                grid[row][column].set(title=f"{task}: {key}", xlabel="env steps")
        labels = [label for label in self.labels if label in self.by_label(logged)]
        return self._save(figure, "diagnostics.png", list(grid.ravel()), labels)

    def success_per_ratio(self) -> Path | None:
        """Final success per fixed human:agent ratio (pvp counts as 1:1), when ratios vary."""
        ratios: dict[int, float] = {}
        for run in self.runs:
            ratio = _fixed_ratio(run)
            if ratio is not None:
                ratios[id(run)] = ratio
        ratioed = [run for run in self.runs if id(run) in ratios]
        if len(set(ratios.values())) < 2:
            return None
        figure, axes = self._panels(len(self.tasks))
        for ax, task in zip(axes, self.tasks, strict=True):
            by_ratio: dict[float, list[float]] = defaultdict(list)
            for run in ratioed:
                if run.task == task:
                    by_ratio[ratios[id(run)]].append(run.summary.score)
            x = sorted(by_ratio)
            stats = [_mean_band(np.array(by_ratio[r])[:, None]) for r in x]
            means = np.array([s[0][0] for s in stats])
            errors = np.array(
                [[m - s[1][0], s[2][0] - m] for m, s in zip(means, stats, strict=True)]
            )
            ax.bar([f"{r:g}:1" for r in x], means, yerr=errors.T, capsize=4, color="C0")
            ax.set(
                title=task,
                xlabel="human:agent ratio",
                ylabel="final success (mean, 95% bootstrap)",
                ylim=(0, 1.05),
            )
        return self._save(figure, "success_per_ratio.png", axes, [])

    def human_noise(self) -> Path | None:
        """Per task, final success and violations S with eq. 7's bound (dashed) against the
        simulated human's epsilon, one line per kappa, one column per algorithm: when the
        suite's humans differ in epsilon or kappa (mean over seeds, 95% bootstrap)."""
        cells: dict[tuple, dict[str, list]] = defaultdict(lambda: defaultdict(list))
        for run in self.runs:
            human = (run.spec or {}).get("human")
            if not human or human.get("model") != "simulated":
                continue
            summary = run.summary
            key = (run.task, summary.algorithm, human["kappa"], human["epsilon"])
            for figure_key in ("final_success", "violations_discounted", "bound"):
                value = getattr(summary, figure_key)
                if value is not None:
                    cells[key][figure_key].append(value)
        algorithms = sorted({key[1] for key in cells})
        kappas = sorted({key[2] for key in cells})
        epsilons = sorted({key[3] for key in cells})
        if len(kappas) * len(epsilons) < 2:
            return None
        figure = Figure(figsize=(4 * len(algorithms), 3.5 * 2 * len(self.tasks)))
        axes = figure.subplots(2 * len(self.tasks), len(algorithms), squeeze=False)
        for block, task in enumerate(self.tasks):
            success_axes, violation_axes = axes[2 * block], axes[2 * block + 1]
            for column, algorithm in enumerate(algorithms):
                for color, kappa in enumerate(kappas):
                    points = [(e, cells[(task, algorithm, kappa, e)]) for e in epsilons]
                    points = [(e, cell) for e, cell in points if cell["final_success"]]
                    if not points:  # no finished run of this algorithm with this kappa (yet)
                        continue
                    x = [e for e, _ in points]
                    for ax, figure_key in (
                        (success_axes[column], "final_success"),
                        (violation_axes[column], "violations_discounted"),
                    ):
                        bands = [_mean_band(np.array(c[figure_key])[:, None]) for _, c in points]
                        means = np.array([b[0][0] for b in bands])
                        errors = np.array(
                            [[m - b[1][0], b[2][0] - m] for m, b in zip(means, bands, strict=True)]
                        )
                        ax.errorbar(
                            x, means, yerr=errors.T, marker="o", capsize=3, color=_color(color)
                        )
                    bounds = [np.mean(c["bound"]) if c["bound"] else np.nan for _, c in points]
                    violation_axes[column].plot(x, bounds, linestyle="--", color=_color(color))
                success_axes[column].set(
                    title=f"{algorithm}, {task}",
                    xlabel="epsilon",
                    ylabel="final success",
                    ylim=(-0.02, 1.05),
                )
                violation_axes[column].set(xlabel="epsilon", ylabel="S (dashed: eq. 7 bound)")
        legend = [f"kappa {kappa:g}" for kappa in kappas]
        handles = [plt.Line2D([], [], color=_color(i), marker="o") for i in range(len(kappas))]
        return self._save(figure, "human_noise.png", list(axes.ravel()), legend, handles)

    # ------------------------------------------------------------------------ helpers

    def _panels(self, count: int):
        figure = Figure(figsize=(5 * count, 4))
        return figure, list(figure.subplots(1, count, squeeze=False)[0])

    def _save(self, figure: Figure, name: str, axes, labels: list[str], handles=None) -> Path:
        """Title, one legend below the panels, then the PNG (written atomically)."""
        figure.suptitle(self.title, fontsize="medium")
        if labels:
            handles = handles or [
                plt.Line2D([], [], color=self.colors[label], marker="o", linewidth=2)
                for label in labels
            ]
            figure.legend(
                handles,
                labels,
                loc="lower center",
                ncol=min(len(labels), 5),
                fontsize="small",
                frameon=False,
            )
            rows = -(-len(labels) // 5)
            figure.tight_layout(rect=(0, 0.06 * rows / (figure.get_figheight() / 4), 1, 1))
        else:
            figure.tight_layout()
        return _write_png(figure, self.out / name)

    def _save_pyplot(self, figure, name: str) -> Path:
        try:
            return _write_png(figure, self.out / name)
        finally:
            plt.close(figure)


def _write_png(figure, path: Path) -> Path:
    with replacing(path) as temporary:
        figure.savefig(temporary, dpi=110, bbox_inches="tight")
    return path


def _color(index: int):
    palette = plt.get_cmap("tab10" if index < 10 else "tab20")
    return palette(index % 10 if index < 10 else index % 20)


def _band(ax, x: np.ndarray, values: np.ndarray, color, linestyle: str = "-") -> None:
    """The mean over rows (seeds) as a line with markers, its 95% band shaded."""
    mean, low, high = _mean_band(values)
    ax.plot(x, mean, marker="o", markersize=3, color=color, linestyle=linestyle)
    ax.fill_between(x, low, high, color=color, alpha=0.15)


def _mean_band(values: np.ndarray, seed: int = 0) -> tuple[np.ndarray, ...]:
    """The mean over rows (seeds) of each column and its 95% percentile bootstrap interval
    (rows resampled): it lies within the range of the values, [0, 1] for success."""
    mean = np.nanmean(values, axis=0)
    if len(values) < 2:
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(values), size=(BAND_REPS, len(values)))
    means = np.nanmean(values[draws], axis=1)
    low, high = np.nanquantile(means, [0.025, 0.975], axis=0)
    return mean, low, high


def _mean_log(logs: list[dict[str, np.ndarray]], key: str):
    """The mean over runs of a train.csv column, on the first run's env steps."""
    series = [log[key] for log in logs if key in log and not np.all(np.isnan(log[key]))]
    if not series:
        return None, None
    length = min(len(s) for s in series)
    x = next(log["env_steps"] for log in logs if key in log)[:length]
    return x, np.nanmean(np.array([s[:length] for s in series]), axis=0)


def _diagnostics(algo: str) -> tuple[str, ...]:
    """The training-log columns the algorithm declares for the report (none: unknown here)."""
    return ALGORITHMS.get(algo).diagnostics if algo in ALGORITHMS else ()


def _fixed_ratio(run: Run) -> float | None:
    """The run's fixed human:agent ratio, as its algorithm declares it (None: none, or a
    config this version cannot read)."""
    algorithm = (run.spec or {}).get("algorithm")
    if not algorithm:
        return None
    try:
        return validate_algorithm(algorithm).fixed_human_to_agent
    except BadInput:
        return None


def _pair_name(entry: dict) -> str:
    x = entry["algorithm_best"] if isinstance(entry["algorithm"], list) else entry["algorithm"]
    y = entry["vs_best"] if isinstance(entry["vs"], list) else entry["vs"]
    human = f" ({entry['human']})" if entry["human"] and entry["human"] != "None" else ""
    return f"{x}{human} ; {y}"


def _best_label(entry: dict, figures: _Figures) -> str:
    x = entry["algorithm_best"] or entry["algorithm"]
    return f"{x} / {entry['human']}" if figures.several else x
