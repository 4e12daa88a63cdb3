"""The leaderboard, recomputed from the summary files with independent arithmetic."""

import json

import numpy as np
import pytest
import yaml
from conftest import run_cli
from scipy.stats import trim_mean

from benchsuite.budget import Budget
from benchsuite.records import RunSpec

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
                    **done_summary(algorithm, task, seed, success),
                    "human_steps": int(rng.integers(100, 900)),
                    "intervention_rate": float(rng.uniform()),
                    "violations_discounted": float(rng.uniform(0, 3)),
                    "bound_holds": bool(rng.uniform() < 0.7),
                }
                table[(algorithm, task, seed)] = summary
                write_run(folder, summary, {"algo": algorithm})
    failed = {
        **summary,
        "run_id": "broken",
        "algorithm_label": "pvp",
        "status": "failed",
        "seed": 9,
    }
    write_run(folder, failed, {"algo": "pvp"})
    return folder, table


def done_summary(algorithm: str, task: str, seed: int, success: float) -> dict:
    """A finished run's summary.json of made-up figures, with the human `careful`."""
    return {
        "run_id": f"{task}.{algorithm}.careful.s{seed}",
        "suite": "suite",
        "algorithm_label": algorithm,
        "algorithm_name": algorithm,
        "task": task,
        "human_label": "careful",
        "seed": seed,
        "status": "done",
        "final_success": success,
        "final_return": 1000 * success,
        "wall_s": 10.0,
    }


def write_run(folder, summary: dict, algorithm: dict, started: str = "2026-12-16T10:00:00+0000"):
    """A run's summary.json, spec.yaml (with the given algorithm config) and repro.json."""
    run = folder / summary["run_id"]
    run.mkdir(parents=True, exist_ok=True)
    (run / "summary.json").write_text(json.dumps(summary))
    spec = RunSpec(
        summary["suite"],
        summary["task"],
        summary["algorithm_label"],
        algorithm,
        summary["human_label"],
        {"model": "simulated", "epsilon": 0.0, "kappa": 0.0},
        summary["seed"],
        Budget(env_steps=100, eval_every=50),
        version="0.1.0",
    )
    (run / "spec.yaml").write_text(yaml.safe_dump(spec.as_record()))
    (run / "repro.json").write_text(json.dumps({"started": started}))


def report_json(*args: str) -> dict:
    out = run_cli("report", *args, "--format", "json", "--no-plots")
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _matrix(table, algorithm):
    return np.array([[table[(algorithm, t, s)]["final_success"] for t in TASKS] for s in SEEDS])


def test_the_leaderboard_matches_the_files(results):
    folder, table = results
    report = report_json(str(folder), "--vs", "pvp")
    rows = {row["algorithm"]: row for row in report["leaderboard"]}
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
    (comparison,) = report["comparisons"]
    assert (comparison["algorithm"], comparison["vs"]) == ("bc", "pvp")
    assert comparison["prob_improvement"] == pytest.approx(np.mean(per_task))
    assert comparison["iqm_diff"] == pytest.approx(
        trim_mean(bc.ravel(), 0.25) - trim_mean(pvp.ravel(), 0.25)
    )
    assert comparison["diff"] == pytest.approx((bc - pvp).mean())  # the decision statistic
    assert (folder / "report" / "report.md").read_text().startswith("# suite: 25 runs")
    assert json.loads((folder / "report" / "report.json").read_text()) == report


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
        if summary["algorithm_label"] == "bc":
            summary["final_success"] = 0.0
        write_run(worse, summary, {"algo": summary["algorithm_label"]})
    report = report_json(str(worse), "--baseline", str(folder))
    rows = {row["algorithm"]: row for row in report["leaderboard"]}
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
    for algorithm in ("pvp", "bc"):
        for epsilon in (0.0, 0.2):
            for kappa in (0.0, 0.4):
                for seed in (0, 1):
                    run_id = f"reach-v3.{algorithm}.e{epsilon}k{kappa}.s{seed}"
                    folder = tmp_path / run_id
                    folder.mkdir()
                    human = {"model": "simulated", "epsilon": epsilon, "kappa": kappa}
                    budget = Budget(env_steps=10, eval_every=10)
                    label = f"e{epsilon}k{kappa}"
                    spec = RunSpec(
                        "noise",
                        "reach-v3",
                        algorithm,
                        {"algo": algorithm},
                        label,
                        human,
                        seed,
                        budget,
                    )
                    (folder / "spec.yaml").write_text(yaml.safe_dump(spec.as_record()))
                    (folder / "curve.csv").write_text(
                        "env_steps,success,return,human_steps\n0,0.0,1.0,0\n10,1.0,2.0,5\n"
                    )
                    summary = {
                        "run_id": run_id,
                        "suite": "noise",
                        "status": "done",
                        "task": "reach-v3",
                        "algorithm_label": algorithm,
                        "algorithm_name": algorithm,
                        "human_label": f"e{epsilon}k{kappa}",
                        "seed": seed,
                        "final_success": 1.0 - epsilon,
                        "violations_discounted": kappa + seed,
                        "bound": 10.0,
                    }
                    (folder / "summary.json").write_text(json.dumps(summary))
    assert run_cli("report", str(tmp_path), "--out", str(tmp_path / "out")).returncode == 0
    assert (tmp_path / "out" / "human_noise.png").stat().st_size > 10_000
    # A grid still running (bc has no run with kappa 0.4 yet) is plotted as far as it goes.
    for folder in tmp_path.glob("reach-v3.bc.*k0.4.*"):
        (folder / "summary.json").unlink()
    assert run_cli("report", str(tmp_path), "--out", str(tmp_path / "partial")).returncode == 0
    assert (tmp_path / "partial" / "human_noise.png").is_file()


