"""``quadtrack sweep``: a scenario over a grid of its keys' values, or a built-in study by name."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from quadtrack.cli.common import interrupted, split_names
from quadtrack.errors import ConfigurationError
from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``sweep`` command to the ``quadtrack`` parser."""
    sweep = commands.add_parser(
        "sweep", help="one scenario over a grid of values of its keys: metrics against the value"
    )
    sweep.add_argument("scenario", metavar="SCENARIO",
                       help="a scenario TOML file, a built-in name (quadtrack list), or a "
                            "built-in study (listed below)")  # fmt: skip
    sweep.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUES", dest="sets",
        help="a dotted scenario key and its values: V1,V2,... (TOML values; bare words are "
             "strings) or START:STOP:STEP (STOP included where it falls on the grid); several "
             "--set sweep their product",
    )  # fmt: skip
    sweep.add_argument("--controllers", metavar="LIST",
                       help="comma-separated controllers (default: the scenario's)")  # fmt: skip
    sweep.add_argument(
        "--montecarlo",
        type=int,
        metavar="N",
        help="also N perturbed runs per cell: success rate, 95th percentile",
    )
    sweep.add_argument(
        "--tuned",
        action="store_true",
        help="also tune each controller at each point by the same search",
    )
    sweep.add_argument("--against", choices=("value", "peak-speed"),
                       help="x axis of the figures: the first --set key's value (default) or "
                            "the path's peak speed")  # fmt: skip
    sweep.add_argument("--out", help="output folder; the same folder resumes "
                                     "(default: quadtrack-sweep-NAME)")  # fmt: skip
    sweep.add_argument("--json", action="store_true", help="print sweep.json, no progress bar")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.epilog_factory = _studies_text
    sweep.set_defaults(handler=handle)


def _studies_text() -> str:
    from quadtrack.sweep.studies import STUDIES

    lines = [f"{name}: {study.about}" for name, study in STUDIES.items()]
    return "built-in studies: " + "; ".join(lines)


def cells_bar(quiet: bool) -> Callable[[int, int, int], None] | None:
    """A tqdm bar on stderr of cells done, cells read back and the time left, as a callback
    ``(done, total, read_back)``; None when ``quiet``, when stderr is no terminal, or without
    tqdm (it comes with the ``mc`` and ``tune`` extras).

    The time left is the cells still to do at the time each computed cell took so far: a
    cell read back costs next to nothing, so counting it in the rate (as tqdm's own estimate
    would) makes a resumed sweep look almost done.
    """
    if quiet or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    bar: list[Any] = []
    started = time.perf_counter()

    def update(done: int, total: int, read_back: int) -> None:
        if not bar:
            bar.append(
                tqdm(
                    total=total,
                    unit="cell",
                    file=sys.stderr,
                    dynamic_ncols=True,
                    bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]",
                )
            )
        computed = done - read_back
        left = "?"
        if computed:
            seconds = (total - done) * (time.perf_counter() - started) / computed
            left = tqdm.format_interval(seconds)
        bar[0].n = done
        bar[0].set_postfix_str(f"{read_back} read back, {left} left", refresh=False)
        bar[0].refresh()
        if done >= total:
            bar[0].close()

    return update


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import sweep
    from quadtrack.sweep.studies import STUDIES

    study = STUDIES.get(args.scenario)
    if study is not None and args.sets:
        raise ConfigurationError(
            f"--set: {args.scenario} is a study, which sets its own keys; sweep its scenario "
            f"instead: quadtrack sweep {study.scenario} --set …"
        )
    if study is None and not args.sets:
        raise ConfigurationError(
            f"--set: give at least one KEY=VALUES to sweep, or name a study: {', '.join(STUDIES)}"
        )
    axes = [sweep.Axis.parse(text) for text in (study.sets if study else args.sets)]
    controllers = split_names(args.controllers)
    if controllers == []:
        raise ConfigurationError("--controllers: give at least one controller name")
    montecarlo, against = args.montecarlo, args.against or "value"
    chosen = None if controllers is None else tuple(controllers)
    if study is not None:
        chosen = chosen or study.controllers
        montecarlo = study.montecarlo if montecarlo is None else montecarlo
        against = args.against or study.against
    out = Path(args.out or f"quadtrack-sweep-{Path(args.scenario).stem}")
    check_writable(out, f"--out {out}")
    try:
        found = sweep.run(
            study.scenario if study else args.scenario, axes, out,
            name=args.scenario if study else None, controllers_=chosen, tuned=args.tuned,
            montecarlo=montecarlo, against=against,
            cells_progress=cells_bar(args.quiet or args.json),
        )  # fmt: skip
    except KeyboardInterrupt:
        return interrupted("finished cells", out)
    from quadtrack.report import sweep as sweep_report

    files = sweep_report.write(found)
    if args.json:
        print((out / "sweep.json").read_text(encoding="utf-8"), end="")
        return 0
    c = found.comparison
    print(f"{len(c.cells)} cells: {c.cells_run} computed, {c.cells_reused} read back, in "
          f"{c.seconds:.1f} s")  # fmt: skip
    print(f"wrote {len(files)} files to {out.resolve()}")
    print(f"table: {(out / 'sweep.md').resolve()}")
    return 0
