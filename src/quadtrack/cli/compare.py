"""``quadtrack compare``: every controller on every scenario, a leaderboard ranked per metric."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadtrack.cli.common import interrupted, progress_bar, split_names
from quadtrack.errors import MissingExtraError
from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``compare`` command to the ``quadtrack`` parser."""
    from quadtrack.objectives import OBJECTIVES, SAMPLERS

    cmp = commands.add_parser(
        "compare", help="every controller on every scenario: a leaderboard ranked per metric"
    )
    cmp.add_argument("--scenarios", metavar="LIST",
                     help="comma-separated scenario files or built-in names "
                          "(default: every built-in scenario, see 'quadtrack list')")  # fmt: skip
    cmp.add_argument(
        "--controllers",
        metavar="LIST",
        help="comma-separated controllers (default: every registered one)",
    )
    cmp.add_argument(
        "--tuned",
        action="store_true",
        help="also tune each controller on each scenario by the same search",
    )
    cmp.add_argument(
        "--trials-per-dimension", type=int, metavar="N",
        help="trials of each --tuned search per gain it searches (default 3: smc-bs's 21 gains "
             "get 63 trials, geometric's 8 get 24)",
    )  # fmt: skip
    cmp.add_argument(
        "--objective",
        choices=OBJECTIVES,
        help="objective of the --tuned search on step scenarios (default settling+overshoot; "
        "a scenario with a [path] is tuned on tracking)",
    )
    cmp.add_argument("--sampler", choices=SAMPLERS, help="sampler of --tuned (default tpe)")
    cmp.add_argument("--seed", type=int, default=0, help="sampler seed of --tuned (default 0)")
    cmp.add_argument(
        "--montecarlo",
        type=int,
        metavar="N",
        help="also N perturbed runs per cell: success rate, 95th percentile",
    )
    cmp.add_argument(
        "--out",
        default="quadtrack-compare",
        help="output folder; the same folder resumes (default: %(default)s)",
    )
    cmp.add_argument("--json", action="store_true", help="print the leaderboard as JSON")
    cmp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import compare, scenarios

    search = {"--trials-per-dimension": args.trials_per_dimension,
              "--objective": args.objective, "--sampler": args.sampler}  # fmt: skip
    given = [flag for flag, value in search.items() if value is not None]
    if given and not args.tuned:
        raise compare.ConfigurationError(
            f"{', '.join(given)}: the tuning budget applies to --tuned only; add --tuned"
        )
    names = split_names(args.scenarios)
    if names == []:
        raise compare.ConfigurationError("--scenarios: give at least one scenario")
    chosen = [scenarios.load(n) for n in names or scenarios.BUILTIN]  # a bad name: refused now
    out = Path(args.out)
    check_writable(out, f"--out {out}")
    budget = compare.Budget(
        trials_per_dimension=(
            compare.TRIALS_PER_DIMENSION
            if args.trials_per_dimension is None
            else args.trials_per_dimension
        ),
        objective=args.objective or "settling+overshoot",
        sampler=args.sampler or "tpe",
        seed=args.seed,
    )
    controllers = split_names(args.controllers)
    if controllers:  # built-in names, or references to the user's own: known to every scenario
        adopted = [s.adopting(controllers) for s in chosen]
        chosen, controllers = [s for s, _ in adopted], list(adopted[0][1])
    try:
        progress = progress_bar("cell", args.json, "mc" if args.montecarlo else "tune")
    except MissingExtraError:  # tqdm comes with either extra; plain compare needs neither
        if args.tuned or args.montecarlo is not None:
            raise
        progress = None
    try:
        found = compare.compare(
            chosen, out, controllers_=None if controllers is None else tuple(controllers),
            tuned=args.tuned, budget=budget, montecarlo=args.montecarlo, progress=progress,
        )  # fmt: skip
    except KeyboardInterrupt:
        return interrupted("finished cells", out)
    from quadtrack.report import leaderboard

    files = leaderboard.write(found)
    if args.json:
        print((out / "leaderboard.json").read_text(encoding="utf-8"), end="")
        return 0
    print(f"{len(found.cells)} cells: {found.cells_run} computed, {found.cells_reused} read "
          f"back, in {found.seconds:.1f} s")  # fmt: skip
    print(f"wrote {len(files)} files to {out.resolve()}")
    print(f"leaderboard: {(out / 'leaderboard.md').resolve()}")
    return 0
