"""`report`: a results folder's leaderboard, comparisons and plots (made by
benchsuite.report.make), printed as a table, markdown, CSV or JSON; `seeds`: the seeds a
suite's verdicts need, planned from a pilot's runs; `evaluation-size`: how many final evaluation
episodes buy a verdict the most precision per CPU second, from a folder's saved policies."""

import argparse
import json
from pathlib import Path

from benchsuite.cli.flags import (
    command,
    json_flag,
    positive_float,
    positive_int,
    probability,
    set_flag,
)
from benchsuite.cli.render import console, errors
from benchsuite.errors import BadInput


def cmd_report(args: argparse.Namespace) -> int:
    from benchsuite.report.make import make_report

    if args.suite and args.latest:
        raise BadInput("--suite and --latest choose the runs two ways: give one of them")
    if args.set and not args.suite:
        raise BadInput("--set overrides a value of --suite FILE: give the suite too")
    if args.reference_episodes and not args.reference:
        raise BadInput("--reference-episodes sets rows beside a --reference: give one too")
    suite = None
    if args.suite:
        from benchsuite.config import load_suite

        suite = load_suite(args.suite, args.set)
    results = Path(args.results)
    written = make_report(
        results,
        suite,
        args.latest,
        args.vs or [],
        Path(args.baseline) if args.baseline else None,
        Path(args.out) if args.out else None,
        plots=not args.no_plots,
        references=[_reference(value) for value in args.reference or []],
        reference_episodes=args.reference_episodes,
        drawing=console.status,
    )
    report, out, plots = written.report, written.out, written.plots
    if out != results / "report" and not args.out:
        # stderr: --format json, csv and markdown keep stdout for the report alone
        errors.print(f"{results} is committed: the report goes to {out} (--out chooses)")
    if args.format == "markdown":
        print(written.markdown, end="")
    elif args.format == "csv":
        from benchsuite.report.render import leaderboard_csv

        print(leaderboard_csv(report["leaderboard"]), end="")
    elif args.format == "json":
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        from benchsuite.report.render import print_report

        print_report(console, report)
        console.print(
            f"written to {out}: report.md, report.json"
            + (f", {len(plots)} plots" if plots else ""),
            highlight=False,
        )
    return 0


def _reference(value: str) -> tuple[str | None, Path]:
    """`--reference ALGO=DIR` or `--reference DIR`."""
    algorithm, sep, folder = value.partition("=")
    return (algorithm or None, Path(folder)) if sep else (None, Path(value))


def add_report(commands) -> None:
    """`benchsuite report RESULTS`."""
    report = command(
        commands, "report", "the leaderboard, comparisons and plots of a results folder"
    )
    report.add_argument("results", help="a suite's results folder, e.g. results/smoke")
    report.add_argument(
        "--format",
        choices=("table", "markdown", "csv", "json"),
        default="table",
        help="what is printed (report.md and report.json are written in any case)",
    )
    report.add_argument(
        "--vs",
        action="append",
        metavar="ALGO",
        help="compare every other algorithm with ALGO (repeatable); default: the suite's decide:",
    )
    report.add_argument(
        "--baseline",
        metavar="DIR",
        help="a baseline results folder: its intervals beside the new ones",
    )
    report.add_argument(
        "--reference",
        metavar="[ALGO=]DIR",
        action="append",
        help="another code's runs of the experiment (README.md and seedN.csv curves): its "
        "curve and final success beside ALGO's (a pattern such as 'pvp4real*' matches several; "
        "default: every algorithm's), with an unpaired exact test (repeatable)",
    )
    report.add_argument(
        "--reference-episodes",
        metavar="N",
        type=positive_int,
        help="beside each --reference, also each algorithm's final success on its first N "
        "fixed goals, from its runs' kept evaluations (RUN/evaluate-M.json, M >= N, as "
        "`benchsuite evaluate RUN --episodes N --json` prints it)",
    )
    report.add_argument(
        "--out",
        metavar="OUT",
        help="where report.md, report.json and plots go (default: RESULTS/report)",
    )
    report.add_argument("--no-plots", action="store_true", help="write no plots")
    report.add_argument("--suite", metavar="FILE", help="report exactly the runs FILE plans now")
    set_flag(report)
    report.add_argument(
        "--latest", action="store_true", help="the newest config of each label, the rest dropped"
    )
    report.set_defaults(handler=cmd_report)


