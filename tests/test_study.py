"""Optuna studies on smoke budgets: a study completes, resumes to a larger total without
repeating trials, shares one SQLite study between two worker processes, records a pruned
trial (and its run) as pruned, returns a Pareto front; bad study files; the search space and
the objectives by hand; a real PostgreSQL server."""

import json
import math
import os
import textwrap
import uuid
from pathlib import Path

import numpy as np
import optuna
import pytest
from conftest import flat, run_cli

from benchsuite.errors import BadInput
from benchsuite.files import read_json, write_csv
from benchsuite.records import RunSummary
from benchsuite.studies.config import load_study
from benchsuite.studies.space import apply, base_values, grid, suggest
from benchsuite.studies.trials import TrialRuns, label

SUITES = Path(__file__).parent.parent / "suites"
BASE = """\
name: {name}
seeds: [0]
budget: {{env_steps: 200, eval_every: 100, eval_episodes: 1, horizon: 50}}
tasks: [reach-v3]
humans: {{careful: {{model: simulated}}}}
algorithms:
  pvp_reweight:
    algo: pvp_reweight
    hidden: [16, 16]
    batch_size: 16
    learning_starts: 50
    ratio: {{mode: fixed, human_to_agent: 2.0}}
study:
  n_trials: 3
  params:
    ratio.human_to_agent: {{type: float, low: 0.5, high: 8.0, log: true}}
"""


TWO_OBJECTIVES = """\
  objectives:
    - {metric: final_success, direction: maximize}
    - {metric: human_steps, direction: minimize}
"""


def _study(tmp_path: Path, name: str = "tiny") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(BASE.format(name=name))
    return path


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def _run(path: Path, tmp_path: Path, *args: str):
    done = run_cli("study", "run", str(path), "--results", str(tmp_path / "results"), *args)
    assert done.returncode == 0, done.stdout + done.stderr
    return done


def _show(path: Path, tmp_path: Path, *args: str) -> dict:
    done = run_cli(
        "study", "show", str(path), "--results", str(tmp_path / "results"), "--json", *args
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout)


def _trials(tmp_path: Path, name: str) -> list[optuna.trial.FrozenTrial]:
    storage = f"sqlite:///{tmp_path / 'results' / 'studies' / f'{name}.db'}"
    return optuna.load_study(study_name=name, storage=storage).get_trials()


def _run_dirs(tmp_path: Path, name: str) -> list[Path]:
    return sorted(path.parent for path in (tmp_path / "results" / name).glob("*/summary.json"))


# ----------------------------------------------------------------------- studies end to end
def test_a_study_completes_then_resumes_to_a_larger_total_without_repeating(tmp_path):
    path = _study(tmp_path)
    _run(path, tmp_path)
    state = _show(path, tmp_path)
    assert state["study_name"] == "tiny"
    assert state["storage"].endswith("results/studies/tiny.db")
    assert (state["n_complete"], state["n_pruned"], state["n_failed"]) == (3, 0, 0)
    first = _trials(tmp_path, "tiny")
    assert first[0].params == {"ratio.human_to_agent": 2.0}  # the paper's 2:1 goes first
    runs = _run_dirs(tmp_path, "tiny")
    assert len(runs) == 3  # one run per trial (1 task x 1 seed), each in the results folder
    written = {run: (run / "summary.json").stat().st_mtime_ns for run in runs}

    _run(path, tmp_path, "--n-trials", "5")
    trials = _trials(tmp_path, "tiny")
    assert [t.number for t in trials] == [0, 1, 2, 3, 4]
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    for before, after in zip(first, trials[:3], strict=True):  # the old trials are untouched
        assert (after.params, after.values) == (before.params, before.values)
    ratios = [t.params["ratio.human_to_agent"] for t in trials]
    assert len(set(ratios)) == 5  # the resumed study proposes new values
    assert {run: (run / "summary.json").stat().st_mtime_ns for run in runs} == written
    assert len(_run_dirs(tmp_path, "tiny")) == 5
    # the trials' runs are a results folder like a suite's: the leaderboard reads them
    report = run_cli("report", str(tmp_path / "results" / "tiny"), "--format", "json")
    assert report.returncode == 0, report.stderr
    assert len(json.loads(report.stdout)["leaderboard"]) == 5
    # a trial's value is the IQM of its runs' final success, read from the files
    for trial in trials:
        (run_id,) = trial.user_attrs["runs"]
        summary = read_json(tmp_path / "results" / "tiny" / run_id / "summary.json")
        assert trial.values == [summary["final_success"]]


