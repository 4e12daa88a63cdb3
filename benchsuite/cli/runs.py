"""`run` (a suite, in rounds of seeds where it decides comparisons), `validate`, `train`
(one run), `evaluate` (a finished run's policy again) and `perf` (training speed)."""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from rich.table import Table

from benchsuite.cli.datasets import datasets_missing, ensure_datasets
from benchsuite.cli.flags import (
    budget_flags,
    budget_of,
    command,
    device_flag,
    json_flag,
    parse_mapping,
    positive_int,
    results_flag,
    seed_flag,
    set_flag,
    tensorboard_flag,
    video_flags,
)
from benchsuite.cli.render import FIGURE_MEANINGS, console, errors, fmt
from benchsuite.devices import resolve_device
from benchsuite.errors import BadInput
from benchsuite.humans import make_human
from benchsuite.registry import TASKS


def cmd_run(args: argparse.Namespace) -> int:
    from benchsuite.config import load_suite
    from benchsuite.datasets.store import datasets_root, use_root
    from benchsuite.runner.execute import RunOptions, executor_device

    if args.address and args.executor != "ray":
        raise BadInput("--address names a Ray cluster: use it with --executor ray")
    options = RunOptions(executor_device(args.executor, args.device), args.tensorboard)
    if not args.dry_run:
        resolve_device(options.device)  # a missing GPU is an error before any run
    suite = load_suite(args.suite, args.set)
    with use_root(datasets_root(args.results)):  # for this command and its workers
        if suite.decide is None or args.dry_run:
            code = _run_suite(args, suite, options)
        else:
            code = _run_rounds(args, suite, options)
    if not args.dry_run:
        folder = Path(args.results) / suite.name
        console.print(
            f"next: benchsuite report {folder}   (its leaderboard, comparisons and plots)",
            highlight=False,
        )
    return code


def _run_rounds(args: argparse.Namespace, suite, options) -> int:
    """A suite that decides comparisons: its rounds of seeds, the verdicts after each."""

    from benchsuite.report.document import describe_correction
    from benchsuite.report.render import comparisons_table
    from benchsuite.runner.rounds import run_rounds

    results = Path(args.results).resolve() / suite.name
    first_round = True

    def one_round(round_suite) -> int:
        nonlocal first_round
        status = _run_suite(args, round_suite, options, force=args.force and first_round)
        first_round = False  # --force redoes each run once, not once per round
        return status

    def verdicts(record: dict, entries: list[dict], used: dict) -> None:
        console.print(
            f"round of {record['rounds'][-1]['seeds']} seeds: verdicts, "
            + describe_correction(used),
            highlight=False,
        )
        console.print(comparisons_table(entries, used))
        if record["stopped"]:
            console.print(record["stopped"], highlight=False)

    return run_rounds(suite, results, one_round, verdicts)


def _run_suite(args: argparse.Namespace, suite, options, force: bool | None = None) -> int:
    import os

    from benchsuite.plan import plan
    from benchsuite.report.document import describe_execution
    from benchsuite.report.runs import conflicts_with_folder
    from benchsuite.runner.display import execute_shown
    from benchsuite.runner.execute import log_execution, to_execute

    results = Path(args.results).resolve() / suite.name
    workers = args.workers or os.cpu_count() or 1
    if args.dry_run and datasets_missing(suite):
        return 0
    if not ensure_datasets(suite, workers):
        return 1
    runs = plan(suite)
    force = args.force if force is None else force
    chosen = to_execute(runs, results, force, args.retry_failed)
    for conflict in conflicts_with_folder(runs, results):
        errors.print(
            f"[yellow]warning:[/] {results}: {conflict}; `report` will refuse to mix them "
            "(report with --suite FILE or --latest)",
            highlight=False,
        )
    if args.dry_run:
        _print_plan(suite, runs, chosen, results)
        return 0
    console.print(
        f"suite {suite.name}: {len(runs)} runs, {len(runs) - len(chosen)} already "
        f"finished, {len(chosen)} to run on {workers} workers; results in {results}"
    )
    if not chosen:
        return 0
    outcome = execute_shown(
        console, chosen, results, args.executor, workers, sys.argv, args.address, options
    )
    execution = log_execution(results, outcome, args.executor, sys.argv)
    console.print(
        f"done {outcome.count('done')}, failed {outcome.count('failed')}, "
        f"claimed by another command {outcome.count('claimed')}; " + describe_execution(execution),
        highlight=False,
    )
    for summary in outcome.summaries:
        if summary.status == "failed":
            errors.print(f"[red]failed[/] {summary.run_id}: {summary.error}")
    return 1 if outcome.count("failed") else 0