def test_cost_columns_appear_only_where_a_run_has_a_safety_cost(results):
    folder, table = results
    plain = report_json(str(folder))["leaderboard"]
    assert all("train_cost" not in row and "eval_cost" not in row for row in plain)
    for (_, _, seed), summary in table.items():
        summary.update(train_cost=100.0 * seed, eval_cost=float(seed))
        (folder / summary["run_id"] / "summary.json").write_text(json.dumps(summary))
    rows = {row["algorithm"]: row for row in report_json(str(folder))["leaderboard"]}
    assert rows["bc"]["train_cost"] == pytest.approx(np.mean([100.0 * s for s in SEEDS]))
    assert rows["pvp"]["eval_cost"] == pytest.approx(np.mean(SEEDS))
    assert run_cli("report", str(folder), "--no-plots").returncode == 0  # the table, report.md
    lines = (folder / "report" / "report.md").read_text().splitlines()
    header = next(line for line in lines if line.startswith("| algorithm"))
    assert "| cost (train) | cost (eval) |" in header


def test_a_reference_folder_sits_beside_the_runs_with_an_exact_unpaired_test(tmp_path):
    import itertools
    from pathlib import Path

    from benchsuite.report.make import make_report

    reference = tmp_path / "reference"
    reference.mkdir()
    (reference / "README.md").write_text("# Another code\n\nWhere it ran.\n")
    finals = {0: 1.0, 1: 0.8, 2: 0.9}
    for seed, final in finals.items():
        (reference / f"seed{seed}.csv").write_text(
            "env_steps,success,intervention_rate,train_success\n"
            f"5000,0.2,0.4,\n10000,0.5,0.1,\n15000,0.6,0.05,\n20000,0.7,0.03,\n"
            f"25000,{final},0.02,0.9\n"
        )
    results = Path(__file__).resolve().parents[1] / "baselines" / "metadrive"
    written = make_report(results, vs=["pvp"], out=tmp_path / "out", plots=False,
                          references=[(None, reference)])  # fmt: skip
    (comparison,) = written.report["references"]
    assert comparison["name"] == "Another code" and comparison["env_steps"][0] == 5000
    assert comparison["reference"]["success_at"] == pytest.approx([0.2, 0.5, 0.6, 0.7, 0.9])
    theirs = list(finals.values())
    for row in comparison["rows"]:
        ours = row["final"]
        pooled, observed = ours + theirs, np.mean(ours) - np.mean(theirs)
        splits = [
            np.mean([pooled[i] for i in chosen])
            - np.mean([pooled[i] for i in range(len(pooled)) if i not in chosen])
            for chosen in itertools.combinations(range(len(pooled)), len(ours))
        ]
        as_extreme = np.mean([abs(d) >= abs(observed) - 1e-12 for d in splits])
        assert row["p_value"] == pytest.approx(as_extreme)
    assert "## Reference: Another code" in written.markdown
    assert "| code | seeds | success at 5,000 |" in written.markdown