def test_two_worker_processes_share_one_sqlite_study(tmp_path):
    path = _study(tmp_path, "shared")
    _run(path, tmp_path, "--workers", "2", "--n-trials", "4")
    trials = _trials(tmp_path, "shared")
    assert sorted(t.number for t in trials) == [0, 1, 2, 3]  # distinct, and the exact total
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert len({t.user_attrs["worker"]["pid"] for t in trials}) == 2  # both workers took trials


def test_a_pruned_trial_and_its_run_are_recorded_as_pruned(tmp_path):
    path = _study(tmp_path, "pruned")
    _edit(path, "  n_trials: 3\n", "  n_trials: 2\n  pruner: {type: threshold, lower: 2.0}\n")
    _run(path, tmp_path)
    state = _show(path, tmp_path)
    assert (state["n_complete"], state["n_pruned"], state["n_failed"]) == (0, 2, 0)
    runs = _run_dirs(tmp_path, "pruned")
    assert len(runs) == 2
    for run in runs:
        summary = read_json(run / "summary.json")
        assert summary["status"] == "pruned"
        assert summary["env_steps"] < 200  # stopped before the end of its budget
        assert (run / "curve.csv").is_file()
    # a pruned run is finished: a resumed study does not train it again
    written = {run: (run / "summary.json").stat().st_mtime_ns for run in runs}
    _run(path, tmp_path, "--n-trials", "3")
    assert {run: (run / "summary.json").stat().st_mtime_ns for run in runs} == written
    assert _show(path, tmp_path)["n_pruned"] == 3


def test_a_multi_objective_study_returns_a_pareto_front(tmp_path):
    path = _study(tmp_path, "pareto")
    _edit(path, "  n_trials: 3\n", "  n_trials: 3\n" + TWO_OBJECTIVES)
    done = _run(path, tmp_path)
    assert "Pareto front" in done.stdout
    state = _show(path, tmp_path)
    assert state["directions"] == ["maximize", "minimize"]
    assert state["n_complete"] == 3
    front = state["best_values"]
    assert front and all(len(values) == 2 for values in front)
    values = [t.values for t in _trials(tmp_path, "pareto")]
    for success, human in front:  # no trial dominates a point of the front
        assert not any(
            s >= success and h <= human and (s, h) != (success, human) for s, h in values
        )
    assert (tmp_path / "results" / "studies" / "pareto" / "pareto_front.png").is_file()


def test_the_journal_storage_option(tmp_path):
    path = _study(tmp_path, "journal")
    journal = tmp_path / "journal.log"
    _run(path, tmp_path, "--storage", f"journal:{journal}", "--n-trials", "2")
    assert journal.is_file()
    state = _show(path, tmp_path, "--storage", f"journal:{journal}")
    assert state["n_complete"] == 2 and state["storage"] == f"journal:{journal}"


