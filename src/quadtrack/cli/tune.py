"""``quadtrack tune``: search a controller's gains with Optuna."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadtrack.cli.common import controller_names, interrupted, progress_bar
from quadtrack.io import check_writable


def register(commands: Any) -> None:
    """Add the ``tune`` command to the ``quadtrack`` parser."""
    from quadtrack.objectives import CONSTRAINTS, OBJECTIVES, SAMPLERS

    tn = commands.add_parser(
        "tune", help="search a controller's gains with Optuna",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    tn.epilog_factory = _epilog  # type: ignore[attr-defined]
    tn.add_argument("scenario", help="a scenario TOML file, or a built-in name (quadtrack list)")
    tn.add_argument("--controller", required=True, help="controller to tune")
    tn.add_argument(
        "--objective", choices=OBJECTIVES,
        help="default: tracking for a scenario with a [path], else settling+overshoot",
    )  # fmt: skip
    tn.add_argument("--constraint", action="append", choices=CONSTRAINTS,
                    help="add a penalised constraint (repeatable)")  # fmt: skip
    tn.add_argument("--trials", type=int, default=100, help="trials in the study (default 100)")
    tn.add_argument("--sampler", default="tpe", choices=SAMPLERS)
    tn.add_argument("--storage", help="Optuna storage URL (default: sqlite in --out)")
    tn.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    tn.add_argument("--out", help="output folder (default: quadtrack-tune-NAME-CONTROLLER)")
    tn.add_argument("--json", action="store_true", help="print the comparison as JSON")
    tn.set_defaults(handler=handle)


def _epilog() -> str:
    """The tune command's list of what each controller exposes, from the gains dataclasses
    (importing them imports NumPy: only ``tune --help`` pays for it)."""
    from quadtrack.tuning import describe_spaces

    return (
        "tuned gains, per controller (searched log-uniform; an option that is off at 0, "
        "uniform from 0;\na scenario's [tune.NAME] table sets other bounds):\n" + describe_spaces()
    )


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import scenarios, tuning

    scenario, (name,) = controller_names(args.controller, scenario=scenarios.load(args.scenario))
    out = Path(args.out or f"quadtrack-tune-{scenario.name}-{name}")
    check_writable(out, f"--out {out}")
    constraints = tuple(args.constraint or ())
    try:
        found = tuning.tune(
            scenario, name, out, trials=args.trials, objective=args.objective,
            constraints=constraints, sampler=args.sampler, storage=args.storage, seed=args.seed,
            progress=progress_bar("trial", args.json, "tune"),
        )  # fmt: skip
    except KeyboardInterrupt:
        return interrupted("finished trials of the study", out)
    if args.json:
        print((out / "comparison.json").read_text(encoding="utf-8"), end="")
        return 0
    print(f"{found.trials} trials; objective {found.objective}: defaults "
          f"{found.default_value:.4g}, best {found.best_value:.4g}")  # fmt: skip
    if found.first_better_trial is not None:
        print(f"first better than the defaults at trial {found.first_better_trial}")
    print((out / "best_gains.toml").read_text(encoding="utf-8"), end="")
    print(f"wrote {out.resolve()}")
    return 0
