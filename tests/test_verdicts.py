"""Verdicts a researcher can cite: the exact sign-flip test and its interval recomputed by
enumeration, Holm's step-down, equivalence, groups, seeds planned by power and checked by
simulation, designs that cannot decide refused; the descriptions (IQM difference, P(X > Y))
recomputed; labels that hold one config, a report that leaves its results folder alone, a
table that fits 80 columns, and seeds that pair runs."""

import hashlib
import itertools
import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import scipy.stats
from conftest import flat, run_cli
from rich.console import Console
from rliable import library as rly
from rliable import metrics
from scipy.stats import trim_mean
from test_report import report_json

from benchsuite.config import Comparison, load_suite
from benchsuite.plan import plan
from benchsuite.records import RunSpec, RunSummary
from benchsuite.report.comparisons import Design, compare
from benchsuite.report.runs import load_runs
from benchsuite.report.stats import BOOTSTRAP_REPS, iqm_with_interval, paired_difference
from benchsuite.verdicts import signflip
from benchsuite.verdicts.error import look_alphas, spent, step_down
from benchsuite.verdicts.power import fewest_pairs, seeds_for_power

TASKS = ["reach-v3", "push-v3", "door-open-v3"]
ROOT = Path(__file__).resolve().parent.parent


def _matrix(level: float, seed: int, seeds: int = 8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(level + rng.normal(0.0, 0.15, size=(seeds, len(TASKS))), 0, 1).round(1)


REF = _matrix(0.4, 1)
BETTER = np.clip(REF + 0.4, 0, 1)  # clearly better on every (task, seed)
EQUAL = REF.copy()  # the same scores


# ----------------------------------------------------------------- the exact test


def _enumerated(differences: np.ndarray, shift: float = 0.0) -> tuple[float, float]:
    """One-sided p values of "the difference is `shift`" (against above, below) over all
    2^P sign patterns, written out: the mean of each task's mean difference, flipped."""
    centred = differences - shift
    observed = centred.mean(axis=0).mean()
    flips = np.array(list(itertools.product([1.0, -1.0], repeat=centred.size)))
    means = (flips.reshape(-1, *centred.shape) * centred).mean(axis=1).mean(axis=1)
    return np.mean(means >= observed - 1e-12), np.mean(means <= observed + 1e-12)


def test_the_exact_p_is_every_sign_pattern_counted():
    rng = np.random.default_rng(3)
    for _ in range(20):
        seeds = int(rng.integers(1, 5))
        d = rng.integers(-6, 7, size=(seeds, 3)) / 10
        above, below = _enumerated(d)
        assert signflip.p_value(d).p == pytest.approx(min(1.0, 2 * min(above, below)))
        assert signflip.p_value(d).exact
    # scipy's paired permutation test, which enumerates the patterns, agrees
    x, y = _matrix(0.5, 4, seeds=4), _matrix(0.4, 5, seeds=4)
    scipys = scipy.stats.permutation_test(
        (x.ravel(), y.ravel()),
        lambda a, b, axis: np.mean(a - b, axis=axis),
        permutation_type="samples",
        n_resamples=np.inf,
    )
    assert signflip.p_value(x - y).p == pytest.approx(scipys.pvalue)


def test_the_interval_holds_the_shifts_the_test_does_not_reject():
    rng = np.random.default_rng(4)
    for level in (0.8, 0.95):
        for _ in range(6):
            d = rng.integers(-5, 6, size=(3, 2)) / 10
            low, high = signflip.interval(d, level)
            tail = (1 - level) / 2
            for shift in np.linspace(-1, 1, 161):
                if min(abs(shift - low), abs(shift - high)) < 1e-6:
                    continue  # an end itself: where the step falls
                above, below = _enumerated(d, shift)
                kept = above > tail and below > tail
                assert kept == (low <= shift <= high), (d, shift, low, high)
    # with too few pairs no shift can be rejected: the whole range of a success difference
    assert signflip.interval(np.array([[0.2], [0.3], [0.1]]), 0.95) == (-1.0, 1.0)


def test_off_the_grid_the_test_draws_its_patterns_and_reports_the_error():
    d = np.random.default_rng(5).normal(0.1, 0.3, size=(12, 3))
    drawn = signflip.p_value(d)
    assert not drawn.exact and 0 < drawn.error < 0.005
    normal = scipy.stats.ttest_1samp(d.ravel(), 0.0).pvalue  # the same question, roughly
    assert drawn.p == pytest.approx(normal, abs=0.02)
    exact = signflip.p_value(np.round(d, 1))  # on the 0.1 grid: exact at 36 pairs
    assert exact.exact and exact.error == 0.0


def test_equivalence_is_the_interval_inside_delta():
    d = np.tile([[0.0, 0.1, -0.1]], (8, 1))  # a small spread around 0
    for level in (0.9, 0.99):
        low, high = signflip.interval(d, level)
        p = signflip.equivalence_p(d, 0.2).p
        assert (p <= 1 - level) == (low > -0.2 and high < 0.2)
    assert signflip.equivalence_p(d, 0.2).p < 0.01
    assert signflip.equivalence_p(d, 0.01).p > 0.5


# ----------------------------------------------------------------- error over comparisons and looks


def test_holms_step_down_and_shaffers_divisor():
    assert step_down([[0.01], [0.04], [0.03]], 0.05) == [[0.03], [0.06], [0.06]]
    # two hypotheses per comparison, at most one of them true: divide by comparisons left
    assert step_down([[0.001, 0.5], [0.02, 0.03]], 0.05) == [[0.002, 0.5], [0.04, 0.06]]


def test_alpha_is_spent_over_the_looks_as_planned():
    counts = [5, 10, 15, 20]
    for spending in ("obrien-fleming", "pocock"):
        alphas = look_alphas(counts, 0.05, spending)
        assert sum(alphas) == pytest.approx(0.05) and all(a > 0 for a in alphas)
    obf = look_alphas(counts, 0.05)
    assert obf[0] < 1e-4 < obf[-1] and obf == sorted(obf)  # little early, most at the end
    assert spent(0.5, 0.05, "pocock") == pytest.approx(0.05 * np.log(1 + (np.e - 1) / 2))
    assert look_alphas([5], 0.05) == [pytest.approx(0.05)]


def _summaries(cells: dict[str, np.ndarray]) -> list[RunSummary]:
    return _cells_summaries(cells, TASKS)


def _cells_summaries(cells: dict[str, np.ndarray], tasks: list[str]) -> list[RunSummary]:
    """Finished runs with these (seeds, tasks) score matrices, one per algorithm."""
    return [
        RunSummary(
            run_id=f"{task}.{name}.h.s{seed}",
            suite="t",
            algorithm_label=name,
            algorithm_name="pvp",
            human_label="h",
            task=task,
            seed=seed,
            status="done",
            final_success=float(matrix[seed, t]),
        )
        for name, matrix in cells.items()
        for seed in range(len(matrix))
        for t, task in enumerate(tasks)
    ]


def test_the_report_decides_by_the_exact_p_and_holm():
    noisy = _matrix(0.5, 3)
    summaries = _summaries({"ref": REF, "better": BETTER, "equal": EQUAL, "noisy": noisy})
    comparisons = [Comparison(algorithm=a, vs="ref") for a in ("better", "equal", "noisy")]
    entries, correction = compare(summaries, Design(comparisons))
    assert correction["method"] == "holm" and correction["comparisons"] == 3
    verdicts = {e["algorithm"]: e for e in entries}
    order = np.argsort(TASKS)  # the report's matrices hold the tasks in sorted order
    raw = {}
    for name, x in (("better", BETTER), ("equal", EQUAL), ("noisy", noisy)):
        d = (x - REF)[:, order]
        raw[name] = signflip.p_value(d).p
        entry = verdicts[name]
        assert entry["p_value"] == raw[name] and entry["p_exact"]
        assert entry["diff"] == pytest.approx(d.mean())
        assert (entry["diff_low"], entry["diff_high"]) == signflip.interval(d, 1 - 0.05 / 3)
        assert entry["interval_level"] == pytest.approx(1 - 0.05 / 3)
    ranked = sorted(raw, key=raw.get)
    holm = np.maximum.accumulate([min(1, (3 - k) * raw[name]) for k, name in enumerate(ranked)])
    for name, adjusted in zip(ranked, holm, strict=True):
        assert verdicts[name]["p_adjusted"] == pytest.approx(adjusted)
    assert verdicts["better"]["verdict"] == "better"
    assert verdicts["equal"]["verdict"] == "unresolved" and verdicts["equal"]["p_value"] == 1.0
    assert verdicts["equal"]["seeds_needed"] is None  # no difference to plan for
    # the IQM difference and P(X > Y) stay, as descriptions at 95%
    assert verdicts["better"]["iqm_diff"] == pytest.approx(
        trim_mean(BETTER.ravel(), 0.25) - trim_mean(REF.ravel(), 0.25)
    )
    assert verdicts["better"]["prob_improvement"] > 0.9


def test_an_equivalent_verdict_where_the_interval_lies_inside_delta():
    close = np.clip(REF + np.tile([[0.0, 0.1, -0.1]], (8, 1)) * (np.arange(8) % 2)[:, None], 0, 1)
    summaries = _summaries({"ref": REF, "close": close, "better": BETTER})
    comparisons = [Comparison(algorithm=a, vs="ref") for a in ("close", "better")]
    entries, _ = compare(summaries, Design(comparisons, delta=0.1))
    verdicts = {e["algorithm"]: e for e in entries}
    entry = verdicts["close"]
    assert entry["verdict"] == "equivalent"
    assert entry["diff_low"] > -0.1 and entry["diff_high"] < 0.1
    assert entry["equivalence_p_adjusted"] <= 0.05
    assert verdicts["better"]["verdict"] == "better"
    # without a margin the same comparison is only unresolved: never "no difference"
    (alone,), _ = compare(summaries, Design([comparisons[0]]))
    assert alone["verdict"] == "unresolved"


def test_no_verdict_below_the_exact_tests_smallest_p():
    assert [fewest_pairs(level) for level in (0.05, 0.025, 0.05 / 7)] == [6, 7, 9]
    # three seeds on one task, every pair +0.1 to +0.3: a pattern chance gives 1 time in 4
    x, y = np.array([[0.6], [0.4], [0.7]]), np.array([[0.3], [0.3], [0.5]])
    summaries = _cells_summaries({"a": x, "b": y}, ["reach-v3"])
    (entry,), _ = compare(summaries, Design([Comparison(algorithm="a", vs="b")]))
    assert entry["verdict"] == "unresolved" and entry["p_value"] == 0.25
    assert "smallest p, 0.25, is above the level 0.05; it needs 6" in entry["why"]
    assert (entry["diff_low"], entry["diff_high"]) == (-1.0, 1.0)
    # the same differences on enough pairs decide
    many = [s.model_copy(update={"seed": s.seed + 3 * k}) for k in range(3) for s in summaries]
    (entry,), _ = compare(many, Design([Comparison(algorithm="a", vs="b")]))
    assert entry["verdict"] == "better" and entry["why"] is None


def test_a_group_side_is_its_best_member_with_the_pairs_intervals_combined():
    weak = np.clip(REF + 0.1, 0, 1)
    summaries = _summaries({"ref": REF, "weak": weak, "strong": BETTER})
    group = Comparison(algorithm=["weak", "strong"], vs="ref", name="best vs ref")
    (entry,), _ = compare(summaries, Design([group]))
    assert entry["algorithm_best"] == "strong" and entry["verdict"] == "better"
    order = np.argsort(TASKS)
    pairs = [(m - REF)[:, order] for m in (weak, BETTER)]
    assert entry["diff"] == pytest.approx(max(d.mean() for d in pairs))
    ends = [signflip.interval(d, 1 - 0.05 / 2) for d in pairs]  # 2 pairs: half the level each
    assert (entry["diff_low"], entry["diff_high"]) == (
        max(e[0] for e in ends),
        max(e[1] for e in ends),
    )
    assert entry["p_value"] == pytest.approx(2 * min(signflip.p_value(d).p for d in pairs))


# ----------------------------------------------------------------- seeds planned by power


def _committed_pairs(folder: str, algorithm: str, vs: str) -> np.ndarray:
    """The (seeds, tasks) paired differences of two labels of a committed baseline."""
    runs = [run.summary for run in load_runs(ROOT / "baselines" / folder)]
    scores = {(s.algorithm_label, s.task, s.seed): s.score for s in runs if s.status == "done"}
    tasks = sorted({s.task for s in runs})
    seeds = sorted({s.seed for s in runs})
    return np.array([[scores[algorithm, t, s] - scores[vs, t, s] for t in tasks] for s in seeds])


@pytest.mark.parametrize(
    "folder, algorithm, vs",
    [
        ("imitation-refits", "hg_dagger", "hg_dagger_full_refits"),
        ("paper-replication", "pvp_2to1", "pvp"),
        ("bench", "pvp_2to1", "pvp"),
    ],
)
def test_the_planned_seeds_decide_as_often_as_planned(folder, algorithm, vs):
    """Resampling the observed pairs (seeds drawn within each task) to the planned seeds, the
    exact test decides at least 75% of the time where 80% was planned."""
    pairs = _committed_pairs(folder, algorithm, vs)
    level = 0.05 / 2
    for delta in (None, 0.15):
        planned = seeds_for_power(pairs, level, 0.8, delta)
        rng = np.random.default_rng(0)
        shift = 0.0 if delta is None else delta - pairs.mean()
        decided = []
        for _ in range(200):
            draws = rng.integers(0, len(pairs), size=(planned, pairs.shape[1]))
            resampled = np.take_along_axis(pairs, draws, axis=0) + shift
            decided.append(signflip.p_value(np.round(resampled, 6)).p <= level)
        assert np.mean(decided) >= 0.75, (planned, np.mean(decided))


# ----------------------------------------------------------------- descriptions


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


def test_the_iqm_difference_is_the_bootstrap_written_out():
    for x in (BETTER, EQUAL, _matrix(0.5, 2)):
        stats = paired_difference([x], [REF], 0.95)
        diff, low, high = _independent(x, REF, 0.95)
        assert stats["diff"] == pytest.approx(diff)
        assert stats["diff_low"] == pytest.approx(low)
        assert stats["diff_high"] == pytest.approx(high)
        # the probability of improvement is rliable's
        expected = metrics.probability_of_improvement(x, REF)
        assert stats["prob_improvement"] == pytest.approx(expected)
        assert stats["prob_low"] <= stats["prob_improvement"] <= stats["prob_high"]
    # pairing: the same scores shuffled across seeds are no longer equal pair by pair
    shuffled = paired_difference([REF[::-1]], [REF])
    assert shuffled["diff"] == 0.0 and shuffled["diff_low"] < 0 < shuffled["diff_high"]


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
        success = 0.9 if run.algorithm_label == "bc" else 0.5
        _write(folder, run, success, "2026-12-16T12:00:00+0000")
    stale = load_suite(suite_file, ["algorithms.bc.demo_steps=20"])
    for run in plan(stale):
        if run.algorithm_label == "bc":
            _write(folder, run, 0.0, "2026-12-15T12:00:00+0000")
    return suite_file, folder


def _write(folder, spec: RunSpec, success: float, started: str) -> None:
    import yaml

    run = folder / spec.run_id
    run.mkdir(parents=True)
    (run / "spec.yaml").write_text(yaml.safe_dump(spec.as_record()))
    (run / "repro.json").write_text(json.dumps({"started": started}))
    summary = RunSummary.of_spec(spec, "done", final_success=success)
    (run / "summary.json").write_text(json.dumps(summary.to_file()))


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
    assert {"leaderboard", "per_task", "comparisons", "correction", "intervention_rate"} <= set(
        report
    )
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
        "interval_level": 0.975,
        "p_value": 0.0312,
        "p_exact": True,
        "p_error": 0.0,
        "p_adjusted": 0.0624,
        "look": 1,
        "iqm_diff": -0.1,
        "iqm_low": -0.3,
        "iqm_high": 0.1,
        "prob_improvement": 0.4,
        "prob_low": 0.2,
        "prob_high": 0.6,
        "verdict": "unresolved",
        "why": None,
        "seeds": 5,
        "seeds_needed": 40,
    }
    correction = {
        "method": "holm",
        "test": "exact task-stratified sign-flip test of the mean difference",
        "alpha": 0.05,
        "comparisons": 2,
        "looks": 1,
        "spending": "obrien-fleming",
        "look_alphas": [0.05],
        "delta": None,
        "power": 0.8,
    }
    report = {
        "title": "bench: 120 runs",
        "notes": [],
        "leaderboard": rows,
        "comparisons": [entry],
        "correction": correction,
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
    assert "mean diff [97.5%]" in text and "0.0312" in text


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


def test_the_family_wise_error_holds_over_comparisons_and_looks():
    """The null simulated through the project's decision function on the bench's shape (2
    comparisons, one of groups, 3 tasks one near the ceiling, rounds of 5 to 20 seeds, the 0.1
    grid, seed effects shared by the algorithms): false verdicts at most 5% of the time, plus
    two Monte-Carlo standard errors; docs/suites.md has the table (docs/verdict_rules.py)."""
    sys.path.insert(0, str(ROOT / "docs"))
    import verdict_rules

    sims = 2000
    for spending in ("obrien-fleming", "pocock"):
        rate, _ = verdict_rules.family_wise_error(sims, spending=spending)
        assert rate <= 0.05 + 2 * np.sqrt(0.05 * 0.95 / sims), (spending, rate)


def test_seeds_plans_a_suite_from_a_pilot():
    """`benchsuite seeds`: each comparison's seeds for 80% power against delta, from the
    committed bench's pairs, as seeds_for_power computes them."""
    done = run_cli("seeds", "suites/bench.yaml", "--pilot", "baselines/bench", "--json")
    assert done.returncode == 0, done.stderr
    planned = {row["name"]: row for row in json.loads(done.stdout)}
    row = planned["pvp_2to1 vs pvp"]
    pairs = _committed_pairs("bench", "pvp_2to1", "pvp")
    assert row["seeds_needed"] == seeds_for_power(pairs, 0.05 / 2, 0.8, 0.1)
    assert row["pilot_seeds"] == 5 and row["against"] == "delta 0.1"
    table = run_cli("seeds", "suites/bench.yaml", "--pilot", "baselines/bench")
    assert "pvp_2to1 vs pvp" in table.stdout and "need" in table.stdout
    refused = run_cli("seeds", "suites/smoke.yaml", "--pilot", "baselines/bench")
    assert refused.returncode == 2 and "decides nothing" in flat(refused.stderr)


def test_a_comparison_that_cannot_reach_its_margin_stops_as_futile_at_an_early_look():
    """As `run` decides after its first round of a 5-to-10 design: a spread that the design's
    10 seeds cannot resolve to +-0.02 stops the comparison; at the last look it is unresolved."""
    noisy = _matrix(0.4, 6, seeds=5)  # as good as ref, give or take: +0.03
    summaries = _summaries({"ref": REF[:5], "noisy": noisy})
    comparison = Comparison(algorithm="noisy", vs="ref")
    early = Design([comparison], delta=0.02, looks=[5, 10], taken=[5])
    (entry,), _ = compare(summaries, early)
    assert entry["verdict"] == "unresolved" and entry["futile"]
    assert entry["why"].startswith("futile")
    last = Design([comparison], delta=0.02, looks=[5], taken=[5])
    (entry,), _ = compare(summaries, last)
    assert entry["verdict"] == "unresolved" and not entry["futile"]
