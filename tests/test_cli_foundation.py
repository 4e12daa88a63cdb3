"""The `benchsuite` command of the foundation: `list`, `experts`, and bad input (exit 2)."""

import json

import pytest
from conftest import flat, run_cli
from metaworld.env_dict import ALL_V3_ENVIRONMENTS


def test_experts_json():
    result = run_cli(
        "experts", "--tasks", "reach-v3", "drawer-close-v3", "--episodes", "2", "--json"
    )
    assert result.returncode == 0, result.stderr
    reports = json.loads(result.stdout)
    assert [r["task"] for r in reports] == ["reach-v3", "drawer-close-v3"]
    for report in reports:
        assert {"task", "episodes", "success_rate", "mean_steps_to_success"} <= set(report)
        assert report["episodes"] == 2
        assert 0.0 <= report["success_rate"] <= 1.0
        # Both experts solve their tasks (the simulated human's own skill).
        assert report["success_rate"] == 1.0
        assert 1 <= report["mean_steps_to_success"] <= 500
        # Meta-World has no safety cost and no route; its scripted experts have no Gaussian.
        assert report["mean_cost"] is None and report["route_completion"] is None
        assert report["std_quantiles"] is None and report["expert"] == "the task's"


def test_list_json():
    result = run_cli("list", "--json")
    assert result.returncode == 0, result.stderr
    listing = json.loads(result.stdout)
    assert set(listing) == {"algorithms", "humans", "tasks"}
    tasks = {entry["name"]: entry for entry in listing["tasks"]}
    assert set(ALL_V3_ENVIRONMENTS) <= set(tasks)
    assert tasks["reach-v3"]["origin"] == "benchsuite"
    assert tasks["reach-v3"]["summary"] == "metaworld task, horizon 500"
    for entries in listing.values():
        for entry in entries:
            assert {"name", "origin", "summary"} <= set(entry)


def test_unknown_task_suggests_the_close_name():
    result = run_cli("experts", "--tasks", "rech-v3", "--episodes", "1")
    assert result.returncode == 2
    stderr = flat(result.stderr)
    assert "did you mean" in stderr and "reach-v3" in stderr
    assert "Traceback" not in result.stderr + result.stdout


@pytest.mark.parametrize(
    ("args", "mentions"),
    [
        (["experts", "--bogus"], "--bogus"),
        (["experts", "--tasks", "reach-v3", "--episodes", "0"], "--episodes"),
        (["experts", "--episodes", "many"], "--episodes"),
        (["no-such-command"], "no-such-command"),
    ],
    ids=["bad-flag", "zero-episodes", "non-integer-episodes", "bad-command"],
)
def test_bad_arguments_exit_2_without_traceback(args, mentions):
    result = run_cli(*args)
    assert result.returncode == 2
    assert mentions in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert result.stdout == ""
