"""``quadtrack plot``: re-draw the responses of a file saved by ``run --save``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``plot`` command to the ``quadtrack`` parser."""
    plot = commands.add_parser(
        "plot",
        help="re-draw the responses of a file saved by 'run --save'",
        description="Draw STEM_responses and STEM_inputs (PNG and SVG). When the runs follow a "
        "path (their reference's horizontal speed exceeds 1 mm/s on at least a quarter of the "
        "samples: a helix, a figure-8, waypoints; not a step in x or y), also the 3-D path "
        "(STEM_path3d), its top and side views (STEM_path_views) and the 3-D position error "
        "against time with the first 3 s shaded as transient (STEM_position_error).",
    )
    plot.add_argument("file", help="a .npz file written by 'quadtrack run --save'")
    plot.add_argument("--out", metavar="STEM",
                      help="output path stem (default: the file's, beside it)")  # fmt: skip
    plot.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack.report.figures import (
        figure_title,
        plot_inputs,
        plot_responses,
        untracked_signals,
    )
    from quadtrack.scenarios import match_builtin
    from quadtrack.storage import load

    results = load(args.file)
    stem = Path(args.out) if args.out else Path(args.file).with_suffix("")
    check_writable(stem.parent, f"--out {args.out}" if args.out else f"the folder of {args.file}")
    scenario = match_builtin(results)
    title = figure_title(results, scenario, Path(args.file).name)
    params = scenario.params if scenario is not None else None
    written = plot_responses(
        results, stem.with_name(stem.name + "_responses"), title=title,
        untracked=untracked_signals(results, scenario),
    )  # fmt: skip
    written += plot_inputs(
        results, stem.with_name(stem.name + "_inputs"), title=title, params=params
    )
    from quadtrack.report.paths import plot_path_figures

    written += plot_path_figures(results, stem, title=title)
    for path in written:
        print(path.resolve())
    return 0
