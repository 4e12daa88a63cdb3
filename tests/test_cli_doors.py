"""The command's doors: its version, help on every flag, `list NAME`, and result files that
the umask, not mkstemp, makes readable."""

import argparse
import json
import os
import stat
import subprocess
import sys
import textwrap

import pytest
from conftest import flat, run_cli

from benchsuite.cli import build_parser


def _commands(parser: argparse.ArgumentParser, prefix: tuple = ()):
    """(command words, parser) of every command and sub-command."""
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, (*prefix, name))


def test_the_version_is_the_installed_one():
    from importlib.metadata import version

    done = run_cli("--version")
    assert done.returncode == 0
    assert done.stdout.strip() == f"benchsuite {version('benchsuite')}"


def test_every_flag_and_argument_of_every_command_has_help():
    silent = []
    for words, parser in _commands(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
                continue
            if not (action.help or "").strip():
                silent.append(" ".join((*words, *action.option_strings)) or action.dest)
    assert silent == []


def test_help_shows_the_defaults_and_the_first_steps():
    top = flat(run_cli("--help").stdout)
    assert "benchsuite run suites/smoke.yaml" in top and "benchsuite list NAME" in top
    inspect = flat(run_cli("human", "inspect", "--help").stdout)
    for key in ("--kappa", "--mistake-tries", "--fatigue", "--release-compliant-steps"):
        assert key in inspect  # every key of the simulated human's config is a flag
    assert "steps from the decision to the takeover (default: 0)" in inspect
    run = flat(run_cli("run", "--help").stdout)
    assert "where the runs execute (default: local)" in run


def test_list_shows_whole_summaries():
    listing = json.loads(run_cli("list", "--json").stdout)
    algorithms = {entry["name"]: entry["summary"] for entry in listing["algorithms"]}
    assert algorithms["pvp_reweight"] == (
        "PVP-TD3 whose batches (or losses) weigh human:agent data by a fixed, scheduled or "
        "adaptive ratio (the source paper's PVP_reweight at a fixed 2:1)."
    )
    assert all(summary.endswith(".") for summary in algorithms.values())


def test_list_name_shows_the_config_keys_of_an_algorithm_a_human_and_a_task():
    (pvp,) = json.loads(run_cli("list", "pvp", "--json").stdout)
    fields = {field["key"]: field for field in pvp["fields"]}
    assert pvp["kind"] == "algorithm"
    assert fields["form"]["default"] == "pvp4real" and "published update" in fields["form"]["doc"]
    assert fields["hidden"]["default"] == [256, 256] and fields["hidden"]["type"] == "list[int]"
    assert all(field["doc"] for key, field in fields.items() if key != "algo")
    (human,) = json.loads(run_cli("list", "simulated", "--json").stdout)
    assert {"epsilon", "kappa", "fatigue"} <= {field["key"] for field in human["fields"]}
    (task,) = json.loads(run_cli("list", "reach-v3", "--json").stdout)
    assert task["properties"]["horizon"] == 500 and task["properties"]["family"] == "metaworld"
    shown = run_cli("list", "hg_dagger")
    assert shown.returncode == 0 and "updates_per_new_row" in shown.stdout
    unknown = run_cli("list", "pvq")
    assert unknown.returncode == 2 and "did you mean 'pvp'" in flat(unknown.stderr)


def test_result_files_are_as_readable_as_the_umask_allows(tmp_path):
    suite = tmp_path / "t.yaml"
    suite.write_text(
        textwrap.dedent("""\
        name: t
        seeds: 1
        budget: {env_steps: 200, eval_every: 100, eval_episodes: 1}
        tasks: [reach-v3]
        humans: {careful: {model: simulated}}
        algorithms: {expert: {algo: expert}, bc: {algo: bc, demo_steps: 100}}
        """)
    )
    results = tmp_path / "results"
    for command in (["run", str(suite)], ["report", str(results / "t")]):
        done = subprocess.run(
            [sys.executable, "-m", "benchsuite.cli", *command, "--results", str(results)]
            if command[0] == "run"
            else [sys.executable, "-m", "benchsuite.cli", *command],
            capture_output=True,
            text=True,
            env={**os.environ, "OMP_NUM_THREADS": "1"},
            preexec_fn=lambda: os.umask(0o002),
            timeout=300,
            check=False,
        )
        assert done.returncode == 0, done.stdout + done.stderr
    files = [path for path in results.rglob("*") if path.is_file()]
    kinds = {path.suffix for path in files}
    assert {".json", ".csv", ".yaml", ".pt", ".md", ".png", ".jsonl"} <= kinds
    modes = {str(path.relative_to(results)): stat.S_IMODE(path.stat().st_mode) for path in files}
    assert set(modes.values()) == {0o664}, modes


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_an_atomic_write_takes_the_umask_of_the_process(tmp_path, umask):
    code = (
        f"import os; os.umask({umask:#o}); from pathlib import Path; "
        "from benchsuite.files import write_json; "
        f"write_json(Path({str(tmp_path / 'a.json')!r}), {{'x': 1}})"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    assert stat.S_IMODE((tmp_path / "a.json").stat().st_mode) == 0o666 & ~umask
