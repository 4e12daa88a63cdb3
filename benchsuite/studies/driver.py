"""Running a study: its Optuna storage, sampler and pruner, and worker processes that take
trials until the study holds the wanted number of finished (complete or pruned) trials.

Storage: `RESULTS/studies/NAME.db` (SQLite) by default; any SQLAlchemy URL (PostgreSQL for
workers on several machines); `journal:PATH` for Optuna's journal file. A study is named by
the `name:` of its file and resumed when it exists (`load_if_exists`).

The total: Optuna's MaxTrialsCallback counts finished trials after each one, so N workers can
overshoot by N - 1. Here a worker counts the running trials too before it asks for one, under
a lock file next to the local results, so the workers of one machine stop at the total
exactly (workers on other machines can still overshoot, by at most their number - 1). A
running trial whose process is gone (killed, even by kill -9) on this host is failed and its
parameters are queued again, so a killed study resumes where it was.
"""

import fcntl
import time
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import optuna
from rich.console import Console

from benchsuite.errors import BadInput
from benchsuite.files import owner_gone, this_process
from benchsuite.provenance import worker_pool
from benchsuite.runner.execute import RunOptions
from benchsuite.studies.config import StudySpec, load_study
from benchsuite.studies.space import base_values, grid, suggest
from benchsuite.studies.trials import TrialRuns

COUNTED = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
OWNER = "worker"  # user attr of a running trial: {"host", "pid"}
FAILURES_IN_A_ROW = 3  # a worker whose trials keep failing stops (exit code 1)


def storage_for(name: str, results: Path, url: str | None, *, create: bool = True):
    """The study's storage: an Optuna storage object or URL, and how to name it to people.
    With create=False (reading only) a storage that holds no study is bad input, and nothing
    is created: no folder, no SQLite file, no tables."""
    if url is None:
        path = results / "studies" / f"{name}.db"
        if create:
            path.parent.mkdir(parents=True, exist_ok=True)
        url = f"sqlite:///{path}"
    if url.startswith("journal:"):
        from optuna.storages.journal import JournalFileBackend

        path = Path(url.removeprefix("journal:"))
        if create:
            path.parent.mkdir(parents=True, exist_ok=True)
        elif not path.is_file():
            raise BadInput(f"study {name}: no journal file at {path} (run the study first)")
        return optuna.storages.JournalStorage(JournalFileBackend(str(path))), url
    if "://" not in url:
        raise BadInput(
            f"--storage {url}: expected an SQLAlchemy URL (sqlite:///FILE, "
            "postgresql://USER:PASSWORD@HOST/DB) or journal:PATH"
        )
    if not create:
        _must_hold_studies(name, url)
    return url, url


def _must_hold_studies(name: str, url: str) -> None:
    """Optuna's RDB storage creates its file and tables when it opens: look first."""
    import sqlalchemy

    if url.startswith("sqlite:///") and not Path(url.removeprefix("sqlite:///")).is_file():
        raise BadInput(f"study {name}: no storage at {url} (run the study first)")
    with _storage_errors(name):
        engine = sqlalchemy.create_engine(url)
        try:
            holds_studies = sqlalchemy.inspect(engine).has_table("studies")
        finally:
            engine.dispose()
    if not holds_studies:
        raise BadInput(f"study {name}: {url} holds no Optuna study (run the study first)")


def make_sampler(spec: StudySpec, stream: tuple[int, ...] = ()) -> optuna.samplers.BaseSampler:
    """The study's sampler, its seed drawn from (the file's seed, *stream): each worker of each
    command draws its own random values (worker, trials already in the study), so that
    parallel workers and a resumed study do not propose the values drawn before."""
    seed = spec.sampler.seed
    if seed is not None and stream:
        seed = int(np.random.SeedSequence([seed, *stream]).generate_state(1)[0])
    kind = spec.sampler.type
    if kind == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    if kind == "gp":
        return optuna.samplers.GPSampler(seed=seed)
    if kind == "grid":
        return _Grid(grid(spec.params), seed=seed)
    return optuna.samplers.RandomSampler(seed=seed)


class _Grid(optuna.samplers.GridSampler):
    """Optuna's grid sampler stops the study (`study.stop()`, which only works inside
    `optimize`) once every point is tried; here the trial total ends a study, and a point
    tried twice is read back from its runs."""

    def after_trial(self, study, trial, state, values) -> None:
        pass


def make_pruner(spec: StudySpec) -> optuna.pruners.BasePruner:
    p = spec.pruner
    if p is None or p.type == "none":
        return optuna.pruners.NopPruner()
    if p.type == "median":
        return optuna.pruners.MedianPruner(
            n_startup_trials=p.n_startup_trials, n_warmup_steps=p.n_warmup_steps
        )
    if p.type == "successive_halving":
        return optuna.pruners.SuccessiveHalvingPruner(
            min_resource=p.min_resource, reduction_factor=p.reduction_factor
        )
    return optuna.pruners.ThresholdPruner(lower=p.lower, n_warmup_steps=p.n_warmup_steps)


