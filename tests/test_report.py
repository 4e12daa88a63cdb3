"""The leaderboard, recomputed from the summary files with independent arithmetic."""

import json

import numpy as np
import pytest
from conftest import run_cli
from scipy.stats import trim_mean

TASKS = ["reach-v3", "drawer-close-v3", "door-open-v3"]
SEEDS = [0, 1, 2, 3]


@pytest.fixture
def results(tmp_path):
    """Two algorithms x 3 tasks x 4 seeds of made-up summaries, and one failed run."""
    rng = np.random.default_rng(7)
    folder = tmp_path / "suite"
    table = {}
    for algorithm, level in (("pvp", 0.3), ("bc", 0.6)):
        for task in TASKS:
            for seed in SEEDS:
                success = float(np.clip(level + rng.normal(0, 0.25), 0, 1).round(1))
                summary = {
                    "run_id": f"{task}.{algorithm}.careful.s{seed}",
                    "suite": "suite",
                    "algorithm": algorithm,
                    "algo": algorithm,
                    "task": task,
                    "human": "careful",
                    "seed": seed,
                    "status": "done",
                    "final_success": success,
                    "final_return": 1000 * success,
                    "human_steps": int(rng.integers(100, 900)),
                    "intervention_rate": float(rng.uniform()),
                    "violations_discounted": float(rng.uniform(0, 3)),
                    "bound_holds": bool(rng.uniform() < 0.7),
                    "wall_s": 10.0,
                }
                table[(algorithm, task, seed)] = summary
                (folder / summary["run_id"]).mkdir(parents=True)
                (folder / summary["run_id"] / "summary.json").write_text(json.dumps(summary))
    failed = {**summary, "run_id": "broken", "algorithm": "pvp", "status": "failed", "seed": 9}
    (folder / "broken").mkdir()
    (folder / "broken" / "summary.json").write_text(json.dumps(failed))
    return folder, table


def _matrix(table, algorithm):
    return np.array([[table[(algorithm, t, s)]["final_success"] for t in TASKS] for s in SEEDS])


def test_the_leaderboard_matches_the_files(results):
    folder, table = results
    out = run_cli("report", str(folder), "--format", "json", "--vs", "pvp")
    assert out.returncode == 0, out.stderr
    rows = {row["algorithm"]: row for row in json.loads(out.stdout)}
    for algorithm in ("pvp", "bc"):
        runs = [v for k, v in table.items() if k[0] == algorithm]
        row = rows[algorithm]
        iqm = trim_mean(_matrix(table, algorithm).ravel(), 0.25)
        assert row["iqm_success"] == pytest.approx(iqm)
        assert row["ci_low"] <= row["iqm_success"] <= row["ci_high"]
        assert row["mean_return"] == pytest.approx(np.mean([r["final_return"] for r in runs]))
        assert row["human_steps"] == pytest.approx(np.mean([r["human_steps"] for r in runs]))
        assert row["bound_held"] == pytest.approx(np.mean([r["bound_holds"] for r in runs]))
        assert row["runs"] == 12
    assert rows["pvp"]["failed"] == 1 and rows["bc"]["failed"] == 0
    assert list(rows) == sorted(rows, key=lambda a: -rows[a]["iqm_success"])  # ranked
    # probability of improvement of bc over pvp: per task, the share of (bc, pvp) run pairs
    # in which bc scores higher (ties count half), averaged over tasks
    bc, pvp = _matrix(table, "bc"), _matrix(table, "pvp")
    per_task = [
        np.mean([(x > y) + 0.5 * (x == y) for x in bc[:, t] for y in pvp[:, t]])
        for t in range(len(TASKS))
    ]
    assert rows["bc"]["P(> pvp)"] == pytest.approx(np.mean(per_task))
    assert (folder / "report.md").read_text().startswith("# suite: 25 runs")


def test_bad_report_input(tmp_path, results):
    folder, _ = results
    for args in (["report", str(tmp_path / "nowhere")], ["report", str(folder), "--vs", "dagger"]):
        out = run_cli(*args)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr


def test_a_result_entirely_below_its_baseline_is_flagged(tmp_path, results):
    folder, _ = results
    worse = tmp_path / "worse"
    for summary_file in folder.glob("*/summary.json"):
        summary = json.loads(summary_file.read_text())
        if summary["algorithm"] == "bc":
            summary["final_success"] = 0.0
        (worse / summary_file.parent.name).mkdir(parents=True)
        (worse / summary_file.parent.name / "summary.json").write_text(json.dumps(summary))
    out = run_cli("report", str(worse), "--format", "json", "--baseline", str(folder))
    assert out.returncode == 0, out.stderr
    rows = {row["algorithm"]: row for row in json.loads(out.stdout)}
    assert rows["bc"]["below_baseline"] is True
    assert rows["pvp"]["below_baseline"] is False
    table = run_cli("report", str(worse), "--baseline", str(folder))
    assert (
        "below the baseline" in table.stdout and "bc" in table.stdout.split("below the baseline")[1]
    )


def test_the_ranking_by_human_ranks_each_humans_algorithms():
    from benchsuite.report.leaderboard import ranking_by_human

    def row(algorithm, human, iqm, violations):
        return {
            "algorithm": algorithm,
            "human": human,
            "iqm_success": iqm,
            "violations_discounted": violations,
        }

    rows = [
        row("pvp", "eps0.2", 0.4, 3.0),
        row("bc", "eps0.2", 0.9, 5.0),
        row("pvp", "eps0", 0.8, 0.5),
        row("bc", "eps0", 0.8, 0.0),
        row("pvp", "eps0.1", None, None),
    ]
    header, lines = ranking_by_human(rows)
    assert header == ["human", "bc", "pvp"]
    assert lines == [
        ["eps0", "0.80 (#1), S 0.00", "0.80 (#1), S 0.50"],  # a tie shares the rank
        ["eps0.1", "-", "-"],
        ["eps0.2", "0.90 (#1), S 5.00", "0.40 (#2), S 3.00"],
    ]
    assert ranking_by_human([row("pvp", "one", 0.5, 1.0)]) is None


def test_humans_that_differ_in_noise_get_the_success_and_violations_plot(tmp_path):
    import yaml

    from benchsuite.report.plots import write_plots

    summaries = []
    for algorithm in ("pvp", "bc"):
        for epsilon in (0.0, 0.2):
            for kappa in (0.0, 0.4):
                for seed in (0, 1):
                    run_id = f"reach-v3.{algorithm}.e{epsilon}k{kappa}.s{seed}"
                    folder = tmp_path / run_id
                    folder.mkdir()
                    human = {"model": "simulated", "epsilon": epsilon, "kappa": kappa}
                    spec = {"algorithm": {"algo": algorithm}, "human": human}
                    (folder / "spec.yaml").write_text(yaml.safe_dump(spec))
                    (folder / "curve.csv").write_text(
                        "env_steps,success,return,human_steps\n0,0.0,1.0,0\n10,1.0,2.0,5\n"
                    )
                    summaries.append(
                        {
                            "run_id": run_id,
                            "status": "done",
                            "task": "reach-v3",
                            "algorithm": algorithm,
                            "human": f"e{epsilon}k{kappa}",
                            "final_success": 1.0 - epsilon,
                            "violations_discounted": kappa + seed,
                            "bound": 10.0,
                        }
                    )
    written = {path.name for path in write_plots(tmp_path, summaries)}
    assert "human_noise.png" in written
    assert (tmp_path / "human_noise.png").stat().st_size > 10_000
    # A grid still running (bc has no run with kappa 0.4 yet) is plotted as far as it goes.
    partial = [s for s in summaries if not (s["algorithm"] == "bc" and "k0.4" in s["human"])]
    assert "human_noise.png" in {path.name for path in write_plots(tmp_path, partial)}


def test_cost_columns_appear_only_where_a_run_has_a_safety_cost(results):
    folder, table = results
    plain = json.loads(run_cli("report", str(folder), "--format", "json").stdout)
    assert all("train_cost" not in row and "eval_cost" not in row for row in plain)
    for (_, _, seed), summary in table.items():
        summary.update(train_cost=100.0 * seed, eval_cost=float(seed))
        (folder / summary["run_id"] / "summary.json").write_text(json.dumps(summary))
    rows = {
        row["algorithm"]: row
        for row in json.loads(run_cli("report", str(folder), "--format", "json").stdout)
    }
    assert rows["bc"]["train_cost"] == pytest.approx(np.mean([100.0 * s for s in SEEDS]))
    assert rows["pvp"]["eval_cost"] == pytest.approx(np.mean(SEEDS))
    assert run_cli("report", str(folder)).returncode == 0  # the table, and report.md
    header = (folder / "report.md").read_text().splitlines()[2]
    assert "| cost (train) | cost (eval) |" in header