def test_a_labelled_reference_stands_beside_that_algorithm_only(tmp_path):
    from pathlib import Path

    from benchsuite.report.make import make_report

    folders = {}
    for name, final in (("pvp's authors", 1.0), ("pvp_2to1's authors", 0.5)):
        folder = folders[name] = tmp_path / name.split("'")[0]
        folder.mkdir()
        (folder / "README.md").write_text(f"# {name}\n")
        for seed in (0, 1):
            (folder / f"seed{seed}.csv").write_text(f"env_steps,success\n25000,{final}\n")
    results = Path(__file__).resolve().parents[1] / "baselines" / "metadrive"
    references = [("pvp", folders["pvp's authors"]), ("pvp_2to1", folders["pvp_2to1's authors"])]
    written = make_report(results, out=tmp_path / "out", plots=False, references=references)
    comparisons = written.report["references"]
    assert [[row["name"] for row in c["rows"]] for c in comparisons] == [
        ["pvp / imperfect"],
        ["pvp_2to1 / imperfect"],
    ]
    section = written.markdown.split("## Reference: pvp's authors, pvp_2to1's authors")[1]
    table = section.split("in its interval:")[0]
    rows = [line.split(" | ")[0] for line in table.splitlines() if line.startswith("| ")]
    assert rows == ["| code", "| pvp's authors", "| pvp / imperfect", "| pvp_2to1's authors",
                    "| pvp_2to1 / imperfect"]  # fmt: skip
    theirs = folders["pvp's authors"]
    missing = run_cli("report", str(results), "--no-plots", "--out", str(tmp_path / "x"),
                      "--reference", f"bc={theirs}")  # fmt: skip
    assert missing.returncode == 2 and "no runs of algorithm 'bc'" in missing.stderr
    pattern = make_report(
        results, out=tmp_path / "all", plots=False, references=[("pvp*", theirs)]
    ).report["references"]
    assert [row["name"] for row in pattern[0]["rows"]] == [
        "pvp / imperfect",
        "pvp_2to1 / imperfect",
    ]


def _metadrive_copy_and_reference(tmp_path, finals: list[float]):
    """A writable copy of baselines/metadrive and a reference folder of one final per seed."""
    import shutil
    from pathlib import Path

    results = tmp_path / "metadrive"
    shutil.copytree(Path(__file__).resolve().parents[1] / "baselines" / "metadrive", results)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "README.md").write_text("# Their PVP\n")
    for seed, final in enumerate(finals):
        (theirs / f"seed{seed}.csv").write_text(f"env_steps,success\n25000,{final}\n")
    return results, theirs


