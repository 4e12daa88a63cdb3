"""The `benchsuite` command: parses arguments, calls the modules, prints with rich. One module
per group of commands (catalog, runs, reports, studies, humans, datasets), each with its
parsers (`add_*`) and its `cmd_*` functions; the flags they share in flags, what they print
alike in render.

Exit codes: 0 success; 1 some runs failed; 2 bad input (no traceback unless --debug).
"""

import argparse
import multiprocessing
import os
import signal
import traceback

from benchsuite.cli import catalog, datasets, humans, reports, runs, studies, teleop
from benchsuite.cli.flags import HelpFormatter
from benchsuite.cli.render import errors
from benchsuite.errors import BadInput

DESCRIPTION = """\
benchsuite: which way of learning from a human who steps in (PVP, PVP with reweighted
human:agent data, behaviour cloning, HG-DAgger, Sirius) gives the best policy, for how much
human effort and how safely, with simulated humans of known error and miss rates, on
Meta-World and MetaDrive tasks.

A first look (about a minute):   benchsuite run suites/smoke.yaml
                                 benchsuite report results/smoke
What can be combined:            benchsuite list, benchsuite list NAME
Help on a command:               benchsuite COMMAND --help"""

EPILOG = "Exit codes: 0 done; 1 some runs failed; 2 bad input; 130 interrupted."


def build_parser() -> argparse.ArgumentParser:
    """Every command's parser, in the order the help lists them (the first steps first)."""
    parser = argparse.ArgumentParser(
        prog="benchsuite",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"benchsuite {_version()}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of bad input")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (
        catalog.add_list,
        runs.add_run,
        reports.add_report,
        reports.add_seeds,
        reports.add_evaluation_size,
        runs.add_validate,
        runs.add_evaluate,
        runs.add_train,
        studies.add_study,
        humans.add_human,
        datasets.add_collect,
        datasets.add_dataset,
        teleop.add_teleop,
        catalog.add_experts,
        runs.add_perf,
    ):
        add(commands)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("benchsuite")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "(not installed)"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _interrupt)
    try:
        if "MUJOCO_GL" in os.environ:  # MuJoCo's import fails on a value it does not know
            from benchsuite.video import check_gl_variable

            check_gl_variable()
        return args.handler(args)
    except BadInput as error:
        if args.debug:
            traceback.print_exc()
        errors.print(f"[bold red]error:[/] {error}", highlight=False)
        return 2
    except KeyboardInterrupt:
        errors.print(
            "interrupted: the finished runs are kept; the runs in flight are left pending "
            "(the same command resumes them)",
            highlight=False,
        )
        return 130


def _interrupt(signum, frame) -> None:
    """Ctrl-C, or SIGTERM (what `timeout` and cluster schedulers send): the processes this
    command started (workers, the progress queue's manager) are killed first, so that nothing
    outlives the command and no with-block waits for a run to finish; the runs in flight write
    no summary and stay pending."""
    for child in multiprocessing.active_children():
        child.kill()
    raise KeyboardInterrupt
