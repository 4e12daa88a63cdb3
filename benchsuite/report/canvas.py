"""What every figure of a report shares: one colour per label, a title naming the suite, its
humans and its seeds, one panel per task, one legend below the panels, the PNG written
atomically; and the one band every figure draws, the mean over seeds with its 95% bootstrap
interval."""

from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # rliable draws with pyplot: no GUI backend

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from benchsuite.files import replacing
from benchsuite.report.leaderboard import several_humans
from benchsuite.report.runs import Run

BAND_REPS = 1000
"""Bootstrap resamples of a band at each of its points (seeded)."""


class Canvas:
    """A report's finished runs, the order and colours of their labels (the leaderboard's),
    and how figures of them are laid out and saved."""

    def __init__(self, out: Path, runs: list[Run], report: dict):
        self.out = out
        self.runs = runs
        self.report = report
        self.several = several_humans([run.summary for run in runs])
        order = [self.label(row) for row in report["leaderboard"] if row["iqm_success"] is not None]
        self.labels = [label for label in order if any(self.label_of(r) == label for r in runs)]
        self.colors = {label: color(i) for i, label in enumerate(self.labels)}
        self.tasks = sorted({run.task for run in runs})
        self.curved = [run for run in runs if (run.path / "curve.csv").is_file()]
        seeds = report["seeds"]
        span = f"seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"seed {seeds[0]}"
        humans = "; ".join(report["humans"]) or "no human"
        self.title = f"{report['suite'] or out.name}: {humans}; {span} ({len(seeds)})"

    def label(self, row: dict) -> str:
        """A leaderboard row's label in the figures."""
        return self._label(row["algorithm"], row["human"])

    def label_of(self, run: Run) -> str:
        return self._label(run.summary.algorithm_label, run.summary.human_label)

    def _label(self, algorithm: str, human: str | None) -> str:
        return f"{algorithm} / {human}" if self.several else algorithm

    def by_label(self, runs: list[Run]) -> dict[str, list[Run]]:
        """`runs` grouped by label, in the leaderboard's order."""
        groups: dict[str, list[Run]] = defaultdict(list)
        for run in runs:
            groups[self.label_of(run)].append(run)
        return {label: groups[label] for label in self.labels if label in groups}

    def panels(self, count: int) -> tuple[Figure, list]:
        figure = Figure(figsize=(5 * count, 4))
        return figure, list(figure.subplots(1, count, squeeze=False)[0])

    def save(self, figure: Figure, name: str, axes, runs: list[Run], handles=None) -> Path:
        """Title, one legend below the panels for the labels of `runs` (or `handles`, a
        pair of lists of handles and their labels), then the PNG."""
        figure.suptitle(self.title, fontsize="medium")
        lines, labels = handles or self._legend(runs)
        if labels:
            figure.legend(
                lines,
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
        return write_png(figure, self.out / name)

    def save_pyplot(self, figure, name: str) -> Path:
        """The PNG of a figure pyplot made (rliable's), then closed."""
        try:
            return write_png(figure, self.out / name)
        finally:
            plt.close(figure)

    def _legend(self, runs: list[Run]) -> tuple[list, list[str]]:
        labels = list(self.by_label(runs))
        lines = [
            plt.Line2D([], [], color=self.colors[label], marker="o", linewidth=2)
            for label in labels
        ]
        return lines, labels


def write_png(figure, path: Path) -> Path:
    with replacing(path) as temporary:
        figure.savefig(temporary, dpi=110, bbox_inches="tight")
    return path


def color(index: int):
    palette = plt.get_cmap("tab10" if index < 10 else "tab20")
    return palette(index % 10 if index < 10 else index % 20)


def band(ax, x, values: np.ndarray, color, linestyle: str = "-") -> np.ndarray:
    """The mean over rows (seeds) as a line with markers, its 95% band shaded; returns the
    mean."""
    mean, low, high = mean_band(values)
    ax.plot(x, mean, marker="o", markersize=3, color=color, linestyle=linestyle)
    ax.fill_between(x, low, high, color=color, alpha=0.15)
    return mean


def error_bars(samples: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
    """Each sample's mean and its 95% bootstrap interval as matplotlib's `yerr` (2 x n: the
    distances below and above the mean)."""
    bands = [mean_band(np.array(sample)[:, None]) for sample in samples]
    means = np.array([mean[0] for mean, _, _ in bands])
    below = means - np.array([low[0] for _, low, _ in bands])
    above = np.array([high[0] for _, _, high in bands]) - means
    return means, np.array([below, above])


def mean_band(values: np.ndarray, seed: int = 0) -> tuple[np.ndarray, ...]:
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


def aligned(curves: list[dict], metric: str, first: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The curves' env steps and `metric` (runs x points) from point `first` on, cut to the
    shortest curve."""
    length = min(len(curve["env_steps"]) for curve in curves)
    x = curves[0]["env_steps"][first:length]
    return x, np.array([curve[metric][first:length] for curve in curves])
