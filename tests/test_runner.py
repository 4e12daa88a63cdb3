"""The runner: planning and run ids, local execution on worker processes, result files,
failures isolated, resume after a kill, two commands on one results folder."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from conftest import run_cli

from benchsuite.config import load_suite
from benchsuite.plan import plan
from benchsuite.records import RunSummary, read_summary, write_summary

TINY = [
    "--set",
    "budget.env_steps=300",
    "--set",
    "budget.eval_every=150",
    "--set",
    "budget.eval_episodes=2",
]
SUMMARY_KEYS = {
    "run_id",
    "suite",
    "algorithm_label",
    "algorithm_name",
    "task",
    "human_label",
    "seed",
    "status",
    "env_steps",
    "final_success",
    "best_success",
    "final_return",
    "human_steps",
    "takeovers",
    "intervention_rate",
    "epsilon_hat",
    "kappa_hat",
    "kappa_joint_hat",
    "violations_discounted",
    "bound",
    "bound_holds",
    "wall_s",
    "time_s",
    "env_steps_per_s",
    "dataset_human_steps",
    "total_human_steps",
    "epsilon_hat_discounted",
    "kappa_joint_hat_discounted",
    "intervention_rate_discounted",
    "bound_discounted",
    "bound_discounted_holds",
    "intervention_rate_by_fifth",
}


def _suite(tmp_path: Path, algorithms: str, name: str = "t") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        textwrap.dedent(f"""\
        name: {name}
        seeds: 2
        budget: {{env_steps: 300, eval_every: 150, eval_episodes: 2}}
        tasks: [reach-v3]
        humans:
          careful: {{model: simulated}}
          tired: {{model: simulated, epsilon: 0.1, kappa: 0.2}}
        algorithms:
        """)
        + textwrap.indent(textwrap.dedent(algorithms), "  ")
    )
    return path


def test_plan_ids_are_stable_across_processes_and_hash_only_what_matters(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nexpert: {algo: expert}\n")
    ids = [run.run_id for run in plan(load_suite(path))]
    # pvp: 2 humans x 2 seeds; the expert uses no human: once per seed
    assert len(ids) == 4 + 2 and len(set(ids)) == 6
    code = "from benchsuite.config import load_suite; from benchsuite.plan import plan;"
    code += f"print([r.run_id for r in plan(load_suite({str(path)!r}))])"
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert other.stdout.strip() == str(ids)
    renamed = [r.digest for r in plan(load_suite(path))]
    relabelled = _suite(tmp_path, "mine: {algo: pvp}\nexpert: {algo: expert}\n", name="u")
    assert [r.digest for r in plan(load_suite(relabelled))][:4] == renamed[:4]
    longer = [r.digest for r in plan(load_suite(path, ["budget.env_steps=301"]))]
    assert not set(longer) & set(renamed)


def test_end_on_success_unset_is_on_for_human_learners_and_off_for_td3(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nbc: {algo: bc}\ntd3: {algo: td3}\n")
    runs = plan(load_suite(path))
    decided = {run.algorithm_label: run.budget.end_on_success for run in runs}
    assert decided == {"pvp": True, "bc": True, "td3": False}
    # a suite's own word wins, for every algorithm
    for value in (True, False):
        runs = plan(load_suite(path, [f"budget.end_on_success={str(value).lower()}"]))
        assert {run.budget.end_on_success for run in runs} == {value}
    # the decided default hashes as the same word written out: the same run ids
    explicit = plan(load_suite(path, ["budget.end_on_success=true"]))
    assert [r.run_id for r in plan(load_suite(path)) if r.algorithm_label == "pvp"] == [
        r.run_id for r in explicit if r.algorithm_label == "pvp"
    ]


def _run_dirs(folder: Path) -> list[Path]:
    """A suite's run folders (beside them: executions.jsonl, report/)."""
    return sorted(p for p in folder.iterdir() if p.is_dir() and p.name != "report")


def _command(path: Path, results: Path, *extra: str) -> list[str]:
    """`benchsuite run` on one worker, as a command line for subprocess."""
    return [
        sys.executable,
        "-m",
        "benchsuite.cli",
        "run",
        str(path),
        "--results",
        str(results),
        "--workers",
        "1",
        *extra,
    ]


