"""The teleoperation run: a training session of the chosen algorithm, its steps paced to the
person's rate, with the person (RemotePerson) in SharedControl, and its record:

- the run folder RESULTS/teleop/RUN_ID (spec.yaml, repro.json, curve.csv, train.csv, model,
  summary.json: the runner's files), an ordinary run for `benchsuite evaluate` and reports;
- the dataset RESULTS/datasets/TASK/NAME-vN (what `benchsuite collect` writes), with the
  person's name, device and rate in its metadata (`person`) and the rule that judged the
  steps as its `human`, so `dataset inspect`, `human judge` and `{model: dataset}` read it.

Ctrl-C or a crash: the finished episodes are written as the dataset (marked `interrupted`),
the episode in flight is dropped, and the run's summary says failed with the reason.
"""

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchsuite import __version__
from benchsuite.algorithms import algorithm_class
from benchsuite.algorithms.base import CPU, AlgorithmConfig
from benchsuite.budget import Budget
from benchsuite.datasets.store import dataset_dir, dataset_id, write_dataset
from benchsuite.errors import BadInput
from benchsuite.files import write_csv, write_json, write_yaml
from benchsuite.provenance import package_versions, repro
from benchsuite.records import RunSpec, RunSummary, write_curve, write_summary
from benchsuite.runner.execute import run_summary
from benchsuite.tasks import Task, env_spec
from benchsuite.teleop.bridge import Bridge
from benchsuite.teleop.camera import Camera, Snapshot, simulator
from benchsuite.teleop.person import RemotePerson, RemotePersonConfig
from benchsuite.training import Session, seeded_algorithm
from benchsuite.video import use_backend


class Pacer:
    """Holds each step to its slot of a fixed rate; waits while the run is paused or no page
    is open, and starts the clock afresh after."""

    def __init__(self, bridge: Bridge, rate_hz: float):
        self.bridge, self.period = bridge, 1.0 / rate_hz
        self._next = time.perf_counter()

    def wait(self) -> None:
        if self.bridge.wait_live():
            self._next = time.perf_counter()
        now = time.perf_counter()
        if self._next > now:
            time.sleep(self._next - now)
        self._next = max(self._next, now - self.period) + self.period


class TeleopSession(Session):
    """A Session whose steps keep the person's pace and show on the page (and, with a
    camera, in its frames)."""

    def __init__(self, *args, bridge: Bridge, rate_hz: float, **kwargs):
        self.bridge = bridge
        self.camera: Camera | None = None  # set once the session is made
        self.pacer = Pacer(bridge, rate_hz)
        self.takeovers = 0
        self.last: dict = {}
        super().__init__(*args, **kwargs)

    def step(self, action: np.ndarray | None):
        self.pacer.wait()
        transition = super().step(action)
        info = transition.info
        self.takeovers += bool(info["takeover_start"])
        self.last = {
            "proposal": _floats(info["proposal"]),
            "executed_action": _floats(info["executed_action"]),
            "takeover": bool(info["takeover"]),
            "agent_violation": bool(info["agent_violation"]),
            "violation": bool(info["violation"]),
            "success": bool(info.get("is_success", False)),
        }
        self.show()
        return transition

    def show(self, phase: str = "running") -> None:
        if self.camera is not None:
            self.camera.offer(Snapshot.of(simulator(self.env)))
        steps = self.env_steps
        successes = sum(episode["success"] for episode in self.episodes)
        self.bridge.publish(
            {
                "phase": phase,
                "task": self.task.name,
                "obs": _floats(self.obs),
                **self.last,
                "env_steps": steps,
                "steps_left": self.budget.env_steps - steps,
                "human_steps": self.human_steps,
                "human_steps_left": self.human_steps_left,
                "intervention_rate": self.human_steps / steps if steps else 0.0,
                "takeovers": self.takeovers,
                "episodes": len(self.episodes),
                "successes": successes,
                "eval_success": self.curve[-1].success if self.curve else None,
            }
        )

    def _evaluate(self, episodes: int) -> None:
        self.show("evaluating")
        super()._evaluate(episodes)


def _floats(values) -> list[float]:
    return [round(float(value), 4) for value in np.asarray(values).ravel()]


@dataclass(frozen=True)
class Outcome:
    run_dir: Path
    summary: RunSummary
    dataset: str | None  # the dataset's id, None when no episode finished
    episodes: int
    frames: int = 0  # camera frames drawn (`camera_size`)
    frame_s: float | None = None  # their mean time to render and encode, None without any


def run_spec(
    task: Task,
    algorithm_config: AlgorithmConfig,
    person: RemotePersonConfig,
    budget: Budget,
    seed: int,
) -> RunSpec:
    return RunSpec(
        suite="teleop",
        task=task.name,
        algorithm_label=algorithm_config.algo,
        algorithm_config=algorithm_config.model_dump(mode="json"),
        human_label=person.name,
        human_config=person.model_dump(mode="json"),
        seed=seed,
        budget=budget,
    )


def session_budget(
    env_steps: int, eval_episodes: int, human_steps: int | None, horizon: int | None
) -> Budget:
    """A session's budget: the agent plays its fixed goals alone at the start and the end."""
    return Budget(
        env_steps=env_steps,
        eval_every=env_steps,
        eval_episodes=eval_episodes,
        human_steps=human_steps,
        horizon=horizon,
    )


