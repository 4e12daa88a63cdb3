"""Plots of a results folder (matplotlib, PNG): success and return against env steps (mean
and a shaded 95% interval across seeds, one line per algorithm: the source paper's figures
1 and 2), success against human steps (human efficiency), when the algorithms differ in
their fixed human:agent ratio, final success per ratio (the paper's figure 3), and, when the
simulated humans differ in epsilon or kappa, success and violations S against them."""

from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml
from matplotlib.figure import Figure  # no pyplot: no GUI backend, no global figure state

from benchsuite.runner.store import read_curve


def _label(summary: dict, several_humans: bool) -> str:
    human = summary["human"]
    return f"{summary['algorithm']} / {human}" if several_humans and human else summary["algorithm"]


def _band(ax, x: np.ndarray, values: np.ndarray, label: str) -> None:
    mean = np.nanmean(values, axis=0)
    if len(values) > 1:
        half = 1.96 * np.nanstd(values, axis=0, ddof=1) / np.sqrt(len(values))
        ax.fill_between(x, mean - half, mean + half, alpha=0.2)
    ax.plot(x, mean, label=f"{label} (n={len(values)})")


def write_plots(results: Path, summaries: list[dict]) -> list[Path]:
    done = [
        s
        for s in summaries
        if s["status"] == "done"
        and (results / s["run_id"] / "curve.csv").is_file()
        and (results / s["run_id"] / "spec.yaml").is_file()
    ]
    if not done:
        return []
    several_humans = len({s["human"] for s in done if s["human"]}) > 1
    curves: dict[tuple, list[dict]] = defaultdict(list)
    for summary in done:
        curves[(summary["task"], _label(summary, several_humans))].append(
            read_curve(results / summary["run_id"])
        )
    tasks = sorted({task for task, _ in curves})
    written = []
    for metric, name in (("success", "success_curve.png"), ("return", "return_curve.png")):
        figure, axes = _figure(len(tasks))
        for ax, task in zip(axes[0], tasks, strict=True):
            for (curve_task, label), runs in sorted(curves.items()):
                if curve_task != task:
                    continue
                length = min(len(run["env_steps"]) for run in runs)
                x = runs[0]["env_steps"][:length]
                _band(ax, x, np.array([run[metric][:length] for run in runs]), label)
            ax.set(title=task, xlabel="env steps", ylabel=f"evaluation {metric}")
            if metric == "success":
                ax.set_ylim(-0.02, 1.02)
            ax.legend(fontsize=7)
        written.append(_save(figure, results / name))
    figure, axes = _figure(len(tasks))
    for ax, task in zip(axes[0], tasks, strict=True):
        for (curve_task, label), runs in sorted(curves.items()):
            if curve_task == task and not np.all(np.isnan(runs[0]["human_steps"])):
                for i, run in enumerate(runs):
                    ax.plot(
                        run["human_steps"],
                        run["success"],
                        marker=".",
                        alpha=0.6,
                        color=f"C{sorted(curves).index((curve_task, label)) % 10}",
                        label=label if i == 0 else None,
                    )
        ax.set(title=task, xlabel="human steps", ylabel="evaluation success")
        ax.legend(fontsize=7)
    written.append(_save(figure, results / "success_vs_human_steps.png"))
    for extra in (_ratio_plot(results, done), _noise_plot(results, done)):
        if extra:
            written.append(extra)
    return written


