"""``quadtrack animate``: animate one run of a file saved by ``run --save``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadtrack.cli.common import (
    writable_file,
)


def register(commands: Any) -> None:
    """Add the ``animate`` command to the ``quadtrack`` parser."""
    anim = commands.add_parser(
        "animate",
        help="animate one run of a file saved by 'run --save' (GIF, or MP4 with ffmpeg)",
        description="Draw the vehicle's body frame (the '+' arms from the Euler angles, rotor "
        "discs, the front rotor red, a short body-z axis) flying its path, with a fading "
        "trail and the reference path, one frame per 1/FPS s of video.",
    )
    anim.add_argument("file", help="a .npz file written by 'quadtrack run --save'")
    anim.add_argument("--out", required=True, metavar="FILE",
                      help="output file: .gif, or .mp4 where ffmpeg is installed")  # fmt: skip
    anim.add_argument(
        "--run",
        metavar="LABEL",
        help="the run to animate, e.g. 'smc-bs | nominal' (default: the first)",
    )
    anim.add_argument(
        "--fps", type=int, default=15, help="frames per second of video (default %(default)s)"
    )
    anim.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="seconds of flight per second of video (default %(default)s)",
    )
    anim.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack.report import animation
    from quadtrack.report.figures import figure_title
    from quadtrack.scenarios import match_builtin
    from quadtrack.storage import load

    out = Path(args.out)
    animation.check_options(out, args.fps, args.speed, f"--out {args.out}")
    results = load(args.file)
    label, result = animation.choose_run(results, args.run, args.file)
    writable_file(args.out, "--out")
    scenario = match_builtin({label: result})
    vehicle = result.vehicle() or (scenario.params if scenario is not None else None)
    title = f"{figure_title({label: result}, scenario, Path(args.file).name)}\n{label}"
    written = animation.animate(
        result, out, fps=args.fps, speed=args.speed, name=label, title=title,
        arm_length=None if vehicle is None else vehicle.l,
    )  # fmt: skip
    for path in written:
        print(path.resolve())
    return 0
