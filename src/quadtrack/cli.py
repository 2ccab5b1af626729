"""Command-line interface: argument parsing and printing only; the work is in the library."""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

import quadtrack
from quadtrack.errors import QuadtrackError


def _demo(args: argparse.Namespace) -> int:
    from quadtrack.demo import run_demo

    out = run_demo(Path(args.out))
    print(f"wrote {len(out.files)} files to {out.directory.resolve()}")
    for line in out.summary:
        print(f"  {line}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from quadtrack.report.reproduce import reproduce, summary_lines

    def progress(message: str) -> None:
        print(f"running {message} ...", file=sys.stderr, flush=True)

    rep = reproduce(Path(args.out), progress=progress)
    for line in summary_lines(rep):
        print(line)
    print(f"wrote {len(rep.files)} files to {rep.directory.resolve()}")
    print(f"report: {(rep.directory / 'report.html').resolve()}")
    return 0


def _list(args: argparse.Namespace) -> int:
    from quadtrack import scenarios

    for name in scenarios.BUILTIN:
        print(f"{name:<4} {scenarios.load(name).title}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from quadtrack import scenarios

    print(scenarios.builtin_text(args.name), end="")
    return 0


def _run(args: argparse.Namespace) -> int:
    from quadtrack import scenarios
    from quadtrack.report.reproduce import regulation_metrics

    scenario = scenarios.load(args.scenario)
    report: dict[str, dict[str, object]] = {}
    results = {}
    for case in scenario.cases:
        for name in scenario.controllers:
            result = scenario.run(name, case)
            key = name if len(scenario.cases) == 1 else f"{name} - {case.name}"
            results[key] = result
            entry: dict[str, object] = {"status": result.message()}
            if result.statuses()[0].name == "COMPLETED":
                entry["metrics"] = regulation_metrics(result, scenario.initial_state)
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
        for signal, m in dict(entry.get("metrics", {})).items():  # type: ignore[call-overload]
            if "settling_time_s" in m:
                ts = m["settling_time_s"]
                shown = "not settled" if ts is None else f"{ts:.3f} s"
                print(f"  {signal:<6} settling {shown:<12} overshoot {m['overshoot_pct']:.3g} %")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from quadtrack.report.figures import plot_inputs, plot_responses
    from quadtrack.storage import load

    results = load(args.file)
    stem = Path(args.out) if args.out else Path(args.file).with_suffix("")
    written = plot_responses(
        results, stem.with_name(stem.name + "_responses"), title=Path(args.file).name
    )
    written += plot_inputs(
        results, stem.with_name(stem.name + "_inputs"), title=Path(args.file).name
    )
    for path in written:
        print(path.resolve())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``quadtrack`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="quadtrack",
        description="Design, simulate and compare quadrotor flight controllers.",
    )
    parser.add_argument("--version", action="version", version=f"quadtrack {quadtrack.__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="hover and step responses of the built-in controllers")
    demo.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    demo.set_defaults(handler=_demo)
    rep = commands.add_parser(
        "reproduce", help="the paper's four scenarios, Table 2, figures and report"
    )
    rep.add_argument("--out", default="quadtrack-out", help="output folder (default: %(default)s)")
    rep.set_defaults(handler=_reproduce)
    lst = commands.add_parser("list", help="list the built-in scenarios")
    lst.set_defaults(handler=_list)
    show = commands.add_parser("show", help="print a built-in scenario file (a template to copy)")
    show.add_argument("name", help="built-in scenario name (I, II, III, IV)")
    show.set_defaults(handler=_show)
    run = commands.add_parser("run", help="run a scenario file (or a built-in name)")
    run.add_argument("scenario", help="path to a scenario TOML file, or I, II, III, IV")
    run.add_argument("--json", action="store_true", help="print the metrics as JSON")
    run.add_argument("--save", metavar="FILE", help="save the time series and metadata (.npz)")
    run.set_defaults(handler=_run)
    plot = commands.add_parser("plot", help="re-draw the responses of a file saved by 'run --save'")
    plot.add_argument("file", help="a .npz file written by 'quadtrack run --save'")
    plot.add_argument("--out", help="output path stem (default: beside the file)")
    plot.set_defaults(handler=_plot)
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
        print("quadtrack: interrupted; files already written are complete", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        print("quadtrack: internal error (a bug in quadtrack): please report it with the "
              "traceback above", file=sys.stderr)  # fmt: skip
        return 1
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