# ----------------------------------------------------------------------- bad study files
@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            ("log: true}", "log: true, lowe: 1}"),
            "study.params.ratio.human_to_agent.lowe: unknown key",
        ),
        (("low: 0.5, high: 8.0", "low: 8.0, high: 0.5"), "low (8.0) must be below high (0.5)"),
        (("type: float", "type: floaty"), "study.params.ratio.human_to_agent"),
        (
            ("  n_trials: 3\n", "  n_trials: 0\n"),
            "study.n_trials: expected greater than or equal to 1",
        ),
        (
            (
                "  n_trials: 3\n",
                "  n_trials: 3\n  objectives: [{metric: success, direction: maximize}]\n",
            ),
            "study.objectives[0].metric: expected one of",
        ),
        (
            ("  n_trials: 3\n", "  n_trials: 3\n  pruner: {type: median}\n" + TWO_OBJECTIVES),
            "cannot prune a multi-objective study",
        ),
        (("study:\n", "studdy:\n"), "study: missing or not a mapping"),
        (("algo: pvp_reweight", "algo: pvp_rewieght"), "did you mean 'pvp_reweight'"),
        (("high: 8.0", "high: 8.0, when: {ratio.mode: fixed}"), "is not a param listed before it"),
        (
            ("human_to_agent: 2.0}", "human_to_agent: 2.0}\n  bc: {algo: bc}"),
            "a study tunes one algorithm configuration",
        ),
        (  # a misspelt path: no point of the space is a valid config
            ("ratio.human_to_agent: {", "ratio.human_to_agnet: {"),
            "none of 32 random points of the space makes a valid config",
        ),
        (
            (
                "  n_trials: 3\n",
                "  n_trials: 3\n  pruner: {type: median}\n"
                "  objectives: [{metric: human_steps, direction: minimize}]\n",
            ),
            "pruning needs the objective final_success or success_auc, maximised",
        ),
        (
            ("  n_trials: 3\n", "  n_trials: 3\n  enqueue: [{ratio.human_to_agent: 20.0}]\n"),
            "20.0 is outside [0.5, 8.0]",
        ),
        (
            ("  n_trials: 3\n", "  n_trials: 3\n  sampler: {type: grid}\n"),
            "the grid sampler needs a step",
        ),
    ],
)
def test_a_bad_study_file_names_the_file_line_and_field(tmp_path, edit, expected):
    path = _study(tmp_path)
    _edit(path, *edit)
    with pytest.raises(BadInput) as error:
        load_study(path)
    assert expected in str(error.value)
    assert str(error.value).startswith(f"{path}:")


def test_a_bad_study_file_exits_2_without_a_traceback(tmp_path):
    path = _study(tmp_path)
    _edit(path, "low: 0.5, high: 8.0", "low: 8.0, high: 0.5")
    for command in (("study", "run"), ("study", "show")):
        done = run_cli(*command, str(path), "--results", str(tmp_path / "results"))
        assert done.returncode == 2, done.stdout + done.stderr
        assert f"{path}:" in done.stderr and "must be below high" in flat(done.stderr)
        assert "Traceback" not in done.stderr


def test_a_grid_study_runs_past_its_last_point(tmp_path):
    """Optuna's grid sampler would stop the study (outside optimize: a crash) once its 2
    points are tried; the third trial repeats a point and reads its runs back."""
    path = _study(tmp_path, "grid")
    _edit(path, "log: true}", "step: 1.5}")
    _edit(path, "low: 0.5, high: 8.0", "low: 0.5, high: 2.0")
    _edit(path, "  n_trials: 3\n", "  n_trials: 3\n  sampler: {type: grid}\n")
    _run(path, tmp_path)
    trials = _trials(tmp_path, "grid")
    assert [t.state for t in trials] == [optuna.trial.TrialState.COMPLETE] * 3
    assert {t.params["ratio.human_to_agent"] for t in trials} == {0.5, 2.0}
    assert len(_run_dirs(tmp_path, "grid")) == 2


def test_a_stored_study_with_other_directions_or_a_bad_storage_is_bad_input(tmp_path):
    from benchsuite.studies.driver import open_study

    _, spec = load_study(_study(tmp_path))
    storage = f"sqlite:///{tmp_path / 's.db'}"
    open_study("s", spec, storage)
    flipped = spec.model_copy(
        update={"objectives": [spec.objectives[0].model_copy(update={"direction": "minimize"})]}
    )
    with pytest.raises(BadInput, match="directions"):
        open_study("s", flipped, storage)
    with pytest.raises(BadInput, match="cannot open its storage"):
        open_study("s", spec, "nosuchdialect://x")