def _run(path: Path, results: Path, *extra: str) -> subprocess.CompletedProcess:
    return run_cli("run", str(path), "--results", str(results), "--workers", "2", *extra)


def test_a_suite_runs_on_two_workers_writes_its_files_and_resumes(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nexpert: {algo: expert}\n")
    results = tmp_path / "results"
    first = _run(path, results)
    assert first.returncode == 0, first.stdout + first.stderr
    (execution,) = [json.loads(line) for line in (results / "t" / "executions.jsonl").open()]
    assert execution["runs"] == 6 and execution["workers"] == 2
    assert 0 < execution["parallel_efficiency"] <= 1.0
    assert f"parallel efficiency {execution['parallel_efficiency']:.2f}" in first.stdout
    runs = _run_dirs(results / "t")
    assert len(runs) == 6
    for run in runs:
        assert {p.name for p in run.iterdir()} >= {
            "spec.yaml",
            "summary.json",
            "curve.csv",
            "repro.json",
            "model.pt",
        }
        summary = json.loads((run / "summary.json").read_text())
        assert set(summary) >= SUMMARY_KEYS and summary["status"] == "done"
        copy = tmp_path / "copy" / run.name  # read -> RunSummary -> write: the same bytes
        write_summary(copy, read_summary(run))
        assert (copy / "summary.json").read_bytes() == (run / "summary.json").read_bytes()
        assert summary["env_steps"] == 300
        time_s = summary["time_s"]  # the wall time by part, every part measured
        assert list(time_s) == ["updates", "env", "human", "evaluation", "other"]
        assert sum(time_s.values()) == pytest.approx(summary["wall_s"])
        assert min(time_s.values()) >= 0 and time_s["env"] > 0 and time_s["evaluation"] > 0
        curve = (run / "curve.csv").read_text().splitlines()
        assert curve[0].startswith("env_steps,success,return,human_steps,intervention_rate")
        assert len(curve) == 1 + 3  # points at 0, 150, 300
        if summary["algorithm_name"] == "expert":
            assert summary["human_label"] is None and summary["human_steps"] is None
            assert summary["final_success"] == 1.0
            assert time_s["updates"] == 0 and time_s["human"] == 0
        else:  # one meaning per field; the discounted bound never fails
            assert summary["total_human_steps"] == summary["human_steps"] > 0
            assert summary["bound_discounted_holds"] is not False
            assert len(summary["intervention_rate_by_fifth"]) == 5
            assert time_s["updates"] > 0 and time_s["human"] > 0
        repro = json.loads((run / "repro.json").read_text())
        assert repro["packages"]["torch"] and repro["command"]
        assert repro["device"] == "cpu" and repro["gpu"] is None  # the default
    stamps = {run.name: (run / "summary.json").stat().st_mtime_ns for run in runs}
    again = _run(path, results)
    assert again.returncode == 0 and "6 already finished, 0 to run" in " ".join(
        again.stdout.split()
    )
    assert stamps == {run.name: (run / "summary.json").stat().st_mtime_ns for run in runs}
    dry = run_cli("run", str(path), "--results", str(results), "--dry-run", "--force")
    assert dry.returncode == 0 and "6 to run" in dry.stdout
    report = run_cli("report", str(results / "t"))
    assert report.returncode == 0, report.stderr
    for plot in ("success_curve", "return_curve", "success_vs_human_steps"):
        assert (results / "t" / "report" / f"{plot}.png").stat().st_size > 10_000
    assert "success_curve.png" in (results / "t" / "report" / "report.md").read_text()
    report_json = json.loads((results / "t" / "report" / "report.json").read_text())
    assert report_json["executions"] == [execution]  # the second command trained nothing


def test_a_final_evaluation_of_its_own_size_is_kept_as_what_evaluate_plays(tmp_path):
    """A run whose final evaluation plays `final_eval_episodes` goals keeps them per goal as
    RUN/evaluate-N.json: the record `benchsuite evaluate RUN --episodes N --json` writes from
    the saved policy, but for the seconds. A run without the field keeps none."""
    path = _suite(tmp_path, "pvp: {algo: pvp}\n")
    one = ["--set", "seeds=1", "--set", "humans={careful: {model: simulated}}"]
    one += ["--set", "budget.horizon=50"]
    done = _run(path, tmp_path / "kept", *one, "--set", "budget.final_eval_episodes=3")
    assert done.returncode == 0, done.stdout + done.stderr
    (run,) = _run_dirs(tmp_path / "kept" / "t")
    assert [p.name for p in run.glob("evaluate-*.json")] == ["evaluate-3.json"]
    kept = json.loads((run / "evaluate-3.json").read_text())
    again = run_cli("evaluate", str(run), "--episodes", "3", "--json")
    assert again.returncode == 0, again.stderr
    assert kept["seconds"] > 0
    assert {**kept, "seconds": None} == {**json.loads(again.stdout), "seconds": None}
    assert kept["run_final_success"] == read_summary(run).final_success == kept["success"]
    plain = _run(path, tmp_path / "plain", *one)
    assert plain.returncode == 0 and not list((tmp_path / "plain").rglob("evaluate-*.json"))


def test_a_failing_run_is_saved_as_failed_and_the_others_complete(tmp_path):
    # an absurd learning rate makes PVP's losses non-finite: the session stops the run
    path = _suite(tmp_path, "boom: {algo: pvp, learning_rate: 1.0e+30}\nexpert: {algo: expert}\n")
    results = tmp_path / "results"
    outcome = _run(path, results)
    assert outcome.returncode == 1
    summaries = [json.loads(p.read_text()) for p in (results / "t").glob("*/summary.json")]
    status = {s["run_id"]: s["status"] for s in summaries}
    assert len(summaries) == 6
    assert sorted(status.values()) == ["done", "done"] + ["failed"] * 4
    failed = [s for s in summaries if s["status"] == "failed"]
    assert all("TrainingDiverged" in s["error"] for s in failed)
    assert "Traceback" not in outcome.stdout
    retry = _run(path, results, "--retry-failed", "--dry-run")
    assert "4 to run" in " ".join(retry.stdout.split())


@pytest.mark.slow
def test_killing_the_command_loses_no_finished_run(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nexpert: {algo: expert}\n")
    results = tmp_path / "results"
    command = _command(
        path, results, "--set", "budget.env_steps=1500", "--set", "budget.eval_every=500"
    )
    process = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    deadline = time.time() + 240
    while time.time() < deadline and not list((results / "t").glob("*/summary.json")):
        time.sleep(0.5)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    finished = {p.parent.name: p.stat().st_mtime_ns for p in (results / "t").glob("*/summary.json")}
    assert 1 <= len(finished) < 6
    time.sleep(1.0)  # the workers die with the command
    again = subprocess.run(
        command,
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        timeout=600,
    )
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"{len(finished)} already finished" in " ".join(again.stdout.split())
    after = {p.parent.name: p.stat().st_mtime_ns for p in (results / "t").glob("*/summary.json")}
    assert len(after) == 6
    assert all(after[name] == stamp for name, stamp in finished.items())  # not redone


def test_two_commands_on_one_results_folder_train_each_run_once(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nexpert: {algo: expert}\n")
    results = tmp_path / "results"
    command = _command(path, results)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    both = [subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env) for _ in "ab"]
    outputs = [" ".join(process.communicate(timeout=600)[0].split()) for process in both]
    assert all(process.returncode == 0 for process in both), outputs
    trained = sum(int(out.split("done ")[-1].split(",")[0]) for out in outputs)
    assert trained == 6, outputs  # each run trained by exactly one of the two commands
    summaries = list((results / "t").glob("*/summary.json"))
    assert len(summaries) == 6 and not list((results / "t").glob("*/claim"))
    assert all(json.loads(p.read_text())["status"] == "done" for p in summaries)


def test_the_ray_executor_runs_the_same_runs_on_a_real_local_ray(tmp_path):
    path = _suite(tmp_path, "pvp: {algo: pvp}\nexpert: {algo: expert}\n")
    results = tmp_path / "results"
    outcome = _run(path, results, "--executor", "ray")
    assert outcome.returncode == 0, outcome.stdout + outcome.stderr
    runs = _run_dirs(results / "t")
    assert len(runs) == 6
    assert all(json.loads((r / "summary.json").read_text())["status"] == "done" for r in runs)
    pids = {json.loads((r / "repro.json").read_text())["pid"] for r in runs}
    assert len(pids) >= 2  # Ray worker processes, not the command's own
    local = tmp_path / "local"
    assert _run(path, local).returncode == 0
    assert [p.name for p in runs] == [p.name for p in _run_dirs(local / "t")]
    (execution,) = [json.loads(line) for line in (results / "t" / "executions.jsonl").open()]
    assert execution["executor"] == "ray" and execution["runs"] == 6


@pytest.mark.parametrize("bad", ["--workers 0", "--executor dask", "--address auto"])
def test_bad_run_flags(tmp_path, bad):
    path = _suite(tmp_path, "pvp: {algo: pvp}\n")
    outcome = run_cli("run", str(path), *bad.split())
    assert outcome.returncode == 2 and "Traceback" not in outcome.stderr


def test_the_executions_log_survives_a_line_cut_short_and_counts_only_runs_trained(tmp_path):
    from benchsuite.files import append_json_line, read_json_lines
    from benchsuite.runner.execute import Outcome

    def summary(run_id: str, status: str, wall_s: float | None = None) -> RunSummary:
        labels = {"suite": "t", "algorithm_label": "a", "algorithm_name": "pvp", "task": "reach-v3"}
        return RunSummary(
            run_id=run_id, human_label=None, seed=0, status=status, wall_s=wall_s, **labels
        )

    log = tmp_path / "executions.jsonl"
    append_json_line(log, {"n": 1})
    with log.open("a") as file:  # a command killed while it wrote its line
        file.write('{"n": 2, "cut')
    append_json_line(log, {"n": 3})
    assert read_json_lines(log) == [{"n": 1}, {"n": 3}]
    assert read_json_lines(tmp_path / "none.jsonl") == []
    # two runs trained on 4 workers in 10 s, 6 s and 4 s of session each, one claimed elsewhere:
    # the runs could use 2 of the workers
    outcome = Outcome(
        [
            summary("a", "done", 6.0),
            summary("b", "failed", 4.0),
            summary("c", "claimed"),
        ],
        workers=4,
        wall_s=10.0,
    )
    assert outcome.execution() == {
        "runs": 2,
        "workers": 4,
        "wall_s": 10.0,
        "run_wall_s": 10.0,
        "parallel_efficiency": 0.5,
    }


def _session_processes(session: int) -> list[int]:
    """The live processes of a session (a command started with start_new_session and all it
    started, orphans included)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended meanwhile
        if int(fields[3]) == session and fields[0] != "Z":  # fields[3]: the session id
            pids.append(int(stat.parent.name))
    return pids


@pytest.mark.parametrize("how", ["SIGTERM to the command", "Ctrl-C to its process group"])
def test_an_interrupted_command_ends_every_process_it_started(tmp_path, how):
    path = _suite(tmp_path, "pvp: {algo: pvp}\n")
    results = tmp_path / "results"
    command = _command(path, results, "--set", "budget.env_steps=20000")
    command[command.index("--workers") + 1] = "2"
    process = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(list((results / "t").glob("*/spec.yaml"))) < 2:
        time.sleep(0.2)
    assert len(_session_processes(process.pid)) >= 4  # the command, its helper, 2 workers
    if how.startswith("SIGTERM"):
        process.send_signal(signal.SIGTERM)
    else:
        os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=20)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "left pending" in stderr
    deadline = time.time() + 10
    while time.time() < deadline and _session_processes(process.pid):
        time.sleep(0.2)
    assert _session_processes(process.pid) == []
    assert not list((results / "t").glob("*/summary.json"))  # the runs in flight stay pending
    again = run_cli("run", str(path), "--results", str(results), "--dry-run")
    assert "4 runs, 4 to run" in " ".join(again.stdout.split()), again.stdout


@pytest.mark.parametrize("name", ["bench", "imitation-refits", "pvp-forms", "metadrive"])
def test_the_committed_runs_are_the_shipped_suites_runs_after_new_options(name):
    """An option added to a config joins the run's hash only where a suite sets it
    (Field(exclude_if=...)): the committed baselines stay the runs their suites plan."""
    root = Path(__file__).resolve().parents[1]
    suite = load_suite(root / "suites" / f"{name}.yaml")
    committed = {path.name for path in (root / "baselines" / name).iterdir() if path.is_dir()}
    assert {run.run_id for run in plan(suite)} <= committed
