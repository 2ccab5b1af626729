"""Regenerate ``src/quadtrack/report/tuned_gains.toml``: each paper controller tuned the same way.

Every controller of the paper (SMC-BS, LQR, backstepping, PID) is tuned by
:func:`quadtrack.tuning.tune` with one search, one objective and one budget: Scenario I (the
regulation in which all six signals move), objective ``settling+overshoot``, no constraints,
TPE with seed 0, the same number of trials, starting from the controller's defaults. The file
holds the best gains and the objective of the defaults and of the best, and ``quadtrack
reproduce`` judges every claim with them beside the defaults; it never tunes by itself.

Run from the repository root: ``python scripts/tune_paper_gains.py [--trials 200]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from quadtrack import scenarios, tuning
from quadtrack.report.reproduce import PAPER_CONTROLLERS

TARGET = Path(__file__).resolve().parents[1] / "src" / "quadtrack" / "report" / "tuned_gains.toml"


def main() -> None:
    """Tune every paper controller and write the TOML file."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=TARGET)
    args = parser.parse_args()
    scenario = scenarios.load("I")
    objective = "settling+overshoot"
    lines = [
        "# Gains of each paper controller tuned by the same search; written by",
        f"# scripts/tune_paper_gains.py --trials {args.trials} --seed {args.seed} (do not edit).",
        "",
        "[search]",
        f'scenario = "{scenario.name}"',
        f'objective = "{objective}"',
        'sampler = "tpe"',
        f"trials = {args.trials}",
        f"seed = {args.seed}",
    ]
    for name in PAPER_CONTROLLERS:
        with tempfile.TemporaryDirectory() as work:
            found = tuning.tune(
                scenario, name, work, trials=args.trials, objective=objective, seed=args.seed
            )
        print(f"{name}: defaults {found.default_value:.4g}, tuned {found.best_value:.4g}")
        lines += [
            "",
            f'[objective."{name}"]',
            f"default = {found.default_value:.6g}",
            f"tuned = {found.best_value:.6g}",
            "",
            f'[gains."{name}"]',
            *(f"{k} = {tuning.toml_value(v)}" for k, v in sorted(found.best_gains.items())),
        ]
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