def test_show_of_a_study_never_run_says_so_and_creates_nothing(tmp_path):
    path = _study(tmp_path)
    done = run_cli("study", "show", str(path), "--results", str(tmp_path / "r"))
    assert done.returncode == 2
    assert f"no storage at sqlite:///{tmp_path / 'r'}" in flat(done.stderr)
    assert not (tmp_path / "r").exists()
    journal = tmp_path / "j.log"
    done = run_cli("study", "show", str(path), "--storage", f"journal:{journal}")
    assert done.returncode == 2 and "no journal file" in flat(done.stderr)
    assert not journal.exists()
    empty = tmp_path / "empty.db"
    empty.touch()  # an SQLite file that holds no study
    done = run_cli("study", "show", str(path), "--storage", f"sqlite:///{empty}")
    assert done.returncode == 2 and "holds no Optuna study" in flat(done.stderr)
    assert empty.stat().st_size == 0


@pytest.mark.parametrize("path", sorted(SUITES.glob("*-study.yaml")), ids=lambda p: p.name)
def test_the_shipped_study_files_are_valid(path):
    suite, spec = load_study(path)
    assert spec.n_trials >= 1 and suite.algorithms


# ----------------------------------------------------------------------- pieces by hand
class _FixedTrial:
    """Answers suggest_* from a dict, recording what was asked."""

    def __init__(self, values: dict):
        self.values, self.asked = values, []

    def _answer(self, name, *args, **kwargs):
        self.asked.append(name)
        return self.values[name]

    suggest_float = suggest_int = suggest_categorical = _answer


def _spec(tmp_path: Path, params: str):
    path = _study(tmp_path)
    text = path.read_text()
    head = text[: text.index("  params:")]
    path.write_text(head + "  params:\n" + textwrap.indent(textwrap.dedent(params), "    "))
    return load_study(path)


def test_conditional_params_are_sampled_only_when_their_condition_holds(tmp_path):
    suite, spec = _spec(
        tmp_path,
        """\
        ratio.mode: {type: categorical, choices: [fixed, scheduled]}
        ratio.human_to_agent: {type: float, low: 0.5, high: 8.0, when: {ratio.mode: fixed}}
        ratio.start: {type: float, low: 1.0, high: 8.0, when: {ratio.mode: scheduled}}
        ratio.shape: {type: categorical, choices: [linear, cosine], when: {ratio.mode: [scheduled]}}
        """,
    )
    values = {"ratio.mode": "scheduled", "ratio.start": 4.0, "ratio.shape": "cosine"}
    trial = _FixedTrial({**values, "ratio.human_to_agent": 3.0})
    assert suggest(trial, spec.params) == values
    assert trial.asked == ["ratio.mode", "ratio.start", "ratio.shape"]
    spec_in = {"algo": "pvp_reweight", "ratio": {"mode": "fixed"}}
    assert apply(spec_in, {"ratio.mode": "scheduled", "bc_coef": 5.0}) == {
        "algo": "pvp_reweight",
        "ratio": {"mode": "scheduled"},
        "bc_coef": 5.0,
    }
    assert spec_in == {"algo": "pvp_reweight", "ratio": {"mode": "fixed"}}  # not changed
    # the first trial takes the base config's values, defaults filled in
    base = suite.algorithms["pvp_reweight"]
    assert base_values(spec.params, base) == {"ratio.mode": "fixed", "ratio.human_to_agent": 2.0}


def test_the_grid_holds_every_value(tmp_path):
    _, spec = _spec(
        tmp_path,
        """\
        ratio.human_to_agent: {type: float, low: 1.0, high: 4.0, step: 1.0}
        batch_size: {type: int, low: 16, high: 64, step: 16}
        apply: {type: categorical, choices: [sample, loss]}
        """,
    )
    assert grid(spec.params) == {
        "ratio.human_to_agent": [1.0, 2.0, 3.0, 4.0],
        "batch_size": [16, 32, 48, 64],
        "apply": ["sample", "loss"],
    }