def check(task: Task, algorithm_config: AlgorithmConfig, name: str, datasets: Path) -> None:
    """Bad input before anything starts: a task without the schematic view's state, an
    algorithm with no human, a dataset that exists."""
    if task.family != "metaworld":
        raise BadInput(f"teleop draws Meta-World states; {task.name} is a {task.family} task")
    if not algorithm_class({"algo": algorithm_config.algo}).uses_human:
        raise BadInput(f"algorithm {algorithm_config.algo} uses no human: nobody to take over")
    identifier = dataset_id(task.name, name)
    if dataset_dir(identifier, datasets).exists():
        raise BadInput(f"dataset {identifier} already exists in {datasets}; choose a new -vN")


def teleop(
    task: Task,
    algorithm_config: AlgorithmConfig,
    person_config: RemotePersonConfig,
    budget: Budget,
    seed: int,
    bridge: Bridge,
    results: Path,
    datasets: Path,
    name: str,
    command: list[str],
    on_step: Callable[[int], None] | None = None,
    camera_size: tuple[int, int] | None = None,
) -> Outcome:
    """Runs the session with the person on `bridge` and writes its run folder and dataset;
    with `camera_size` (width, height) camera frames of the scene go to the page too."""
    check(task, algorithm_config, name, datasets)
    if camera_size is not None:
        use_backend()  # MUJOCO_GL set before the camera's first frame, or bad input now
    budget = budget.for_algorithm(True)
    spec = run_spec(task, algorithm_config, person_config, budget, seed)
    run_dir = results / "teleop" / spec.run_id
    write_yaml(run_dir / "spec.yaml", spec.as_record())
    write_json(run_dir / "repro.json", repro(command, CPU))
    algorithm = seeded_algorithm(task, algorithm_config, seed, budget.horizon, CPU)
    person = RemotePerson(person_config, task, seed, bridge)
    started = time.time()
    session = TeleopSession(
        task,
        person,
        budget,
        seed,
        algorithm,
        record_episodes=True,
        bridge=bridge,
        rate_hz=person_config.rate_hz,
    )
    camera = session.camera = Camera(task, camera_size, bridge) if camera_size else None
    if camera is not None:
        camera.start()
    try:
        session.show()
        algorithm.learn(session)
        result = session.result()
    except BaseException as error:  # Ctrl-C included: keep what is finished, then re-raise
        reason = "interrupted" if isinstance(error, KeyboardInterrupt) else repr(error)
        (run_dir / "error.txt").write_text(traceback.format_exc())
        episodes = session.recorder.episodes if session.recorder is not None else []
        summary = RunSummary.of_spec(
            spec, "failed", wall_s=time.time() - started, env_steps=session.env_steps, error=reason
        )
        write_summary(run_dir, summary)
        if episodes:
            assert session.control is not None
            compliance = session.control.log.figures()
            _write_dataset(
                task,
                name,
                spec,
                person_config,
                budget,
                episodes,
                compliance,
                [],
                datasets,
                interrupted=reason,
            )
        raise
    finally:
        if camera is not None:
            camera.close()
        session.close()
        bridge.close()
    write_curve(run_dir, result.curve)
    if result.train_log:
        write_csv(run_dir / "train.csv", result.train_log)
    algorithm.save(run_dir / "model")
    summary = run_summary(spec, result)
    identifier = None
    recorded = result.recorded or []
    if recorded:
        curve = [point.row() for point in result.curve]
        identifier = _write_dataset(
            task, name, spec, person_config, budget, recorded, result.compliance, curve, datasets
        )
    write_summary(run_dir, summary)
    frames = camera.frames if camera is not None else 0
    frame_s = camera.render_s / frames if camera is not None and frames else None
    return Outcome(run_dir, summary, identifier, len(recorded), frames, frame_s)


def _write_dataset(
    task: Task,
    name: str,
    spec: RunSpec,
    person: RemotePersonConfig,
    budget: Budget,
    episodes: list,
    compliance: dict | None,
    curve: list[dict],
    datasets: Path,
    interrupted: str | None = None,
) -> str:
    identifier = dataset_id(task.name, name)
    steps = sum(len(episode.actions) for episode in episodes)
    judged_by = {"model": "simulated", "rule": person.rule, "threshold": person.threshold}
    metadata = {
        "description": (
            f"{spec.algorithm_config['algo']} with a person ({person.name}, {person.device}, "
            f"{person.rate_hz:g} Hz) on {task.name}, seed {spec.seed}, {steps} steps"
            + (f" (interrupted: {interrupted})" if interrupted else "")
        ),
        "task": task.name,
        "name": name,
        "algorithm": spec.algorithm_config,
        "human": judged_by,  # the rule that judged the steps: what a recorded human reads
        "person": {
            "name": person.name,
            "device": person.device,
            "rate_hz": person.rate_hz,
            "started": person.started,
        },
        "run_id": spec.run_id,
        "seed": spec.seed,
        "budget": budget.recorded(),
        "compliance": compliance,
        "curve": curve,
        "interrupted": interrupted,
        "packages": package_versions(),
        "benchsuite": __version__,
    }
    write_dataset(identifier, episodes, env_spec(task, budget.horizon), metadata, datasets)
    return identifier
