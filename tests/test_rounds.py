"""Rounds of seeds until the suite's comparisons are decided: a tiny suite stops early when
the difference is obvious and goes to its most seeds when it is not; kill -9 between rounds
loses nothing; `run` warns before it mixes two configs under one label."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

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
  comparisons: [{comparison}]
"""
OBVIOUS = "{algorithm: expert, vs: random}"
NONE = "{algorithm: expert_too, vs: expert}"
# Two looks put each interval at 97.5%, where a verdict needs 7 differing pairs: an obvious
# difference is decided by a first round of 8 seeds, and would not be by one of 4.
OBVIOUS_SEEDS = "{min: 8, max: 12, step: 4}"
FEW_SEEDS = "{min: 2, max: 4, step: 2}"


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
    assert data["correction"]["level"] == 1 - 0.05 / 2


def test_no_difference_goes_to_the_most_seeds_and_a_kill_between_rounds_loses_nothing(tmp_path):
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
    assert [r["seeds"] for r in record["rounds"]] == [2] and record["stopped"] is None
    first_round = {
        p.parent.name: p.stat().st_mtime_ns for p in (results / "r").glob("*/summary.json")
    }
    assert len(first_round) >= 6  # 3 algorithms x 2 seeds, at least
    again = run_cli(*command[3:])
    assert again.returncode == 0, again.stderr
    record = _rounds(results)
    assert [r["seeds"] for r in record["rounds"]] == [2, 4]
    assert [r["comparisons"][0]["verdict"] for r in record["rounds"]] == ["unresolved"] * 2
    assert (
        record["stopped"] == "1 of 1 comparisons unresolved at 4 seeds, the most the design allows"
    )
    assert _seeds_run(results) == {0, 1, 2, 3}
    for run, stamp in first_round.items():  # nothing finished was trained again
        assert (results / "r" / run / "summary.json").stat().st_mtime_ns == stamp
    report = run_cli("report", str(results / "r"), "--no-plots")
    assert "unresolved at 4 seeds" in flat(report.stdout)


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