def _ratio_plot(results: Path, done: list[dict]) -> Path | None:
    """Final success per fixed human:agent ratio (pvp counts as 1:1), when ratios vary."""
    by_ratio: dict[float, list[float]] = defaultdict(list)
    for summary in done:
        spec = yaml.safe_load((results / summary["run_id"] / "spec.yaml").read_text())
        algorithm = spec["algorithm"]
        if algorithm["algo"] == "pvp":
            by_ratio[1.0].append(summary["final_success"])
        elif algorithm["algo"] == "pvp_reweight" and algorithm["ratio"]["mode"] == "fixed":
            by_ratio[algorithm["ratio"]["human_to_agent"]].append(summary["final_success"])
    if len(by_ratio) < 2:
        return None
    ratios = sorted(by_ratio)
    means, errors = zip(*(_mean_interval(by_ratio[r]) for r in ratios), strict=True)
    figure, axes = _figure(1)
    ax = axes[0][0]
    ax.bar([f"{r:g}:1" for r in ratios], means, yerr=errors, capsize=4)
    ax.set(xlabel="human:agent ratio", ylabel="final success (mean, 95% interval)", ylim=(0, 1.05))
    return _save(figure, results / "success_per_ratio.png")


def _noise_plot(results: Path, done: list[dict]) -> Path | None:
    """Per task, final success and violations S with eq. 7's bound (dashed) against the
    simulated human's epsilon, one line per kappa, one column per algorithm: when the suite's
    humans differ in epsilon or kappa (mean over seeds, 95% interval)."""
    cells: dict[tuple, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for summary in done:
        human = yaml.safe_load((results / summary["run_id"] / "spec.yaml").read_text())["human"]
        if not human or human.get("model") != "simulated":
            continue
        key = (summary["task"], summary["algorithm"], human["kappa"], human["epsilon"])
        for figure_key in ("final_success", "violations_discounted", "bound"):
            if summary.get(figure_key) is not None:
                cells[key][figure_key].append(summary[figure_key])
    tasks = sorted({key[0] for key in cells})
    algorithms = sorted({key[1] for key in cells})
    kappas = sorted({key[2] for key in cells})
    epsilons = sorted({key[3] for key in cells})
    if len(kappas) * len(epsilons) < 2:
        return None
    figure = Figure(figsize=(4 * len(algorithms), 3.5 * 2 * len(tasks)))
    axes = figure.subplots(2 * len(tasks), len(algorithms), squeeze=False)
    for block, task in enumerate(tasks):
        success_axes, violation_axes = axes[2 * block], axes[2 * block + 1]
        for column, algorithm in enumerate(algorithms):
            for color, kappa in enumerate(kappas):
                points = [(e, cells[(task, algorithm, kappa, e)]) for e in epsilons]
                points = [(e, cell) for e, cell in points if cell["final_success"]]
                if not points:  # no finished run of this algorithm with this kappa (yet)
                    continue
                x = [e for e, _ in points]
                for ax, key in (
                    (success_axes[column], "final_success"),
                    (violation_axes[column], "violations_discounted"),
                ):
                    means, halves = zip(*(_mean_interval(c[key]) for _, c in points), strict=True)
                    ax.errorbar(
                        x,
                        means,
                        yerr=halves,
                        marker="o",
                        capsize=3,
                        color=f"C{color}",
                        label=f"kappa {kappa:g}",
                    )
                bounds = [np.mean(c["bound"]) if c["bound"] else np.nan for _, c in points]
                violation_axes[column].plot(x, bounds, linestyle="--", color=f"C{color}")
            success_axes[column].set(
                title=f"{algorithm}, {task}",
                xlabel="epsilon",
                ylabel="final success",
                ylim=(-0.02, 1.05),
            )
            violation_axes[column].set(xlabel="epsilon", ylabel="S (dashed: eq. 7 bound)")
            success_axes[column].legend(fontsize=7)
    return _save(figure, results / "human_noise.png")


def _mean_interval(values: list[float]) -> tuple[float, float]:
    if not values:
        return float("nan"), 0.0
    half = 1.96 * np.std(values, ddof=1) / np.sqrt(len(values)) if len(values) > 1 else 0.0
    return float(np.mean(values)), float(half)


def _figure(panels: int):
    figure = Figure(figsize=(5 * panels, 4))
    return figure, figure.subplots(1, panels, squeeze=False)


def _save(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    temporary = path.with_name(f".{path.name}.tmp.png")
    figure.savefig(temporary, dpi=110)
    temporary.replace(path)
    return path