def test_reference_episodes_add_each_labels_kept_evaluation_beside_the_reference(tmp_path):
    results, theirs = _metadrive_copy_and_reference(tmp_path, [0.7, 0.8, 0.9])
    # pvp's seeds keep 20 goals; the first 12 count, 3, 6 and 9 of them successes
    for seed, run in enumerate(sorted(results.glob("*.pvp.imperfect.*"))):
        successes = [index < 3 * (seed + 1) for index in range(12)] + [True] * 8
        record = {"goals": "fixed", "episodes": 20, "seconds": 1.0,
                  "per_episode": [{"success": s} for s in successes]}  # fmt: skip
        (run / "evaluate-20.json").write_text(json.dumps(record))
    args = ("report", str(results), "--no-plots", "--reference", f"pvp={theirs}")
    done = run_cli(*args, "--reference-episodes", "12", "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    curve, kept = report["references"][0]["rows"]
    assert kept["name"] == "pvp / imperfect, first 12 goals"
    assert kept["final"] == pytest.approx([0.25, 0.5, 0.75]) and kept["seeds"] == [0, 1, 2]
    assert kept["success_at"] == [None] and kept["train_success"] is None
    assert kept["p_value"] == pytest.approx(0.2)  # 4 of the 20 splits lie as far apart
    assert kept["within"] is False and curve["name"] == "pvp / imperfect"
    assert '"first 12 goals" is the runs above it' in (tmp_path / "out" / "report.md").read_text()
    # more goals than any run kept: a clear error naming the run and how to keep one
    longer = run_cli(*args, "--reference-episodes", "30", "--out", str(tmp_path / "x"))
    assert longer.returncode == 2 and "no kept evaluation of 30 fixed goals" in longer.stderr
    assert "Traceback" not in longer.stderr
    alone = run_cli("report", str(results), "--reference-episodes", "12")
    assert alone.returncode == 2 and "give one too" in alone.stderr


def test_a_reference_gets_a_row_per_task_where_the_runs_span_several(tmp_path):
    import shutil

    from benchsuite.report.make import make_report

    results, theirs = _metadrive_copy_and_reference(tmp_path, [0.8])
    for run in results.glob("*.pvp.imperfect.*"):  # pvp's runs again, as if on another task
        copy = results / run.name.replace("metadrive-safe-v0", "metadrive-safe-lidar-v0")
        shutil.copytree(run, copy)
        for name in ("summary.json", "spec.yaml"):
            path = copy / name
            path.write_text(
                path.read_text().replace("metadrive-safe-v0", "metadrive-safe-lidar-v0")
            )
    (comparison,) = make_report(
        results, out=tmp_path / "out", plots=False, references=[("pvp", theirs)]
    ).report["references"]
    names = [row["name"] for row in comparison["rows"]]
    assert names == [
        "pvp / imperfect on metadrive-safe-lidar-v0",
        "pvp / imperfect on metadrive-safe-v0",
    ]


def test_the_run_time_is_split_by_part_per_algorithm_and_over_all(results):
    folder, table = results
    plain = report_json(str(folder))
    assert plain["time_split"] == []  # no run has time_s: no split, and no section
    for (algorithm, _, seed), summary in table.items():
        # pvp: 6 s of updates and 4 of evaluation a run; bc: 1 and 1; one bc seed untimed
        parts = (
            {"updates": 6.0, "evaluation": 4.0}
            if algorithm == "pvp"
            else {"updates": 1.0, "evaluation": 1.0}
        )
        if algorithm == "bc" and seed == 0:
            continue
        summary["time_s"] = parts
        (folder / summary["run_id"] / "summary.json").write_text(json.dumps(summary))
    split = {entry["algorithm"]: entry for entry in report_json(str(folder))["time_split"]}
    pvp_runs, bc_runs = len(TASKS) * len(SEEDS), len(TASKS) * (len(SEEDS) - 1)
    assert (split["pvp"]["runs"], split["bc"]["runs"]) == (
        pvp_runs,
        bc_runs,
    )  # the failed run too is out
    assert split["pvp"]["seconds"] == pytest.approx(10.0 * pvp_runs)
    assert split["pvp"]["parts"] == pytest.approx({"updates": 0.6, "evaluation": 0.4})
    total = 10.0 * pvp_runs + 2.0 * bc_runs
    assert split["bc"]["share_of_all"] == pytest.approx(2.0 * bc_runs / total)
    assert run_cli("report", str(folder), "--no-plots").returncode == 0
    text = (folder / "report" / "report.md").read_text()
    updates = (6.0 * pvp_runs + 1.0 * bc_runs) / total
    assert "## Where the run time went" in text
    assert f"| all | {pvp_runs + bc_runs} | {total:,.0f} | 1.00 | {updates:.2f} |" in text


def test_each_seeds_success_shows_the_decimals_its_evaluation_has():
    from benchsuite.report.document import seed_values

    assert seed_values([0.3, 0.7000000000000001, 1.0]) == "0.3, 0.7, 1.0"  # 10 episodes
    assert seed_values([0.32, 0.3, 0.4]) == "0.32, 0.30, 0.40"  # 50: 0.32 is not 0.3


def test_a_label_without_a_seed_on_every_task_gets_no_iqm_and_the_report_still_draws(tmp_path):
    """The IQM and rliable's figures read (seeds, tasks) matrices over the seeds every task
    has: a label whose tasks share no seed has none, so it gets no IQM (its per-task rows
    stay), and the other labels' figures are drawn."""
    folder = tmp_path / "suite"
    runs = [("pvp", TASKS[0], 0), ("pvp", TASKS[1], 1)]
    runs += [("bc", task, seed) for task in TASKS[:2] for seed in (0, 1)]
    for algorithm, task, seed in runs:
        write_run(folder, done_summary(algorithm, task, seed, 0.5), {"algo": algorithm})
    out = run_cli("report", str(folder), "--format", "json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    rows = {row["algorithm"]: row for row in report["leaderboard"]}
    assert rows["pvp"]["iqm_success"] is None and rows["pvp"]["runs"] == 2
    assert rows["bc"]["iqm_success"] == pytest.approx(0.5)
    assert {(e["algorithm"], e["task"]) for e in report["per_task"]} >= {
        ("pvp", TASKS[0]),
        ("pvp", TASKS[1]),
    }
    assert (folder / "report" / "aggregates.png").stat().st_size > 10_000
