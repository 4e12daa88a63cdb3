"""Suite files: the schema, `extends:`, `--set` overrides, and errors a person can act on."""

import textwrap
from pathlib import Path

import pytest
from conftest import run_cli

from benchsuite.algorithms import validate_algorithm
from benchsuite.config import load_suite, run_count
from benchsuite.errors import BadInput

SUITES = Path(__file__).parent.parent / "suites"

BASE = """\
seeds: 2
budget:
  env_steps: 2000
  eval_every: 1000
  eval_episodes: 3
humans:
  careful: {model: simulated}
"""

GOOD = """\
name: demo
extends: base.yaml
tasks: [reach-v3, drawer-close-v3]
humans:
  tired: {model: simulated, epsilon: 0.1, kappa: 0.2}
algorithms:
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
  expert: {algo: expert}
"""


@pytest.fixture
def suites(tmp_path):
    def write(name: str, text: str):
        path = tmp_path / name
        path.write_text(textwrap.dedent(text))
        return path

    write("base.yaml", BASE)
    return write


def test_a_suite_extends_its_base_and_takes_overrides(suites):
    suite = load_suite(suites("good.yaml", GOOD), ["budget.env_steps=500", "seeds=[7, 8, 9]"])
    assert suite.name == "demo"
    assert suite.seeds == [7, 8, 9]
    assert suite.budget.env_steps == 500 and suite.budget.eval_every == 1000
    assert set(suite.humans) == {"careful", "tired"}  # mappings merge key by key
    assert suite.humans["tired"] == {"model": "simulated", "epsilon": 0.1, "kappa": 0.2}
    # 2 tasks x 3 seeds x (2 human algorithms x 2 humans + the expert once)
    assert run_count(suite) == 2 * 3 * (2 * 2 + 1)


def test_a_seed_count_means_the_first_seeds(suites):
    assert load_suite(suites("good.yaml", GOOD)).seeds == [0, 1]


def _problems(path, overrides=()) -> list[str]:
    with pytest.raises(BadInput) as caught:
        load_suite(path, overrides)
    return str(caught.value).splitlines()


def test_every_problem_is_reported_with_file_line_and_field_path(suites):
    path = suites(
        "bad.yaml",
        """\
        name: demo
        extends: base.yaml
        budget:
          envsteps: 10
          eval_every: -1
        tasks: [reach-v3, rech-v3]
        humans:
          tired: {model: simulated, epsilon: 1.5, kapa: 0.1}
        algorithms:
          pvp: {algo: pvpp}
          r: {algo: pvp_reweight, ratio: {mode: adaptive, min: 3, max: 1}}
          s: {algo: pvp_reweight, ratio: {mode: scheduled, shape: wavy}}
          z: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 0}}
        """,
    )
    problems = _problems(path)
    expected = {
        5: ("budget.eval_every", "greater than 0"),
        4: ("budget.envsteps", "did you mean 'env_steps'"),
        6: ("tasks[1]", "did you mean 'reach-v3'"),
        8: ("humans.tired.epsilon", "less than or equal to 1"),
        10: ("algorithms.pvp.algo", "did you mean 'pvp'"),
        11: ("algorithms.r.ratio", "min (3.0) must not exceed max (1.0)"),
        12: ("algorithms.s.ratio.shape", "'linear', 'cosine', 'exponential' or 'step'"),
        13: ("algorithms.z.ratio.human_to_agent", "greater than 0"),
    }
    for line, (field, words) in expected.items():
        matching = [p for p in problems if p.startswith(f"{path}:{line}: {field}:")]
        assert matching and words in matching[0], (line, field, problems)
    assert any("humans.tired.kapa: unknown key 'kapa'; did you mean 'kappa'" in p for p in problems)


def test_a_bad_override_is_named_as_such(suites):
    problems = _problems(suites("good.yaml", GOOD), ["budget.env_steps=-3"])
    assert problems == [
        "--set budget.env_steps=-3: budget.env_steps: expected greater than 0 (got -3)"
    ]
    with pytest.raises(BadInput, match="expected KEY=VALUE"):
        load_suite(suites("good2.yaml", GOOD), ["budget.env_steps"])