def cmd_seeds(args: argparse.Namespace) -> int:
    from benchsuite.config import load_suite
    from benchsuite.report.comparisons import of_suite, plan_seeds
    from benchsuite.report.render import seeds_table
    from benchsuite.report.runs import load_runs

    suite = load_suite(args.suite, args.set)
    if suite.decide is None:
        raise BadInput(f"{args.suite}: the suite decides nothing (no decide:) to plan seeds for")
    pilot = Path(args.pilot)
    runs = load_runs(pilot)
    if not runs:
        raise BadInput(f"--pilot {pilot}: no runs there")
    design = of_suite(suite)
    planned = plan_seeds([run.summary for run in runs], design, max(1, len(suite.humans)))
    if args.json:
        print(json.dumps(planned, indent=2, allow_nan=False))
        return 0
    seeds = suite.seed_rounds.max if suite.seed_rounds else len(suite.seed_list)
    console.print(seeds_table(planned, seeds))
    console.print(
        f"{suite.name}: seeds per cell for {100 * design.power:.0f}% power at the level of its "
        "last look (Holm's first step), from the pilot's paired spread (spread: the standard "
        "deviation of a pair's difference within a task); most: the seeds the suite runs",
        highlight=False,
    )
    return 0


def add_seeds(commands) -> None:
    """`benchsuite seeds SUITE --pilot DIR`."""
    seeds = command(
        commands, "seeds", "the seeds a suite's verdicts need, planned from a pilot's runs"
    )
    seeds.add_argument("suite", help="a suite with decide:, e.g. suites/bench.yaml")
    seeds.add_argument(
        "--pilot", required=True, metavar="DIR", help="a results folder of the suite's labels"
    )
    set_flag(seeds)
    seeds.add_argument("--json", action="store_true", help="print the plan as JSON")
    seeds.set_defaults(handler=cmd_seeds)


def cmd_evaluation_size(args: argparse.Namespace) -> int:
    from benchsuite.report.evaluation_size import evaluation_size
    from benchsuite.report.render import evaluation_size_table

    pairs = [_pair(value) for value in args.pair or []]
    with console.status("playing the saved policies") as status:
        rows = evaluation_size(
            Path(args.results),
            pairs,
            args.episodes,
            args.delta,
            args.level,
            args.power,
            on_play=lambda run: status.update(f"playing {run.path.name}"),
        )
    if not rows:
        raise BadInput(
            f"{args.results}: no pair of labels has two seeds on a task with both runs played: "
            "a run needs its saved policy (model.pt or model.zip) or a kept evaluate-N.json of "
            "at least --episodes goals (baselines/ hold no model files)"
        )
    if args.json:
        print(json.dumps(rows, indent=2, allow_nan=False))
        return 0
    console.print(evaluation_size_table(rows))
    console.print(
        "played: the episodes each policy played; sd: the standard deviation of a paired "
        "difference in success, per episode, between seeds, between goals and of their "
        "interaction; episodes: the final evaluation's today; best: those of the least CPU per "
        "precision (>=: the most played, more may be better); spread: over seeds, today and at "
        f"best; seeds needed: per cell, for {100 * args.power:.0f}% power at level "
        f"{args.level:g} against {args.delta:g} on the tasks split; cpu: a verdict's one-thread "
        "time at best over today's; curve: the curve's other evaluations' share of a run's "
        "time; replayed: runs whose first episodes give their final success again",
        highlight=False,
    )
    return 0


def _pair(value: str) -> tuple[str, str]:
    first, _, second = value.partition(":")
    if not (first and second):
        raise BadInput(f"--pair {value}: give two algorithm labels as A:B, e.g. pvp:hg_dagger")
    return first, second


def add_evaluation_size(commands) -> None:
    """`benchsuite evaluation-size RESULTS`."""
    sizing = command(
        commands,
        "evaluation-size",
        "how a comparison's variance splits between seeds and evaluation goals, and the final "
        "evaluation's episodes that buy a verdict the most precision per CPU second",
    )
    sizing.add_argument("results", help="a results folder with saved policies, e.g. results/bench")
    sizing.add_argument(
        "--pair",
        action="append",
        metavar="A:B",
        help="two algorithm labels to compare (repeatable; default: every pair)",
    )
    sizing.add_argument(
        "--episodes",
        type=positive_int,
        default=50,
        help="goals each saved policy plays (kept as RUN/evaluate-N.json)",
    )
    sizing.add_argument(
        "--delta", type=positive_float, default=0.1, help="the difference a verdict must detect"
    )
    sizing.add_argument(
        "--level", type=probability, default=0.05, help="the verdict's two-sided level"
    )
    sizing.add_argument(
        "--power", type=probability, default=0.8, help="the verdict's planned power"
    )
    json_flag(sizing)
    sizing.set_defaults(handler=cmd_evaluation_size)