def open_study(name: str, spec: StudySpec, storage) -> optuna.Study:
    directions = [objective.direction for objective in spec.objectives]
    with _storage_errors(name):
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            sampler=make_sampler(spec),
            pruner=make_pruner(spec),
            directions=directions,
            load_if_exists=True,
        )
    stored = [direction.name.lower() for direction in study.directions]
    if stored != directions:
        raise BadInput(
            f"study {name}: the storage holds it with directions {stored}, the file asks for "
            f"{directions}; give the changed study another name"
        )
    return study


def load_existing(name: str, storage) -> optuna.Study:
    with _storage_errors(name):
        try:
            return optuna.load_study(study_name=name, storage=storage)
        except KeyError:
            raise BadInput(f"study {name}: not in this storage (run it first)") from None


@contextmanager
def _storage_errors(name: str):
    """A storage that cannot be opened (no driver, no server, a bad URL or path) is bad input."""
    from sqlalchemy.exc import SQLAlchemyError

    try:
        yield
    except (ImportError, SQLAlchemyError, OSError) as error:
        message = str(error).splitlines()[0]
        raise BadInput(f"study {name}: cannot open its storage: {message}") from None


@contextmanager
def _lock(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _fail_orphans(study: optuna.Study) -> None:
    """Running trials of this host whose process is gone: failed, their params queued again."""
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        owner = trial.user_attrs.get(OWNER)
        if not owner or not owner_gone(owner):
            continue
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
        study.enqueue_trial(trial.params)


def _taken(study: optuna.Study) -> int:
    states = (*COUNTED, optuna.trial.TrialState.RUNNING)
    return len(study.get_trials(deepcopy=False, states=states))


def prepare(path: Path, overrides: list[str], results: Path, url: str | None):
    """(suite, spec, study, storage name): the study created if new, its first trials queued
    (the base config's values, then the file's `enqueue` list; none queued twice)."""
    suite, spec = load_study(path, overrides)
    storage, storage_name = storage_for(suite.name, results, url)
    study = open_study(suite.name, spec, storage)
    ((_, base),) = suite.algorithms.items()
    first = ([base_values(spec.params, base)] if spec.enqueue_base else []) + spec.enqueue
    with _lock(results / "studies" / f"{suite.name}.lock"):
        for params in first:
            study.enqueue_trial(params, skip_if_exists=True)
    return suite, spec, study, storage_name


def work(
    path: Path,
    overrides: list[str],
    results: Path,
    url: str | None,
    total: int,
    deadline: float | None,
    command: list[str],
    options: RunOptions = RunOptions(),
    worker: int = 0,
) -> int:
    """One worker: takes trials until the study holds `total` finished or running ones (or
    the deadline passes), its runs executed with `options`; returns how many of its trials
    failed."""
    console = Console()
    suite, spec, study, _ = prepare(path, overrides, results, url)
    study.sampler = make_sampler(spec, (worker, len(study.get_trials(deepcopy=False))))
    trial_runs = TrialRuns(suite, spec, results / suite.name, command, options)
    lock = results / "studies" / f"{suite.name}.lock"
    failed = in_a_row = 0
    while in_a_row < FAILURES_IN_A_ROW:
        with _lock(lock):
            _fail_orphans(study)
            if _taken(study) >= total or (deadline is not None and time.time() > deadline):
                return failed
            trial = study.ask()
            trial.set_user_attr(OWNER, this_process())
        chosen = {}
        try:
            chosen = suggest(trial, spec.params)
            values = trial_runs.evaluate(trial, chosen)
        except optuna.TrialPruned as pruned:
            study.tell(trial, state=optuna.trial.TrialState.PRUNED)
            console.print(f"trial {trial.number} {chosen}: [yellow]pruned[/] ({pruned})")
            in_a_row = 0
            continue
        except Exception as error:  # a failed run, a bad sampled config: the trial fails
            trial.set_user_attr("error", f"{type(error).__name__}: {error}")
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            console.print(f"trial {trial.number} {chosen}: [red]failed[/]: {error}")
            failed, in_a_row = failed + 1, in_a_row + 1
            continue
        study.tell(trial, values)
        console.print(f"trial {trial.number} {chosen}: [green]complete[/] {values}")
        in_a_row = 0
    console.print(f"[red]stopping[/]: {FAILURES_IN_A_ROW} trials in a row failed")
    return failed


def _failed(future: Future) -> bool:
    """Whether a worker's trials failed, or the worker died."""
    try:
        return future.result() > 0
    except BrokenProcessPool:
        return True


def run_study(
    path: Path,
    overrides: list[str],
    results: Path,
    url: str | None,
    n_trials: int | None,
    workers: int,
    command: list[str],
    options: RunOptions = RunOptions(),
) -> tuple[optuna.Study, StudySpec, str, bool]:
    """Runs or resumes a study on `workers` processes: (study, spec, storage name, whether a
    trial failed)."""
    suite, spec, study, storage_name = prepare(path, overrides, results, url)
    total = n_trials or spec.n_trials
    deadline = time.time() + spec.timeout if spec.timeout else None
    args = (path, overrides, results, url, total, deadline, command, options)
    if workers == 1:
        failed = work(*args) > 0
    else:
        with worker_pool(workers) as pool:
            futures = [pool.submit(work, *args, worker) for worker in range(workers)]
            failed = any(_failed(future) for future in futures)
    study = load_existing(suite.name, storage_for(suite.name, results, url)[0])
    return study, spec, storage_name, failed
