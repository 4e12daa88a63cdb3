"""`teleop`: a real person in the loop, through the browser (benchsuite.teleop)."""

import argparse
import logging
import sys
import time
from pathlib import Path

from benchsuite.cli.flags import (
    command,
    horizon_flag,
    parse_mapping,
    positive_float,
    positive_int,
    results_flag,
    seed_flag,
)
from benchsuite.cli.render import console, errors
from benchsuite.registry import TASKS


def add_teleop(commands) -> None:
    parser = command(
        commands,
        "teleop",
        "a person in the loop through the browser: the agent acts, the person takes over by "
        "holding a key and steers; a run folder and a dataset of their interventions "
        "(docs/teleop.md)",
    )
    parser.add_argument("--task", required=True, help="a Meta-World task, e.g. reach-v3")
    parser.add_argument(
        "--algorithm",
        default="{algo: hg_dagger}",
        help="the learner's config as a YAML mapping; it learns between steps, as in training",
    )
    parser.add_argument("--human-name", default="person", help="who the person is (recorded)")
    parser.add_argument(
        "--input",
        choices=("keyboard", "gamepad"),
        default="keyboard",
        help="what the person steers with (recorded as the person's device)",
    )
    parser.add_argument("--rate", type=positive_float, default=10.0, help="env steps per second")
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address to serve on; another than 127.0.0.1 requires the printed URL's token",
    )
    parser.add_argument("--port", type=int, default=8765, help="the port (0: any free one)")
    parser.add_argument("--env-steps", type=positive_int, default=1000, help="env steps in all")
    parser.add_argument(
        "--eval-episodes",
        type=positive_int,
        default=5,
        help="fixed goals the agent plays alone at the start and the end",
    )
    parser.add_argument(
        "--human-steps", type=positive_int, help="cap on the person's steps (default: none)"
    )
    parser.add_argument(
        "--camera",
        action="store_true",
        help="camera frames of the scene on the page too, rendered offscreen in a thread of "
        "their own, as fast as the machine renders (the steps keep their rate; needs EGL or "
        "OSMesa, docs/video.md)",
    )
    parser.add_argument(
        "--camera-size",
        default="320x240",
        metavar="WxH",
        help="the camera frames' size in pixels (even, at least 64x48)",
    )
    horizon_flag(parser)
    seed_flag(parser)
    results_flag(parser, "the results folder (run in DIR/teleop, dataset in DIR/datasets)")
    parser.add_argument(
        "--name",
        help="the dataset's NAME-vN (default: teleop-PERSON-vN, the first free N)",
    )
    parser.set_defaults(handler=cmd_teleop)


def cmd_teleop(args: argparse.Namespace) -> int:
    from benchsuite.algorithms import validate_algorithm
    from benchsuite.datasets.store import dataset_id, datasets_root, first_free_name
    from benchsuite.errors import BadInput
    from benchsuite.located import validate
    from benchsuite.teleop.bridge import Bridge
    from benchsuite.teleop.loop import check, session_budget, teleop
    from benchsuite.teleop.person import RemotePersonConfig
    from benchsuite.teleop.server import PageServer

    task = TASKS.get(args.task)
    algorithm_config = validate_algorithm(
        parse_mapping(args.algorithm, "--algorithm"), "--algorithm"
    )
    person = validate(
        RemotePersonConfig,
        {
            "name": args.human_name,
            "device": args.input,
            "rate_hz": args.rate,
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        },
        "--human-name/--input/--rate",
    )
    budget = session_budget(args.env_steps, args.eval_episodes, args.human_steps, args.horizon)
    results = Path(args.results)
    datasets = datasets_root(results)
    name = args.name or first_free_name(task.name, f"teleop-{person.name}", datasets)
    check(task, algorithm_config, name, datasets)
    camera_size = None
    if args.camera:
        from benchsuite.video import parse_size, use_backend

        try:
            camera_size = parse_size(args.camera_size)
        except BadInput as error:
            raise BadInput(f"--camera-size: {error}") from None
        use_backend()
    if not 0 <= args.port <= 65535:
        raise BadInput(f"--port: a port in 0..65535, got {args.port}")
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(message)s")
    env = task.make_env(args.seed, args.horizon)
    bridge = Bridge(env.action_space.shape[0])
    env.close()
    server = PageServer(bridge, args.host, args.port)
    try:
        address = server.start()
    except OSError as error:
        raise BadInput(f"cannot serve on {args.host}:{args.port}: {error.strerror}") from None
    if address.token:
        console.print(
            f"serving on {args.host}, not only this machine: the URL carries the session's "
            "token, and requests without it are refused",
            highlight=False,
        )
    console.print(f"open {address.url} (the run starts when the page is open)", highlight=False)
    sys.stdout.flush()
    try:
        outcome = teleop(
            task,
            algorithm_config,
            person,
            budget,
            args.seed,
            bridge,
            results,
            datasets,
            name,
            sys.argv,
            camera_size=camera_size,
        )
    except KeyboardInterrupt:
        errors.print(
            f"interrupted: the run is marked failed in {results / 'teleop'}; the finished "
            f"episodes, if any, are the dataset {dataset_id(task.name, name)} in {datasets}",
            highlight=False,
        )
        return 130
    finally:
        server.stop()
    console.print(f"run {outcome.summary.run_id}: {outcome.run_dir}", highlight=False)
    if camera_size is not None:
        cost = f", {outcome.frame_s:.2f} s each to render" if outcome.frame_s else ""
        console.print(f"camera: {outcome.frames} frames{cost}", highlight=False)
    if outcome.dataset:
        console.print(
            f"dataset {outcome.dataset} ({outcome.episodes} episodes) in {datasets}",
            highlight=False,
        )
    else:
        console.print("no episode finished: no dataset written", highlight=False)
    return 0