def test_the_objectives_are_computed_from_the_run_files(tmp_path):
    suite, spec = load_study(_study(tmp_path))
    trial_runs = TrialRuns(suite, spec, tmp_path, [])
    summaries = []
    finals = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 0.1]
    for seed, final in enumerate(finals):
        run_id = f"r{seed}"
        write_csv(
            tmp_path / run_id / "curve.csv",
            [
                {"env_steps": 0, "success": 0.0},
                {"env_steps": 100, "success": 0.5},
                {"env_steps": 200, "success": final},
            ],
        )
        summaries.append(
            RunSummary(
                run_id=run_id,
                suite="tiny",
                algorithm_label="pvp",
                algorithm_name="pvp",
                task="reach-v3",
                human_label="careful",
                seed=seed,
                status="done",
                final_success=final,
                human_steps=10 * seed,
                violations_discounted=None if seed == 0 else 1.0,
            )
        )
    # IQM: the mean of the middle half of the 8 sorted values 0 .1 .2 .4 | .6 .8 | 1 1
    middle = sorted(finals)[2:6]
    assert trial_runs.score("final_success", summaries) == pytest.approx(np.mean(middle))
    # area under 0 -> 0.5 -> final over 200 steps by trapezoids: (0.25 * 100 + (0.5 + f) * 50)
    auc = np.mean([(25 + (0.5 + f) * 50) / 200 for f in finals])  # divided by the 200 steps
    assert trial_runs.score("success_auc", summaries) == pytest.approx(auc)
    assert trial_runs.score("human_steps", summaries) == pytest.approx(35.0)
    assert trial_runs.score("violations", summaries) == pytest.approx(1.0)  # null left out


def test_a_trial_configuration_is_named_by_its_values():
    assert label("pvp_reweight", {"ratio.human_to_agent": 2.0}) == "pvp_reweight(human_to_agent=2)"
    values = {"ratio.mode": "a/b", "bc_coef": 12.345678}  # a label is part of a folder name
    assert label("pvp", values) == "pvp(mode=a_b,bc_coef=12.3457)"


def test_a_bad_storage_is_bad_input(tmp_path):
    from benchsuite.studies.driver import storage_for

    with pytest.raises(BadInput, match="SQLAlchemy URL"):
        storage_for("s", tmp_path, "no-scheme")


# ----------------------------------------------------------------------- PostgreSQL
POSTGRES = os.environ.get(
    "BENCHSUITE_TEST_POSTGRES", "postgresql://benchsuite:benchsuite@127.0.0.1:5432/benchsuite"
)


def _postgres_reachable() -> str | None:
    """None if the server answers, else why not."""
    try:
        import sqlalchemy

        engine = sqlalchemy.create_engine(POSTGRES)
        with engine.connect() as connection:
            connection.execute(sqlalchemy.text("select 1"))
        engine.dispose()
    except Exception as error:  # no driver, no server, wrong password
        return f"{type(error).__name__}: {error}".splitlines()[0]
    return None


def test_a_study_on_a_real_postgresql_server(tmp_path):
    why_not = _postgres_reachable()
    if why_not is not None:
        if os.environ.get("BENCHSUITE_REQUIRE_POSTGRES") == "1":  # CI starts the server
            pytest.fail(f"PostgreSQL at {POSTGRES} is required here but not reachable: {why_not}")
        pytest.skip(f"no PostgreSQL server at {POSTGRES} ({why_not}); .ci/run starts one")
    name = f"pg{uuid.uuid4().hex[:8]}"
    path = _study(tmp_path, name)
    try:
        _run(path, tmp_path, "--storage", POSTGRES, "--workers", "2", "--n-trials", "3")
        state = _show(path, tmp_path, "--storage", POSTGRES)
        assert state["n_complete"] == 3 and state["storage"] == POSTGRES
        assert math.isfinite(state["best_values"][0])
    finally:
        optuna.delete_study(study_name=name, storage=POSTGRES)