def test_an_algorithm_that_needs_a_human_needs_one(tmp_path):
    path = tmp_path / "lonely.yaml"
    path.write_text(
        "name: x\nseeds: 1\nbudget: {env_steps: 10, eval_every: 10}\n"
        "tasks: [reach-v3]\nalgorithms:\n  pvp: {algo: pvp}\n  td3: {algo: td3}\n"
    )
    assert _problems(path) == [
        f"{path}:6: algorithms.pvp: pvp learns from a human; humans: is empty"
    ]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (None, "no such file"),
        ("", "the file is empty"),
        ("name: x\n  bad: [\n", ":2: not valid YAML"),
        ("- a\n- b\n", "expected a mapping at the top level"),
        ("name: x\nextends: self.yaml\n", "a cycle"),
    ],
)
def test_unreadable_files(tmp_path, text, words):
    path = tmp_path / "self.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(BadInput, match=words.replace("[", r"\[")):
        load_suite(path)


def test_validate_exit_codes(suites):
    good = run_cli("validate", str(suites("good.yaml", GOOD)))
    assert good.returncode == 0, good.stderr
    assert "20 runs" in good.stdout
    bad = run_cli("validate", str(suites("bad.yaml", "name: x\nseeds: -1\n")))
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr
    assert "seeds" in bad.stderr and "budget: missing (required)" in bad.stderr


@pytest.mark.parametrize(
    "path",
    sorted(p for p in SUITES.glob("*.yaml") if not p.name.endswith("-study.yaml")),
    ids=lambda p: p.name,
)
def test_every_shipped_suite_is_valid(path):
    """(Study files, *-study.yaml, are suites with a study: section: tests/test_study.py.)"""
    assert run_count(load_suite(path)) > 0


def test_more_bad_suites_are_reported_not_crashed_on(tmp_path):
    lonely = tmp_path / "lonely.yaml"
    lonely.write_text(
        "name: x\nseeds: 1\nbudget: {env_steps: 10, eval_every: 10}\n"
        "tasks: [reach-v3, reach-v3]\nalgorithms:\n"
        "  p: {algo: pvpp}\n  q: {algo: pvp, batch_size: 1}\n"
    )
    problems = _problems(lonely)
    assert any(":4: tasks: tasks listed twice: reach-v3" in p for p in problems), problems
    assert any(":6: algorithms.p.algo: unknown algorithm 'pvpp'" in p for p in problems)
    assert any(":7: algorithms.q.batch_size:" in p for p in problems)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe name")
    with pytest.raises(BadInput, match="cannot be read as UTF-8"):
        load_suite(binary)
    flag = tmp_path / "flag.yaml"
    flag.write_text(lonely.read_text().replace("seeds: 1", "seeds: true"))
    assert any(p.split(": ", 1)[1].startswith("seeds") for p in _problems(flag))


def test_an_override_of_a_mapping_is_located_at_the_override(suites):
    problems = _problems(suites("good.yaml", GOOD), ["budget={env_steps: -1}"])
    assert all(p.startswith("--set budget={env_steps: -1}: budget.") for p in problems), problems


def test_rounds_of_seeds_and_the_comparisons_they_decide(suites):
    decided = (
        GOOD
        + "decide: {vs: pvp, delta: 0.1, comparisons: [{algorithm: [pvp_2to1, expert], vs: pvp}]}\n"
    )
    suite = load_suite(suites("d.yaml", decided), ["seeds={min: 3, max: 10, step: 4}"])
    assert suite.seed_rounds.counts() == [3, 7, 10]
    assert suite.seed_list == [0, 1, 2] and suite.with_seeds(7).seed_list == list(range(7))
    assert run_count(suite) == 2 * 3 * (2 * 2 + 1)  # the first round
    labels = [comparison.label for comparison in suite.comparisons()]
    assert labels == ["pvp_2to1 vs pvp", "expert vs pvp", "best of (pvp_2to1, expert) vs pvp"]
    assert suite.decide.alpha == 0.05


def test_bad_rounds_and_comparisons_are_located(suites):
    bad = GOOD.replace("tasks:", "seeds: {min: 4, max: 2, step: 0, every: 1}\ntasks:")
    bad += "decide:\n  vs: pvpp\n  comparisons:\n    - {algorithm: [pvp, expert], vs: expert}\n"
    out = run_cli("validate", str(suites("bad.yaml", bad)))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    lines = " ".join(out.stderr.split())
    assert "bad.yaml:3: seeds.step: expected greater than 0 (got 0)" in lines
    assert "seeds.every: unknown key 'every'" in lines
    rounds_only = GOOD.replace("tasks:", "seeds: {min: 2, max: 6, step: 2}\ntasks:")
    out = run_cli("validate", str(suites("r.yaml", rounds_only)))
    assert out.returncode == 2 and "name them in decide:" in " ".join(out.stderr.split())
    names = (
        GOOD + "decide:\n  vs: pvpp\n  comparisons:\n    - {algorithm: [pvp, expert], vs: expert}\n"
    )
    out = run_cli("validate", str(suites("n.yaml", names)))
    lines = " ".join(out.stderr.split())
    assert "n.yaml:11: decide.vs: unknown algorithm 'pvpp'; did you mean 'pvp'" in lines
    assert "n.yaml:13: decide.comparisons[0]: expert on both sides" in lines


def test_a_typo_on_the_command_line_reads_as_the_same_typo_in_a_suite(suites):
    """`--algorithm '{...}'` goes through the suites' renderer: the flag stands where the
    file's line and field path do, and the rest of the message is the same."""
    typo = "{algo: pvp_reweight, ratoi: 2}"
    suite = suites("typo.yaml", GOOD.replace("{algo: pvp}", typo))
    (in_suite,) = _problems(suite)
    prefix = f"{suite}:7: algorithms.pvp.ratoi: "
    assert in_suite.startswith(prefix) and "did you mean 'ratio'?" in in_suite
    result = run_cli("train", "--task", "reach-v3", "--algorithm", typo)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    expected = "error: --algorithm.ratoi: " + in_suite.removeprefix(prefix)
    assert " ".join(result.stderr.split()) == expected


def test_the_default_pvp_is_the_pvp_of_the_bench_metadrive_and_pilot_suites():
    """`{algo: pvp}` with nothing else is their `pvp` (PVP4Real's form, BC weight 20)."""
    default = validate_algorithm({"algo": "pvp"})
    assert (default.form, default.bc_coef) == ("pvp4real", 20.0)
    for name in ("bench.yaml", "metadrive.yaml", "task-pilot.yaml"):
        assert validate_algorithm(load_suite(SUITES / name).algorithms["pvp"]) == default, name
