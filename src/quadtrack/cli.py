"""Command-line interface: argument parsing and printing only; the work is in the library."""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import quadtrack
from quadtrack.errors import ConfigurationError, MissingExtraError, QuadtrackError
from quadtrack.io import check_writable


def _writable_file(path: str, argument: str) -> None:
    """Refuse an output file whose folder cannot be written, before any work is done."""
    check_writable(Path(path).parent, f"{argument} {path}")


def _demo(args: argparse.Namespace) -> int:
    check_writable(args.out, f"--out {args.out}")
    from quadtrack.demo import run_demo

    out = run_demo(Path(args.out))
    print(f"wrote {len(out.files)} files to {out.directory.resolve()}")
    for line in out.summary:
        print(f"  {line}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    check_writable(args.out, f"--out {args.out}")
    from quadtrack.report.reproduce import reproduce, summary_lines

    def progress(message: str) -> None:
        print(f"running {message} ...", file=sys.stderr, flush=True)

    rep = reproduce(Path(args.out), progress=progress)
    for line in summary_lines(rep):
        print(line)
    print(f"wrote {len(rep.files)} files to {rep.directory.resolve()}")
    print(f"report: {(rep.directory / 'report.html').resolve()}")
    return 0


def _warmup(args: argparse.Namespace) -> int:
    from quadtrack import warmup

    done = warmup.warm(everything=args.all)
    for label, seconds in done:
        print(f"{seconds:6.1f} s  {label}")
    print(f"{len(done)} kernels ready in {warmup.cache_folder()}")
    return 0


def _list(args: argparse.Namespace) -> int:
    from quadtrack import scenarios

    width = max(len(name) for name in scenarios.BUILTIN)
    for name in scenarios.BUILTIN:
        print(f"{name:<{width}}  {scenarios.builtin_title(name)}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from quadtrack.scenarios import builtins

    text = builtins.template_text() if args.template else builtins.builtin_text(args.name)
    print(text, end="")
    return 0


def _progress_bar(total_label: str, quiet: bool, extra: str) -> Any:
    """A tqdm progress callback ``(done, total)`` on stderr, or None when quiet; tqdm comes
    with the ``extra`` the command needs."""
    if quiet:
        return None
    from quadtrack._extras import require

    tqdm = require("tqdm", extra).tqdm
    bar: list[Any] = []

    def update(done: int, total: int) -> None:
        if not bar:
            bar.append(tqdm(total=total, unit=total_label, file=sys.stderr, dynamic_ncols=True))
        bar[0].n = done
        bar[0].refresh()
        if done >= total:
            bar[0].close()

    return update


def _montecarlo(args: argparse.Namespace) -> int:
    from quadtrack import montecarlo, scenarios

    scenario = scenarios.load(args.scenario)
    out = Path(args.out or f"quadtrack-mc-{scenario.name}")
    check_writable(out, f"--out {out}")
    chosen = tuple(args.controllers.split(",")) if args.controllers else None
    try:
        campaign = montecarlo.run_campaign(
            scenario, out, n=args.n, controllers=chosen, seed=args.seed, chunk=args.chunk,
            scheduler=args.scheduler, progress=_progress_bar("run", args.json, "mc"),
        )  # fmt: skip
    except KeyboardInterrupt:
        print(
            f"quadtrack: interrupted; finished chunks are kept in {out.resolve()}; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    if args.json:
        print(json.dumps(campaign.summary, indent=2, allow_nan=False))
        return 0
    for key, entry in campaign.summary.items():
        counts = ", ".join(f"{k} {v}" for k, v in entry["status"].items() if v)
        print(f"{key}: success {100 * entry['success_rate']:.2f} % of {entry['runs']} ({counts})")
        for finding in entry["systematic"]:
            print(f"  systematic: {finding['text']}")
    print(f"chunks: {campaign.chunks_run} run, {campaign.chunks_reused} reused")
    print(f"wrote {out.resolve()}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    from quadtrack import scenarios, tuning

    scenario = scenarios.load(args.scenario)
    out = Path(args.out or f"quadtrack-tune-{scenario.name}-{args.controller}")
    check_writable(out, f"--out {out}")
    constraints = tuple(args.constraint or ())
    try:
        found = tuning.tune(
            scenario, args.controller, out, trials=args.trials, objective=args.objective,
            constraints=constraints, sampler=args.sampler, storage=args.storage, seed=args.seed,
            progress=_progress_bar("trial", args.json, "tune"),
        )  # fmt: skip
    except KeyboardInterrupt:
        print(
            f"quadtrack: interrupted; finished trials are kept in the study ({out.resolve()}); "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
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


def _names(text: str | None) -> list[str] | None:
    """A comma-separated list of names (empty items dropped), or None if not given."""
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


def _compare(args: argparse.Namespace) -> int:
    from quadtrack import compare, scenarios

    search = {"--trials-per-dimension": args.trials_per_dimension,
              "--objective": args.objective, "--sampler": args.sampler}  # fmt: skip
    given = [flag for flag, value in search.items() if value is not None]
    if given and not args.tuned:
        raise compare.ConfigurationError(
            f"{', '.join(given)}: the tuning budget applies to --tuned only; add --tuned"
        )
    names = _names(args.scenarios)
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
    controllers = _names(args.controllers)
    try:
        progress = _progress_bar("cell", args.json, "mc" if args.montecarlo else "tune")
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
        print(
            f"quadtrack: interrupted; finished cells are kept in {out.resolve()}; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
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


def _run(args: argparse.Namespace) -> int:
    from quadtrack import scenarios

    scenario = scenarios.load(args.scenario)  # first: a bad file is refused at once
    if args.plant:
        scenario = scenarios.on_plant(scenario, args.plant)
    from quadtrack.metrics import tracking_metrics

    if args.save:
        _writable_file(args.save, "--save")
    names = _controllers(args.controllers, scenario.controllers)  # refused before any work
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
    for key, entry in report.items():
        print(f"{key}: {entry['status']}")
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


def _controllers(text: str | None, default: tuple[str, ...]) -> tuple[str, ...]:
    """The controllers of ``--controllers`` (``default`` if not given), each a known name."""
    from quadtrack.controllers import REGISTRY

    names = _names(text)
    if names is None:
        return default
    if not names:
        raise ConfigurationError("--controllers: give at least one controller name")
    for name in names:
        if name not in REGISTRY:
            raise ConfigurationError(f"unknown controller {name!r}; allowed: {', '.join(REGISTRY)}")
    return tuple(dict.fromkeys(names))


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


def _plot(args: argparse.Namespace) -> int:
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


def _animate(args: argparse.Namespace) -> int:
    from quadtrack.report import animation
    from quadtrack.report.figures import figure_title, vehicle_of
    from quadtrack.scenarios import match_builtin
    from quadtrack.storage import load

    out = Path(args.out)
    animation.check_options(out, args.fps, args.speed, f"--out {args.out}")
    results = load(args.file)
    label, result = animation.choose_run(results, args.run, args.file)
    _writable_file(args.out, "--out")
    scenario = match_builtin({label: result})
    vehicle = vehicle_of(result) or (scenario.params if scenario is not None else None)
    title = f"{figure_title({label: result}, scenario, Path(args.file).name)}\n{label}"
    written = animation.animate(
        result, out, fps=args.fps, speed=args.speed, name=label, title=title,
        arm_length=None if vehicle is None else vehicle.l,
    )  # fmt: skip
    for path in written:
        print(path.resolve())
    return 0


def _export(args: argparse.Namespace) -> int:
    from quadtrack.storage import export_csv, load

    results = load(args.file)
    check_writable(args.csv, f"--csv {args.csv}")
    for path in export_csv(results, args.csv):
        print(path.resolve())
    return 0


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit code 2.

    ``epilog_factory``, when set, makes the epilog when the help is printed: text that needs
    heavy imports to generate costs nothing to the commands that do not print it.
    """

    epilog_factory: Callable[[], str] | None = None

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def format_help(self) -> str:
        if self.epilog_factory is not None:
            self.epilog = self.epilog_factory()
        return super().format_help()


def _tune_epilog() -> str:
    """The tune command's list of what each controller exposes, from the gains dataclasses
    (importing them imports NumPy: only ``tune --help`` pays for it)."""
    from quadtrack.tuning import describe_spaces

    return (
        "tuned gains, per controller (searched log-uniform; a gain that is 0 by default is "
        "left alone;\na scenario's [tune.NAME] table sets other bounds):\n" + describe_spaces()
    )


def build_parser() -> argparse.ArgumentParser:
    """The ``quadtrack`` argument parser."""
    parser = _Parser(
        prog="quadtrack",
        description="Design, simulate and compare quadrotor flight controllers.",
    )
    parser.add_argument("--version", action="version", version=f"quadtrack {quadtrack.__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    demo = commands.add_parser("demo", help="hover and step responses of the built-in controllers")
    demo.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    demo.set_defaults(handler=_demo)
    rep = commands.add_parser(
        "reproduce", help="the paper's four scenarios, Table 2, figures and report"
    )
    rep.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    rep.set_defaults(handler=_reproduce)
    warm = commands.add_parser(
        "warmup",
        help="compile the built-in kernels once per machine (later commands start at once)",
    )
    warm.add_argument("--all", action="store_true",
                      help="also every law with every integrator and control mode")  # fmt: skip
    warm.set_defaults(handler=_warmup)
    lst = commands.add_parser("list", help="list the built-in scenarios")
    lst.set_defaults(handler=_list)
    show = commands.add_parser(
        "show", help="print a built-in scenario file, or the commented template (to copy)"
    )
    shown = show.add_mutually_exclusive_group(required=True)  # exactly one of the two
    shown.add_argument("name", nargs="?", help="built-in scenario name (see quadtrack list)")
    shown.add_argument("--template", action="store_true",
                       help="a template listing every key with its default, commented")  # fmt: skip
    show.set_defaults(handler=_show)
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
    run.set_defaults(handler=_run)
    mc = commands.add_parser(
        "montecarlo", help="robustness campaign: perturbed vehicles, states, disturbances"
    )
    mc.add_argument("scenario", help="a scenario TOML file, or a built-in name (quadtrack list)")
    mc.add_argument("-n", type=int, help="number of runs (default: the file's montecarlo.runs)")
    mc.add_argument("--controllers", help="comma-separated controllers (default: the file's)")
    mc.add_argument("--seed", type=int, help="campaign seed (default: the file's seed)")
    mc.add_argument("--chunk", type=int, help="runs per chunk file (default: montecarlo.chunk)")
    mc.add_argument("--out", help="campaign folder (default: quadtrack-mc-NAME)")
    mc.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    mc.add_argument("--json", action="store_true", help="print the summary as JSON, no progress")
    mc.set_defaults(handler=_montecarlo)
    from quadtrack.objectives import CONSTRAINTS, OBJECTIVES, SAMPLERS

    tn = commands.add_parser(
        "tune", help="search a controller's gains with Optuna",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    tn.epilog_factory = _tune_epilog  # type: ignore[attr-defined]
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
    tn.set_defaults(handler=_tune)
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
        help="trials of each --tuned search per gain it searches (default 3: a controller with "
             "19 gains gets 57 trials, one with 8 gets 24)",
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
    cmp.set_defaults(handler=_compare)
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
    plot.set_defaults(handler=_plot)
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
    anim.set_defaults(handler=_animate)
    export = commands.add_parser(
        "export", help="write the time series of a file saved by 'run --save' as CSV"
    )
    export.add_argument("file", help="a .npz file written by 'quadtrack run --save'")
    export.add_argument(
        "--csv", required=True, metavar="DIR", help="folder for one CSV file per run (SI units)"
    )
    export.set_defaults(handler=_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``quadtrack`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        code: int = args.handler(args)
    except QuadtrackError as error:
        if args.debug:
            raise
        print(f"quadtrack: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "quadtrack: interrupted; the files already written are complete; run the same "
            "command again to finish",
            file=sys.stderr,
        )
        return 130
    except Exception:
        traceback.print_exc()
        print("quadtrack: internal error (a bug in quadtrack): please report it with the "
              "traceback above", file=sys.stderr)  # fmt: skip
        return 1
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