def _print_plan(suite, runs: list, chosen: list, results: Path) -> None:
    """A dry run's table: each run of the plan, its status and whether it would run."""
    from benchsuite.runner.execute import status_of

    if suite.seed_rounds is not None:
        console.print(
            f"rounds of seeds {suite.seed_rounds.counts()} until decided; the first round:"
        )
    table = Table(
        title=f"suite {suite.name}: {len(runs)} runs, {len(chosen)} to run, results in {results}"
    )
    for column in ("run", "task", "algorithm", "human", "seed", "status", "will run"):
        table.add_column(column)
    chosen_ids = {run.run_id for run in chosen}
    for run in runs:
        table.add_row(
            run.run_id,
            run.task,
            run.algorithm_label,
            run.human_label or "-",
            str(run.seed),
            status_of(results / run.run_id),
            "yes" if run.run_id in chosen_ids else "no",
        )
    console.print(table)


def cmd_validate(args: argparse.Namespace) -> int:
    from benchsuite.config import load_suite, run_count

    suite = load_suite(args.file, args.set)
    rounds = suite.seed_rounds
    seeds = f"{len(suite.seed_list)} seeds"
    if rounds is not None:
        seeds += (
            f" in the first of up to {len(rounds.counts())} rounds of seeds ({rounds.counts()})"
        )
    console.print(
        f"[green]valid[/]: suite {suite.name!r}, {run_count(suite)} runs: "
        f"{len(suite.tasks)} tasks x {len(suite.humans)} humans x {len(suite.algorithms)} "
        f"algorithms x {seeds} (an algorithm without a human runs once per "
        f"task and seed), {suite.budget.env_steps} env steps each",
        highlight=False,
    )
    for comparison in suite.comparisons():
        console.print(f"decides: {comparison.label}", highlight=False)
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from benchsuite.algorithms import validate_algorithm
    from benchsuite.training import train

    task = TASKS.get(args.task)
    algorithm = parse_mapping(args.algorithm, "--algorithm")
    human = parse_mapping(args.human, "--human") if args.human else {}
    algorithm_config = validate_algorithm(algorithm, "--algorithm")
    make_human(human, task, args.seed)  # validates before training
    budget = budget_of(args)
    device = resolve_device(args.device)
    with console.status(
        f"training {algorithm['algo']} on {task.name}, seed {args.seed}, on {device}"
    ):
        model, result = train(task, algorithm_config, human, budget, args.seed, device=device)
    if args.save:
        console.print(f"policy saved to {model.save(Path(args.save))}")
    report = {
        "task": task.name,
        "algorithm": algorithm,
        "human": human,
        "seed": args.seed,
        "device": str(device),
        "env_steps": result.env_steps,
        "wall_s": result.wall_s,
        "train_s": result.train_s,
        "time_s": result.time_s,
        "curve": [point.row() for point in result.curve],
        "compliance": result.compliance,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    table = Table(
        title=f"{algorithm['algo']} on {task.name}, seed {args.seed}: evaluation curve "
        f"({budget.eval_episodes} fixed goals, agent alone"
        + (f"; the final {budget.final_eval_episodes}" if budget.final_eval_episodes else "")
        + ")"
    )
    rows = [point.row() for point in result.curve]
    columns = [key for key in rows[0] if key != "train_s"]
    for column in columns:
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(*(fmt(row[key]) for key in columns))
    console.print(table)
    if result.compliance:
        console.print(
            ", ".join(
                f"{key} {fmt(result.compliance[key])}"
                for key in FIGURE_MEANINGS
                if key in result.compliance
            )
        )
    console.print(
        f"{result.env_steps} env steps in {result.wall_s:.0f} s "
        f"({result.env_steps / result.train_s:.0f} env-steps/s of training): "
        + ", ".join(f"{part} {seconds:.1f} s" for part, seconds in result.time_s.items())
    )
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from benchsuite.records import read_summary
    from benchsuite.saved import (
        evaluate_saved,
        evaluation_record,
        plays_until_success,
        read_spec,
    )

    run_dir = Path(args.run)
    if args.video:
        return _evaluate_video(args, run_dir)
    episodes, seconds = evaluate_saved(run_dir, args.episodes, args.until_success, args.goals)
    until_success = plays_until_success(read_spec(run_dir).budget, args.until_success)
    recorded = read_summary(run_dir)
    final_success = recorded.final_success if recorded else None
    report = evaluation_record(run_dir, episodes, seconds, args.goals, until_success, final_success)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    where = "fixed goals" if args.goals == "fixed" else "first training goals"
    table = Table(title=f"{run_dir.name}: its saved policy on {len(episodes)} {where}")
    for column in ("goal", "success", "return", "steps", "steps to success"):
        table.add_column(column, justify="right")
    for goal, episode in enumerate(episodes):
        table.add_row(
            str(goal),
            "yes" if episode.success else "no",
            f"{episode.episode_return:.1f}",
            str(episode.length),
            fmt(episode.steps_to_success),
        )
    console.print(table)
    console.print(
        f"success {report['success']:.2f} (the run's final evaluation, on its fixed goals: "
        f"{fmt(report['run_final_success'])}), return {report['return']:.1f}, "
        f"{report['steps']} steps in {seconds:.1f} s",
        highlight=False,
    )
    return 0


def _evaluate_video(args: argparse.Namespace, run_dir: Path) -> int:
    """`evaluate --video`: the saved policy alone on the first goals, rendered."""
    import time

    import torch

    from benchsuite.saved import load_policy, plays_until_success, saved_goals
    from benchsuite.video import VideoFile, parse_size, record_policy, use_backend

    size = parse_size(args.video_size)
    torch.set_num_threads(1)
    algorithm, task, spec = load_policy(run_dir)
    budget = spec.budget
    goals = saved_goals(task, spec, args.video_episodes, args.goals)
    until_success = plays_until_success(budget, args.until_success)
    backend = use_backend()
    start = time.perf_counter()
    with VideoFile(Path(args.video), size) as video:
        played = record_policy(
            video,
            task,
            algorithm.act,
            goals,
            budget.horizon,
            until_success,
            args.frame_every,
        )
    seconds = time.perf_counter() - start
    report = {
        "run": str(run_dir),
        "video": args.video,
        "backend": backend,
        "frames": video.frames,
        "size": list(size),
        "seconds": seconds,
        "per_episode": [dataclasses.asdict(episode) for episode in played],
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    console.print(
        f"{args.video}: {len(played)} episodes of the policy alone on "
        f"{'fixed' if args.goals == 'fixed' else 'training'} goals, {video.frames} frames of "
        f"{size[0]}x{size[1]} ({backend}) in {seconds:.1f} s; solved "
        + ", ".join("yes" if episode.success else "no" for episode in played),
        highlight=False,
    )
    return 0


def cmd_perf(args: argparse.Namespace) -> int:

    from benchsuite.files import write_json
    from benchsuite.perf import compare

    task = TASKS.get(args.task)
    result = compare(task, args.warmup, args.steps, args.rounds, args.seed, progress=console.log)
    table = Table(
        title=f"training speed on {task.name}, {args.steps} steps after {args.warmup}, "
        f"{args.rounds} alternating rounds, 1 thread"
    )
    for column in ("learner", "env-steps/s", "rounds"):
        table.add_column(column)
    table.add_row(
        "pvp (SharedControl, default human, intervention rate "
        f"{result['pvp_intervention_rate']:.2f})",
        f"{result['pvp_steps_per_s']:.1f}",
        ", ".join(f"{r:.1f}" for r in result["pvp_rounds"]),
    )
    table.add_row(
        "stock SB3 TD3 (bare env)",
        f"{result['sb3_td3_steps_per_s']:.1f}",
        ", ".join(f"{r:.1f}" for r in result["sb3_td3_rounds"]),
    )
    console.print(table)
    interval = (
        ""
        if result["ratio_low"] is None
        else f", 95% interval [{result['ratio_low']:.2f}, {result['ratio_high']:.2f}]"
    )
    console.print(
        f"ratio pvp / sb3 td3: [bold]{result['ratio']:.2f}[/] (rounds "
        f"{result['ratio_min']:.2f} to {result['ratio_max']:.2f}{interval})",
        highlight=False,
    )
    if result["rounds_disagree"]:
        errors.print(
            "warning: the rounds' ratios differ by more than 10%: the machine's speed drifted; "
            "time again with nothing else running, or with more --rounds",
            highlight=False,
        )
    console.print(
        f"pvp: an update {result['update_ms']:.2f} ms (GEMM {result['gemm_ms']:.2f} ms: "
        f"{result['gemm_mflop']:.0f} MFLOP at {result['gemm_gflops']:.0f} GFLOPS measured here, "
        f"the rest {result['update_other_ms']:.2f} ms); per env step: env {result['env_ms']:.2f} "
        f"ms, human {result['human_ms']:.2f} ms, other {result['other_ms']:.2f} ms",
        highlight=False,
    )
    console.print(
        f"its GEMMs in the update {result['gemm_in_update_gflops']:.0f} GFLOPS, a plain sgemm "
        f"of their shapes {result['gemm_plain_gflops']:.0f} GFLOPS: "
        f"[bold]{result['gemm_share_of_plain']:.2f}[/] of it",
        highlight=False,
    )
    console.print(
        f"limit (GEMM + env + human): {result['limit_steps_per_s']:.0f} env-steps/s; pvp at "
        f"[bold]{result['fraction_of_limit']:.2f}[/] of it"
    )
    console.print(
        f"an update in float32 {result['update_float32_ms']:.2f} ms, with precision: bfloat16 "
        f"{result['update_bfloat16_ms']:.2f} ms ([bold]{result['bfloat16_speedup']:.2f}x[/])",
        highlight=False,
    )
    console.print(
        f"an update at batch 2 (its fixed cost) {result['update_floor_ms']:.2f} ms: ten seeds in "
        f"lockstep sharing it would train at most [bold]{result['lockstep_ceiling']:.2f}x[/] "
        "as fast",
        highlight=False,
    )
    write_json(Path(args.out), result)
    console.print(f"written to {args.out}")
    return 0


def add_run(commands) -> None:
    """`benchsuite run SUITE`."""
    run = command(commands, "run", "run a suite (resumable); results in RESULTS/NAME")
    run.add_argument("suite", help="a suite file, e.g. suites/smoke.yaml")
    run.add_argument(
        "--workers",
        type=positive_int,
        help="local worker processes, or Ray CPUs (default: the number of cores)",
    )
    run.add_argument(
        "--executor", choices=("local", "ray"), default="local", help="where the runs execute"
    )
    run.add_argument("--address", help="an existing Ray cluster (with --executor ray)")
    results_flag(run, "the results folder; the suite's runs go to RESULTS/NAME")
    set_flag(run)
    run.add_argument("--dry-run", action="store_true", help="print the plan, run nothing")
    run.add_argument("--force", action="store_true", help="redo every run")
    run.add_argument("--retry-failed", action="store_true", help="redo the failed runs")
    device_flag(run)
    tensorboard_flag(run)
    run.set_defaults(handler=cmd_run)


def add_validate(commands) -> None:
    """`benchsuite validate FILE`."""
    validate = command(commands, "validate", "check a suite file; exit 2 if invalid")
    validate.add_argument("file", help="a suite file")
    set_flag(validate)
    validate.set_defaults(handler=cmd_validate)


def add_evaluate(commands) -> None:
    """`benchsuite evaluate RUN`."""
    evaluation = command(
        commands, "evaluate", "a finished run's saved policy on its fixed evaluation goals again"
    )
    evaluation.add_argument("run", help="a run folder, e.g. results/bench/RUN_ID")
    evaluation.add_argument(
        "--episodes",
        type=positive_int,
        help="goals to play (default: those of the run's final evaluation)",
    )
    evaluation.add_argument(
        "--until-success",
        action=argparse.BooleanOptionalAction,
        help="end each episode at its first success (default: the run's eval_until_success)",
    )
    evaluation.add_argument(
        "--goals",
        choices=("fixed", "train"),
        default="fixed",
        help="fixed: the held-out evaluation goals every run of the task plays (the run's "
        "final success); train: the first goals of the run's training env, its own seed",
    )
    video_flags(evaluation, "--video-episodes", "episodes to render, on the first goals")
    json_flag(evaluation)
    evaluation.set_defaults(handler=cmd_evaluate)


def add_train(commands) -> None:
    """`benchsuite train`."""
    training = command(commands, "train", "train one algorithm on one task and seed")
    training.add_argument("--task", required=True, help="a task name (benchsuite list)")
    training.add_argument("--algorithm", required=True, help="a mapping, e.g. '{algo: pvp}'")
    training.add_argument(
        "--human", help="a mapping, e.g. '{epsilon: 0.05, kappa: 0.1}' (default: a perfect one)"
    )
    budget_flags(training)
    seed_flag(training)
    training.add_argument("--save", metavar="PATH", help="write the final policy to this path")
    device_flag(training)
    json_flag(training)
    training.set_defaults(handler=cmd_train)


def add_perf(commands) -> None:
    """`benchsuite perf`."""
    perf = command(commands, "perf", "training speed of PVP-TD3 against stock SB3 TD3")
    perf.add_argument("--task", default="reach-v3", help="the task both train on")
    perf.add_argument(
        "--warmup", type=positive_int, default=1000, help="env steps before the timing"
    )
    perf.add_argument("--steps", type=positive_int, default=3000, help="timed env steps per round")
    perf.add_argument(
        "--rounds", type=positive_int, default=5, help="alternating rounds of each (A B A B)"
    )
    seed_flag(perf)
    perf.add_argument("--out", default="results/perf.json", help="the JSON file written")
    perf.set_defaults(handler=cmd_perf)
