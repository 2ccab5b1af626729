"""``quadtrack run``: run a scenario file or a built-in one, or replay one Monte Carlo run."""

from __future__ import annotations

import argparse
import json
from typing import Any

from quadtrack.cli.common import (
    controller_names,
    writable_file,
)


def register(commands: Any) -> None:
    """Add the ``run`` command to the ``quadtrack`` parser."""
    run = commands.add_parser("run", help="run a scenario file (or a built-in name)")
    run.add_argument("scenario", help="a scenario TOML file, or a built-in name (quadtrack list)")
    run.add_argument("--json", action="store_true", help="print the metrics as JSON")
    run.add_argument("--plant", metavar="NAME",
                     help="simulate this plant instead of the file's: euler (the paper's model) "
                          "or rigid-body (quaternion attitude, motor lag tau_m)")  # fmt: skip
    run.add_argument("--save", metavar="FILE", help="save the time series and metadata (.npz)")
    run.add_argument(
        "--mc-run",
        type=int,
        metavar="K",
        help="replay run K of the scenario's Monte Carlo campaign, bit for bit",
    )
    run.add_argument("--seed", type=int, help="campaign seed for --mc-run (default: the file's)")
    run.add_argument("--controllers", metavar="LIST",
                     help="comma-separated controllers to run (default: the file's)")  # fmt: skip
    run.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Carry out the command; its exit code."""
    from quadtrack import scenarios

    scenario = scenarios.load(args.scenario)  # first: a bad file is refused at once
    if args.plant:
        scenario = scenarios.on_plant(scenario, args.plant)
    from quadtrack.metrics import tracking_metrics

    if args.save:
        writable_file(args.save, "--save")
    scenario, names = controller_names(args.controllers, scenario)  # refused before any work
    if args.mc_run is not None:
        return _replay(args, scenario, names)
    report: dict[str, dict[str, object]] = {}
    results = {}
    for case in scenario.cases:
        for name in names:
            result = scenario.run(name, case)
            key = scenarios.run_label(name, case.name)
            results[key] = result
            entry: dict[str, object] = {"status": result.message()}
            for kept in ("compute", "controller_events"):  # a Python controller's
                if kept in result.metadata:
                    entry[kept] = result.metadata[kept]
            # A path has tracking metrics; step metrics of a moving reference would mislead.
            if result.statuses()[0].name != "COMPLETED":
                pass
            elif scenario.is_tracking:
                settings = scenario.tracking
                entry["tracking"] = tracking_metrics(result, settings.transient, settings.tolerance)
            else:
                entry["metrics"] = scenario.step_metrics(result, name)
            report[key] = entry
    if args.save:
        from quadtrack.storage import save

        saved = save(args.save, results)
        if not args.json:
            print(f"saved {len(results)} runs to {saved.resolve()}")
    if args.json:
        print(json.dumps(report, indent=2, allow_nan=False))
        return 0
    print(scenario.vehicle_origin)
    print(scenario.ground.describe() if scenario.ground else "no ground (the file turns it off)")
    for key, entry in report.items():
        print(f"{key}: {entry['status']}")
        if "compute" in entry:
            print(f"  {_compute_line(dict(entry['compute']))}")  # type: ignore[call-overload]
        if entry.get("controller_events", {}).get("count"):  # type: ignore[attr-defined]
            print(f"  {_events_line(dict(entry['controller_events']))}")  # type: ignore[call-overload]
        if "tracking" in entry:
            m = dict(entry["tracking"])  # type: ignore[call-overload]
            rms, worst = 1e3 * m["rms_position_error_m"], 1e3 * m["max_position_error_m"]
            within, tolerance = 100 * m["time_within_tolerance"], 1e3 * m["tolerance_m"]
            print(
                f"  tracking after {m['transient_s']:g} s: RMS {rms:.3g} mm, max {worst:.3g} mm,"
                f" {within:.3g} % within {tolerance:.3g} mm"
            )
            continue
        for signal, m in dict(entry.get("metrics", {})).items():  # type: ignore[call-overload]
            for k, step in enumerate(m.get("segments", ())):
                ts = step["settling_time_s"]
                shown = "not settled" if ts is None else f"{ts:.3f} s"
                name = signal if k == 0 else ""
                print(f"  {name:<6} step at {step['from_s']:<5g} s to {step['target']:<8.4g} "
                      f"settling {shown:<12} overshoot {step['overshoot_pct']:.3g} %")  # fmt: skip
    return 0


def _compute_line(compute: dict[str, Any]) -> str:
    """A Python controller's wall time per sample, against its sample period."""
    ms = {k: 1e3 * compute[k] for k in ("median_s", "p99_s", "max_s", "period_s")}
    verdict = "within" if compute["real_time"] else "over"
    return (
        f"compute per sample: median {ms['median_s']:.3g} ms, p99 {ms['p99_s']:.3g} ms, worst "
        f"{ms['max_s']:.3g} ms ({verdict} the {ms['period_s']:.3g} ms period)"
    )


def _events_line(events: dict[str, Any]) -> str:
    """How often a Python controller fell back (an MPC's failed solves), and the first time."""
    first = events["first"][0] if events["first"] else {}
    detail = ", ".join(f"{k} {v}" for k, v in first.items() if k not in ("t", "run"))
    when = f"; the first at t = {first['t']:g} s ({detail})" if "t" in first else ""
    return f"controller events: {events['count']}{when}"


def _replay(args: argparse.Namespace, scenario: Any, names: tuple[str, ...]) -> int:
    from quadtrack import montecarlo
    from quadtrack.scenarios import run_label

    seed = scenario.seed if args.seed is None else args.seed
    replays = {  # label -> (result, campaign row)
        run_label(name, chosen.name): montecarlo.replay(
            scenario, name, args.mc_run, seed=seed, case=k
        )
        for name in names
        for k, chosen in enumerate(scenario.cases)
    }
    if args.save:
        from quadtrack.storage import save

        save(args.save, {label: result for label, (result, _) in replays.items()})
    if args.json:
        rows = {label: row for label, (_, row) in replays.items()}
        print(json.dumps(rows, indent=2, allow_nan=False))
        return 0
    for label, (result, row) in replays.items():
        print(f"{label}, run {args.mc_run} (seed {seed}): {result.message()}")
        for signal in ("roll", "pitch", "yaw", "x", "y", "z"):
            ts = row[f"{signal}_settling_time_s"]
            over = row[f"{signal}_overshoot_pct"]
            if over is not None:
                shown = "not settled" if ts is None else f"{ts:.3f} s"
                print(f"  {signal:<6} settling {shown:<12} overshoot {over:.3g} %")
    return 0
