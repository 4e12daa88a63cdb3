"""`benchsuite human inspect`: its JSON figures, and bad input (exit 2, no traceback)."""

import json

import pytest
from conftest import flat, run_cli

FIGURES = {
    "epsilon_hat",
    "kappa_hat",
    "kappa_joint_hat",
    "false_alarm_hat",
    "intervention_rate",
    "human_steps",
    "takeovers",
    "violations_discounted",
    "bound",
    "bound_holds",
}


def _inspect(*args: str):
    return run_cli("human", "inspect", *args)


def test_inspect_json_reports_the_figures():
    result = _inspect("--task", "reach-v3", "--agent", "random", "--steps", "500", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report.keys() >= FIGURES
    assert report["task"] == "reach-v3" and report["agent"] == "random"
    assert report["steps"] == 500
    # the defaults: a perfect human, a fresh decision every step
    assert report["human"]["epsilon"] == 0.0 and report["human"]["takeover_steps"] == 1
    assert report["epsilon_hat"] == 0.0 and report["kappa_hat"] == 0.0
    assert report["false_alarm_hat"] == 0.0 and report["kappa_joint_hat"] == 0.0
    assert 0.5 < report["intervention_rate"] <= 1.0  # a random agent is mostly overruled
    assert report["human_steps"] == round(report["intervention_rate"] * 500)
    assert 1 <= report["takeovers"] <= report["human_steps"]
    assert isinstance(report["bound_holds"], bool)


def test_inspect_json_passes_the_human_flags():
    result = _inspect(
        "--task",
        "drawer-close-v3",
        "--epsilon",
        "0.2",
        "--kappa",
        "0.3",
        "--false-alarm",
        "0.1",
        "--takeover-steps",
        "2",
        "--delay",
        "1",
        "--steps",
        "400",
        "--seed",
        "3",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    human = report["human"]
    assert (human["epsilon"], human["kappa"], human["false_alarm"]) == (0.2, 0.3, 0.1)
    assert (human["takeover_steps"], human["delay"]) == (2, 1)
    assert 0.0 < report["epsilon_hat"] < 0.5
    assert 0.0 < report["kappa_hat"] < 0.7


@pytest.mark.parametrize(
    ("args", "mentions"),
    [
        (["--task", "reach-v3", "--epsilon", "1.5"], ["epsilon"]),
        (["--task", "reach-v3", "--kappa", "-0.1"], ["kappa"]),
        (["--task", "rech-v3"], ["did you mean", "reach-v3"]),
        (["--task", "reach-v3", "--rule", "cosine"], ["rule", "direction"]),
        (["--task", "reach-v3", "--mistake", "bogus"], ["mistake", "uniform"]),
        (["--task", "reach-v3", "--takeover-steps", "-1"], ["takeover_steps"]),
        (["--task", "reach-v3", "--delay", "-2"], ["delay"]),
        (["--task", "reach-v3", "--gamma", "1"], ["gamma"]),
    ],
    ids=["epsilon", "kappa", "task", "rule", "mistake", "takeover-steps", "delay", "gamma"],
)
def test_bad_input_exits_2_naming_the_parameter(args, mentions):
    result = _inspect(*args, "--steps", "20", "--json")
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    stderr = flat(result.stderr)
    for word in mentions:
        assert word in stderr, (word, stderr)
