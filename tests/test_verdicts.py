"""Verdicts a researcher can cite: paired comparisons recomputed by independent arithmetic,
their verdicts and correction, labels that hold one config, a report that leaves its results
folder alone, a table that fits 80 columns, and seeds that pair runs."""

import hashlib
import json
import textwrap

import numpy as np
import pytest
from conftest import flat, run_cli
from rich.console import Console
from rliable import library as rly
from rliable import metrics
from scipy.stats import trim_mean
from test_report import report_json

from benchsuite.config import Comparison, load_suite
from benchsuite.plan import plan
from benchsuite.records import RunSummary
from benchsuite.report.comparisons import compare
from benchsuite.report.stats import (
    BOOTSTRAP_REPS,
    fewest_pairs,
    iqm_with_interval,
    paired_difference,
    seeds_needed,
)

TASKS = ["reach-v3", "push-v3", "door-open-v3"]


def _matrix(level: float, seed: int, seeds: int = 8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(level + rng.normal(0.0, 0.15, size=(seeds, len(TASKS))), 0, 1).round(1)


REF = _matrix(0.4, 1)
BETTER = np.clip(REF + 0.4, 0, 1)  # clearly better on every (task, seed)
EQUAL = REF.copy()  # the same scores


def _independent(x: np.ndarray, y: np.ndarray, level: float) -> tuple[float, float, float]:
    """The paired stratified bootstrap written out: the tool's draws (default_rng(0), seeds
    drawn per resample and task), IQM by scipy, one resample at a time."""
    draws = np.random.default_rng(0).integers(0, len(x), size=(BOOTSTRAP_REPS, *x.shape))
    diffs = []
    columns = np.arange(x.shape[1])
    for draw in draws:  # draw[i, t]: the seed in row i of task t's resample, for x and y alike
        xs, ys = x[draw, columns], y[draw, columns]
        diffs.append(trim_mean(xs.ravel(), 0.25) - trim_mean(ys.ravel(), 0.25))
    tail = (1 - level) / 2
    low, high = np.quantile(diffs, [tail, 1 - tail])
    return trim_mean(x.ravel(), 0.25) - trim_mean(y.ravel(), 0.25), low, high


@pytest.mark.parametrize("level", [0.95, 0.99])
def test_the_paired_difference_is_the_bootstrap_written_out(level):
    for x in (BETTER, EQUAL, _matrix(0.5, 2)):
        stats = paired_difference([x], [REF], level)
        diff, low, high = _independent(x, REF, level)
        assert stats["diff"] == pytest.approx(diff)
        assert stats["diff_low"] == pytest.approx(low)
        assert stats["diff_high"] == pytest.approx(high)
        # the probability of improvement is rliable's
        expected = metrics.probability_of_improvement(x, REF)
        assert stats["prob_improvement"] == pytest.approx(expected)
        assert stats["prob_low"] <= stats["prob_improvement"] <= stats["prob_high"]


def test_verdicts_on_a_clearly_better_and_an_equal_algorithm():
    better = paired_difference([BETTER], [REF])
    assert better["diff_low"] > 0 and better["prob_improvement"] > 0.9
    equal = paired_difference([EQUAL], [REF])
    assert equal["diff"] == equal["diff_low"] == equal["diff_high"] == 0.0  # pairs cancel
    worse = paired_difference([REF], [BETTER])
    assert worse["diff_high"] < 0
    # pairing: the same scores shuffled across seeds are no longer equal pair by pair
    shuffled = paired_difference([REF[::-1]], [REF])
    assert shuffled["diff"] == 0.0 and shuffled["diff_low"] < 0 < shuffled["diff_high"]


def _summaries(cells: dict[str, np.ndarray]) -> list[RunSummary]:
    return _cells_summaries(cells, TASKS)


def _cells_summaries(cells: dict[str, np.ndarray], tasks: list[str]) -> list[RunSummary]:
    """Finished runs with these (seeds, tasks) score matrices, one per algorithm."""
    return [
        RunSummary(
            run_id=f"{task}.{name}.h.s{seed}",
            suite="t",
            algorithm=name,
            algo="pvp",
            human="h",
            task=task,
            seed=seed,
            status="done",
            final_success=float(matrix[seed, t]),
        )
        for name, matrix in cells.items()
        for seed in range(len(matrix))
        for t, task in enumerate(tasks)
    ]


def test_the_report_decides_each_comparison_with_a_bonferroni_level():
    summaries = _summaries({"ref": REF, "better": BETTER, "equal": EQUAL, "noisy": _matrix(0.5, 3)})
    comparisons = [Comparison(algorithm=a, vs="ref") for a in ("better", "equal", "noisy")]
    entries, correction = compare(summaries, comparisons, alpha=0.05, looks=2)
    assert correction["level"] == pytest.approx(1 - 0.05 / 6)  # 3 comparisons x 2 looks
    verdicts = {e["algorithm"]: e for e in entries}
    assert verdicts["better"]["verdict"] == "better"
    assert verdicts["equal"]["verdict"] == "unresolved"
    assert verdicts["equal"]["seeds_needed"] is None  # no difference to resolve
    order = np.argsort(TASKS)  # the report's matrices hold the tasks in sorted order
    for entry in entries:  # each interval is that of the corrected level
        x = {"better": BETTER, "equal": EQUAL, "noisy": _matrix(0.5, 3)}[entry["algorithm"]]
        _, low, high = _independent(x[:, order], REF[:, order], correction["level"])
        assert (entry["diff_low"], entry["diff_high"]) == pytest.approx((low, high))
        assert entry["seeds"] == 8 and entry["tasks"] == sorted(TASKS)


def test_the_seeds_needed_follow_the_paired_variance():
    # half-width 0.2 towards 0 at 5 seeds around a difference of 0.1: more than 5 * (0.2 / 0.1)^2
    assert seeds_needed(0.1, -0.1, 0.3, 5) == 21
    assert seeds_needed(-0.1, -0.3, 0.1, 5) == 21
    assert seeds_needed(0.2, 0.0, 0.4, 3) == 4  # touching 0: one seed more
    assert seeds_needed(0.0, -0.1, 0.1, 5) is None


def test_no_verdict_from_fewer_differing_pairs_than_a_sign_flip_test_needs():
    # 2^(1 - n) <= 1 - level: 6 pairs at 95%, 7 at 97.5% (2 comparisons), 9 at 1 - 0.05/7
    assert [fewest_pairs(level) for level in (0.95, 0.975, 1 - 0.05 / 7)] == [6, 7, 9]
    # every sign pattern of n pairs is equally likely under "no difference": all n of one sign
    # has probability 2^(1 - n), which falls to 1 - level first at fewest_pairs
    for level in (0.95, 0.975, 0.99):
        n = fewest_pairs(level)
        assert 2.0 ** (1 - n) <= 1 - level < 2.0 ** (2 - n)
    # three seeds on one task, every pair +0.1 to +0.3: the bootstrap interval excludes 0, as
    # it does for a chance pattern one time in four; the report does not call it better
    x, y = np.array([[0.6], [0.4], [0.7]]), np.array([[0.3], [0.3], [0.5]])
    assert paired_difference([x], [y])["diff_low"] > 0
    summaries = _cells_summaries({"a": x, "b": y}, ["reach-v3"])
    (entry,), _ = compare(summaries, [Comparison(algorithm="a", vs="b")])
    assert entry["verdict"] == "unresolved" and entry["why"] == "too few differing pairs: 3 < 6"
    assert entry["seeds_needed"] == 6  # the seeds of the one task that a verdict needs at least
    # the same differences on enough pairs decide
    many = [s.model_copy(update={"seed": s.seed + 3 * k}) for k in range(3) for s in summaries]
    (entry,), _ = compare(many, [Comparison(algorithm="a", vs="b")])
    assert entry["verdict"] == "better" and entry["why"] is None
    # tied pairs have no sign: 4 differing pairs and 4 ties at 1.0 are still too few
    ties = np.array([[1.0, 0.6], [1.0, 0.5], [1.0, 0.7], [1.0, 0.8]])
    tied = _cells_summaries({"a": ties, "b": ties - [[0.0, 0.3]]}, ["reach-v3", "push-v3"])
    (entry,), _ = compare(tied, [Comparison(algorithm="a", vs="b")])
    assert entry["diff_low"] > 0 and entry["why"] == "too few differing pairs: 4 < 6"
    assert entry["seeds_needed"] == 6  # half the pairs tie: 6 seeds for 6 that differ


def test_a_group_side_is_its_best_member_chosen_in_every_resample():
    summaries = _summaries({"ref": REF, "weak": REF, "strong": BETTER})
    group = Comparison(algorithm=["weak", "strong"], vs="ref", name="best vs ref")
    (entry,), _ = compare(summaries, [group])
    assert entry["algorithm_best"] == "strong" and entry["verdict"] == "better"
    stats = paired_difference([REF, BETTER], [REF])
    assert (
        entry["diff"]
        == pytest.approx(stats["diff"])
        == pytest.approx(trim_mean(BETTER.ravel(), 0.25) - trim_mean(REF.ravel(), 0.25))
    )


def test_the_iqm_interval_is_rliables():
    scores = _matrix(0.5, 4)
    estimate, low, high = iqm_with_interval(scores)
    points, intervals = rly.get_interval_estimates(
        {"x": scores}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=4000
    )
    assert estimate == pytest.approx(points["x"][0])
    # two bootstraps of the same statistic, different draws: within Monte-Carlo error
    assert low == pytest.approx(intervals["x"][0, 0], abs=0.02)
    assert high == pytest.approx(intervals["x"][1, 0], abs=0.02)


# ----------------------------------------------------------------- one label, one config


def _planned_folder(tmp_path):
    """A suite's planned runs written as results (made-up scores), beside runs of an older
    config of `bc` under the same label."""
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text(
        textwrap.dedent("""\
        name: s
        seeds: 3
        budget: {env_steps: 100, eval_every: 50}
        tasks: [reach-v3]
        humans: {careful: {model: simulated}}
        algorithms:
          pvp: {algo: pvp}
          bc: {algo: bc, demo_steps: 50}
        """)
    )
    folder = tmp_path / "results" / "s"
    for run in plan(load_suite(suite_file)):
        spec = run.as_dict()
        _write(folder, spec, 0.9 if run.algorithm == "bc" else 0.5, "2026-12-16T12:00:00+0000")
    stale = load_suite(suite_file, ["algorithms.bc.demo_steps=20"])
    for run in plan(stale):
        if run.algorithm == "bc":
            _write(folder, run.as_dict(), 0.0, "2026-12-15T12:00:00+0000")
    return suite_file, folder


def _write(folder, spec: dict, success: float, started: str) -> None:
    import yaml

    run = folder / spec["run_id"]
    run.mkdir(parents=True)
    (run / "spec.yaml").write_text(yaml.safe_dump(spec))
    (run / "repro.json").write_text(json.dumps({"started": started}))
    summary = {
        "run_id": spec["run_id"],
        "suite": "s",
        "algorithm": spec["algorithm_name"],
        "algo": spec["algorithm"]["algo"],
        "task": spec["task"],
        "human": spec["human_name"],
        "seed": spec["seed"],
        "status": "done",
        "final_success": success,
    }
    (run / "summary.json").write_text(json.dumps(summary))


def test_a_label_of_two_configs_is_refused_unless_told_which(tmp_path):
    suite_file, folder = _planned_folder(tmp_path)
    refused = run_cli("report", str(folder), "--no-plots")
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    message = flat(refused.stderr)
    assert "label bc" in message and "algorithm.demo_steps (20, 50)" in message
    assert "label pvp" not in message
    assert len(refused.stderr.strip().splitlines()) == 1  # one line
    # --suite: exactly the runs the suite plans now
    chosen = report_json(str(folder), "--suite", str(suite_file))
    rows = {row["algorithm"]: row for row in chosen["leaderboard"]}
    assert rows["bc"]["runs"] == 3 and rows["bc"]["iqm_success"] == pytest.approx(0.9)
    # ... with --set, the older config's runs instead
    older = report_json(
        str(folder), "--suite", str(suite_file), "--set", "algorithms.bc.demo_steps=20"
    )
    assert {row["algorithm"]: row["iqm_success"] for row in older["leaderboard"]}["bc"] == 0.0
    # --latest: the newest config of each label, and what it dropped
    latest = report_json(str(folder), "--latest")
    assert {row["algorithm"]: row["runs"] for row in latest["leaderboard"]} == {"bc": 3, "pvp": 3}
    (note,) = latest["notes"]
    assert "bc" in note and "dropped 3" in note and "demo_steps" in note
    both = run_cli("report", str(folder), "--latest", "--suite", str(suite_file))
    assert both.returncode == 2


def _digest(folder) -> dict:
    return {
        str(path.relative_to(folder)): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


def test_report_out_leaves_the_results_folder_byte_for_byte(tmp_path):
    suite_file, folder = _planned_folder(tmp_path)
    before = _digest(folder)
    out = tmp_path / "elsewhere"
    done = run_cli(
        "report", str(folder), "--suite", str(suite_file), "--vs", "pvp", "--out", str(out)
    )
    assert done.returncode == 0, done.stderr
    assert _digest(folder) == before
    assert {"report.md", "report.json", "aggregates.png"} <= {p.name for p in out.iterdir()}
    report = json.loads((out / "report.json").read_text())
    assert {"leaderboard", "per_task", "comparisons", "correction", "human_share"} <= set(report)
    (entry,) = report["per_task"][:1]
    assert entry["seeds"] == [0, 1, 2] and entry["values"] == [0.9, 0.9, 0.9]


# ----------------------------------------------------------------- the terminal table


def test_the_table_fits_80_columns_and_cuts_no_name():
    from benchsuite.report.render import print_report

    rows = []
    for name, iqm in (("pvp_adapt", 0.84), ("hg_dagger", 0.94), ("pvp_2to1_long_name", 0.5)):
        rows.append(
            {
                "algorithm": name,
                "human": None,
                "iqm_success": iqm,
                "ci_low": iqm - 0.31,
                "ci_high": iqm + 0.05,
                "mean_return": 2493.2,
                "human_steps": 2163.3,
                "intervention_rate": 0.2213,
                "violations_discounted": 12.0234,
                "bound_held": 0.8,
                "bound_discounted_held": 1.0,
                "runs": 15,
                "wall_s": 91.2,
            }
        )
    entry = {
        "name": "best of (pvp, pvp_2to1, pvp_sched, pvp_adapt) vs best of (bc, hg_dagger, sirius)",
        "algorithm": ["pvp"],
        "vs": ["bc"],
        "human": None,
        "algorithm_best": "pvp",
        "vs_best": "bc",
        "diff": -0.1234,
        "diff_low": -0.31,
        "diff_high": 0.05,
        "prob_improvement": 0.4,
        "prob_low": 0.2,
        "prob_high": 0.6,
        "verdict": "unresolved",
        "seeds": 5,
        "seeds_needed": 40,
        "level": 0.99,
    }
    report = {
        "title": "bench: 120 runs",
        "notes": [],
        "leaderboard": rows,
        "comparisons": [entry],
        "correction": {"alpha": 0.05, "comparisons": 2, "looks": 1, "level": 0.975},
        "rounds": None,
    }
    console = Console(width=80, record=True, color_system=None)
    print_report(console, report)
    text = console.export_text()
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "…" not in text
    for row in rows:
        assert any(line.lstrip().startswith(row["algorithm"] + " ") for line in text.splitlines())
    assert "0.84 [0.53, 0.89]" in text and "-0.12 [-0.31, +0.05]" in text


# ----------------------------------------------------------------- paired runs


def test_a_seed_gives_every_algorithm_the_same_goals_and_human_stream(monkeypatch):
    """Two algorithms that act differently, one seed: the same goal in each training episode,
    the same evaluation goals, the human's generator in the same state at the start."""
    from benchsuite.budget import Budget
    from benchsuite.humans.simulated import SimulatedHuman
    from benchsuite.registry import TASKS
    from benchsuite.tasks.metaworld import MetaWorldEnv
    from benchsuite.training import train

    training_goals, evaluation_goals, human_draws = [], [], []
    reset = MetaWorldEnv.reset

    def recording_reset(self, *, seed=None, options=None):
        obs, info = reset(self, seed=seed, options=options)
        given = (options or {}).get("goal") is not None
        (evaluation_goals if given else training_goals)[-1].append(self.goal.round(6).tolist())
        return obs, info

    init = SimulatedHuman.__init__

    def recording_init(self, config, task, seed):
        init(self, config, task, seed)
        human_draws[-1].append(self.rng.bit_generator.state)

    monkeypatch.setattr(MetaWorldEnv, "reset", recording_reset)
    monkeypatch.setattr(SimulatedHuman, "__init__", recording_init)
    budget = Budget(env_steps=120, eval_every=120, eval_episodes=2, horizon=20)
    for algorithm in ({"algo": "pvp", "learning_starts": 10}, {"algo": "bc", "demo_steps": 120}):
        for log in (training_goals, evaluation_goals, human_draws):
            log.append([])
        train(TASKS.get("reach-v3"), algorithm, {"epsilon": 0.1, "kappa": 0.2}, budget, seed=7)
    pvp_goals, bc_goals = training_goals
    common = min(len(pvp_goals), len(bc_goals))
    assert common >= 5 and pvp_goals[:common] == bc_goals[:common]
    assert evaluation_goals[0] == evaluation_goals[1] and len(evaluation_goals[0]) == 4
    assert human_draws[0] == human_draws[1]
