"""Rounds of seeds until the suite's comparisons are decided: a tiny suite stops early when
the difference is obvious and goes on while it cannot tell; kill -9 between rounds loses
nothing; a folder whose looks were taken under another design is refused, and so is a design
that cannot decide; `run` warns before it mixes two configs under one label."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import flat, run_cli

# The expert solves reach-v3; td3 that never starts learning acts at random and does not.
SUITE = """\
name: r
seeds: {seeds}
budget: {{env_steps: 40, eval_every: 40, eval_episodes: 1, horizon: 100}}
tasks: [reach-v3]
algorithms:
  expert: {{algo: expert}}
  expert_too: {{algo: expert}}
  random: {{algo: td3, learning_starts: 1000}}
decide:
  delta: 0.1
  comparisons: [{comparison}]
"""
OBVIOUS = "{algorithm: expert, vs: random}"
NONE = "{algorithm: expert_too, vs: expert}"
# Two looks at 8 and 12 seeds: the first spends 0.016 of alpha (O'Brien-Fleming type), which
# 8 pairs of one sign reach (p = 2 / 2^8): an obvious difference is decided by the first round.
OBVIOUS_SEEDS = "{min: 8, max: 12, step: 4}"
# Looks at 4 and 8 seeds: the first spends 0.0056, which 4 pairs cannot reach (2 / 2^4); two
# equal algorithms are equivalent at the second (within +-0.1 at 0.044).
FEW_SEEDS = "{min: 4, max: 8, step: 4}"


def _suite(tmp_path, comparison: str, seeds: str = FEW_SEEDS):
    path = tmp_path / "r.yaml"
    path.write_text(SUITE.format(comparison=comparison, seeds=seeds))
    return path


def _rounds(results) -> dict:
    return json.loads((results / "r" / "rounds.json").read_text())


def _seeds_run(results) -> set[int]:
    return {json.loads(p.read_text())["seed"] for p in (results / "r").glob("*/summary.json")}


def test_an_obvious_difference_stops_after_the_first_round(tmp_path):
    results = tmp_path / "results"
    suite = _suite(tmp_path, OBVIOUS, OBVIOUS_SEEDS)
    done = run_cli("run", str(suite), "--results", str(results), "--workers", "2")
    assert done.returncode == 0, done.stderr
    record = _rounds(results)
    assert [r["seeds"] for r in record["rounds"]] == [8]
    assert record["rounds"][0]["comparisons"][0]["verdict"] == "better"
    assert record["stopped"] == "every comparison decided at 8 seeds"
    assert _seeds_run(results) == set(range(8))
    assert "better" in done.stdout and "every comparison decided" in flat(done.stdout)
    report = run_cli("report", str(results / "r"), "--format", "json", "--no-plots")
    data = json.loads(report.stdout)
    (entry,) = data["comparisons"]  # the suite's own comparison, from rounds.json
    assert (entry["algorithm"], entry["vs"], entry["verdict"]) == ("expert", "random", "better")
    assert data["correction"]["looks"] == 2  # the design allowed two looks at the data
    alphas = data["correction"]["look_alphas"]
    assert alphas[0] < 0.05 / 2 < alphas[1] and sum(alphas) == pytest.approx(0.05)
    assert entry["alpha"] == alphas[0] and entry["p_value"] == 2 / 2**8
    assert record["plan"]["spending"] == "obrien-fleming" and record["plan"]["looks"] == [8, 12]
    # the same folder under another design: its look was taken under this one
    again = run_cli("run", str(suite), "--results", str(results), "--set", "decide.alpha=0.01")
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert "another design" in flat(again.stderr) and "alpha" in flat(again.stderr)


def test_a_design_that_cannot_decide_is_refused_before_training(tmp_path):
    suite = tmp_path / "r.yaml"
    suite.write_text(SUITE.format(comparison=OBVIOUS, seeds="3").replace("  delta: 0.1\n", ""))
    for command in (["validate"], ["run", "--results", str(tmp_path / "results")]):
        refused = run_cli(command[0], str(suite), *command[1:])
        assert refused.returncode == 2 and "Traceback" not in refused.stderr
        message = flat(refused.stderr)
        assert "3 seeds x 1 task give at most 3 pairs" in message
        assert "the fewest seeds that could give one: 6" in message
    assert not (tmp_path / "results").exists()
    rounds = tmp_path / "rounds.yaml"
    rounds.write_text(
        SUITE.format(comparison=OBVIOUS, seeds=OBVIOUS_SEEDS).replace("  delta: 0.1\n", "")
    )
    refused = run_cli("validate", str(rounds))
    assert refused.returncode == 2 and "decide.delta" in flat(refused.stderr)


def test_equal_algorithms_go_on_to_equivalence_and_a_kill_between_rounds_loses_nothing(tmp_path):
    results = tmp_path / "results"
    command = [sys.executable, "-m", "benchsuite.cli", "run", str(_suite(tmp_path, NONE))]
    command += ["--results", str(results), "--workers", "2"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    first = subprocess.Popen(
        command, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.time() + 240
    while time.time() < deadline and not (results / "r" / "rounds.json").is_file():
        assert first.poll() is None, first.stderr.read().decode()
        time.sleep(0.2)
    os.killpg(first.pid, signal.SIGKILL)  # after the first round's verdict, before the end
    first.wait()
    record = _rounds(results)
    assert [r["seeds"] for r in record["rounds"]] == [4] and record["stopped"] is None
    first_round = {
        p.parent.name: p.stat().st_mtime_ns for p in (results / "r").glob("*/summary.json")
    }
    assert len(first_round) >= 12  # 3 algorithms x 4 seeds, at least
    again = run_cli(*command[3:])
    assert again.returncode == 0, again.stderr
    record = _rounds(results)
    assert [r["seeds"] for r in record["rounds"]] == [4, 8]
    verdicts = [r["comparisons"][0]["verdict"] for r in record["rounds"]]
    assert verdicts == ["unresolved", "equivalent"]  # never "no difference": within +-0.1
    assert record["stopped"] == "every comparison decided at 8 seeds"
    assert _seeds_run(results) == set(range(8))
    for run, stamp in first_round.items():  # nothing finished was trained again
        assert (results / "r" / run / "summary.json").stat().st_mtime_ns == stamp
    report = run_cli("report", str(results / "r"), "--no-plots")
    assert "equivalent" in flat(report.stdout) and "decided at 8 seeds" in flat(report.stdout)


def test_run_warns_before_it_mixes_two_configs_under_one_label(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(
        textwrap.dedent("""\
        name: w
        seeds: 1
        budget: {env_steps: 40, eval_every: 40, eval_episodes: 1, horizon: 50}
        tasks: [reach-v3]
        algorithms: {expert: {algo: expert}}
        """)
    )
    results = str(tmp_path / "results")
    assert run_cli("run", str(path), "--results", results).returncode == 0
    again = run_cli("run", str(path), "--results", results, "--set", "budget.eval_episodes=2")
    assert again.returncode == 0, again.stderr
    warning = flat(again.stderr)
    assert "warning" in warning and "label expert" in warning
    assert "budget.eval_episodes (1, 2)" in warning
    refused = run_cli("report", str(tmp_path / "results" / "w"), "--no-plots")
    assert refused.returncode == 2 and "budget.eval_episodes" in flat(refused.stderr)
