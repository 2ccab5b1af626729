"""What a Monte Carlo campaign's rows say: per controller and case, the summary and its files.

:func:`summarize` reduces the rows (:func:`quadtrack.montecarlo.read_rows`) to status and event
counts, the success rate, metric percentiles, the worst runs and the systematic failures, with
a sentence for each finding; :func:`write_summary` writes ``summary.json``, ``summary.md`` and
the distribution figures into the campaign's folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import quadtrack
from quadtrack.engine.result import EVENTS, Status
from quadtrack.io import write_json, write_text
from quadtrack.metrics import SIGNAL_INDEX
from quadtrack.montecarlo_store import scenario_source
from quadtrack.randomize import MOTOR_FIELDS, VEHICLE_FIELDS
from quadtrack.scenarios import builtin_title, run_label

if TYPE_CHECKING:
    import pyarrow as pa

METRICS = ("settling_time_s", "overshoot_pct", "iae", "max_abs_error")
# Summarised where the scenario flies a path (quadtrack.montecarlo.metric_columns with tracking).
TRACKING_COLUMNS = (
    "tracking_rms_position_error_m",
    "tracking_max_position_error_m",
    "tracking_rms_attitude_error_rad",
    "tracking_time_within_tolerance",
)
SIGNAL_UNITS = {"roll": "rad", "pitch": "rad", "yaw": "rad", "x": "m", "y": "m", "z": "m"}
# A signal is named a systematic failure of a controller when it misses its settling band in
# at least SYSTEMATIC_SHARE of the completed runs. Its final errors are said to have one sign
# when at least SAME_SIGN_SHARE of them do, and the drawn quantity whose values correlate best
# with the final error over the completed runs (|r| >= MIN_CORRELATION) is named as its cause:
# an offset that follows a parameter error (a heavier vehicle settling lower) shows up there.
SYSTEMATIC_SHARE = 0.1
SAME_SIGN_SHARE = 0.9
MIN_CORRELATION = 0.5


def _finite(values: np.ndarray) -> np.ndarray:
    return np.asarray(values[np.isfinite(values)])


def _unsettled(data: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    """Per signal that moves (it has an overshoot in some run): which completed runs of
    ``rows`` never settled in its band."""
    completed = data["status"][rows] == "completed"
    out = {}
    for signal in SIGNAL_INDEX:
        if np.isfinite(data[f"{signal}_overshoot_pct"][rows].astype(float)).any():
            times = data[f"{signal}_settling_time_s"][rows].astype(float)
            out[signal] = completed & ~np.isfinite(times)
    return out


def _run_text(entry: dict[str, Any]) -> str:
    """One line on one run of the summary's ``worst`` list."""
    head = f"run {entry['run']}: {entry['status']}"
    if entry["status"] != "completed":
        return f"{head} at t = {entry['t_end_s']:g} s"
    if entry.get("max_position_error_m") is not None:
        return f"{head}, at most {entry['max_position_error_m']:.3g} m off the path"
    if not entry["unsettled"]:
        return (
            f"{head}, every signal settled (settling times sum to {entry['settling_sum_s']:.3g} s)"
        )
    missed = ", ".join(
        f"{signal} (final error {error:+.3g} {SIGNAL_UNITS[signal]})"
        for signal, error in entry["unsettled"].items()
    )
    return f"{head}; not settled: {missed}"


def _drivers(data: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    """The drawn quantities of ``rows`` that vary from run to run, by name."""
    out = {}
    for name in (*VEHICLE_FIELDS, *MOTOR_FIELDS, "measurement_delay"):
        if name in data:  # campaigns written before the motors' columns lack them
            out[name] = data[name][rows].astype(float)
    for name in quadtrack.dynamics.STATE_NAMES:
        out[f"initial {name}"] = data[f"x0_{name}"][rows].astype(float)
    return {name: values for name, values in out.items() if np.ptp(values) > 0}


def _systematic(
    data: dict[str, np.ndarray], rows: np.ndarray, unsettled: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """The signals a controller misses in a large share of runs, and what the numbers say
    about why (see :data:`SYSTEMATIC_SHARE`)."""
    completed = data["status"][rows] == "completed"
    drivers = _drivers(data, rows)
    found = []
    for signal, missed in unsettled.items():
        share = float(missed.sum() / max(completed.sum(), 1))
        if share < SYSTEMATIC_SHARE:
            continue
        final = data[f"{signal}_final_error"][rows].astype(float)
        errors = final[missed]
        positive = float(np.mean(errors > 0))
        finding: dict[str, Any] = {
            "signal": signal,
            "unsettled_share": share,
            "final_error_range": [float(errors.min()), float(errors.max())],
            "final_error_median_abs": float(np.median(np.abs(errors))),
            "same_sign_share": max(positive, 1.0 - positive),
            "driver": None,
        }
        best = 0.0
        for name, values in drivers.items():
            r = _correlation(values[completed], final[completed])
            if abs(r) >= max(best, MIN_CORRELATION):
                best, finding["driver"] = abs(r), {"quantity": name, "correlation": r}
        finding["text"] = _finding_text(finding)
        found.append(finding)
    return found


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson's correlation of ``a`` and ``b``; 0 where either does not vary."""
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def _finding_text(finding: dict[str, Any]) -> str:
    """The sentence of a systematic finding, from its numbers."""
    signal, unit = finding["signal"], SIGNAL_UNITS[finding["signal"]]
    low, high = finding["final_error_range"]
    text = (
        f"{signal} misses its settling band in {100 * finding['unsettled_share']:.0f} % of the "
        f"completed runs, ending {low:+.3g} to {high:+.3g} {unit} off its target (median "
        f"|error| {finding['final_error_median_abs']:.3g} {unit})"
    )
    share = finding["same_sign_share"]
    if share >= SAME_SIGN_SHARE:
        side = "above" if high > 0 else "below"
        text += f", {'always' if share == 1.0 else f'in {100 * share:.0f} % of them'} {side} it"
    driver = finding["driver"]
    if driver is None:
        return text + "; no drawn quantity explains the final error."
    trend = "rises" if driver["correlation"] > 0 else "falls"
    return (
        f"{text}; the final error {trend} as the drawn {driver['quantity']} grows (correlation "
        f"{driver['correlation']:+.2f}): an offset caused by the {driver['quantity']} error."
    )


def summarize(table: pa.Table) -> dict[str, Any]:
    """Per controller and case of a campaign's rows (:func:`read_rows`): status and event
    counts, success rate, metric percentiles, the worst runs with the signals they failed and
    their final errors, and the systematic failures (JSON-ready: no NaN)."""
    data = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    out: dict[str, Any] = {}
    for controller in dict.fromkeys(data["controller"]):
        for case in dict.fromkeys(data["case"][data["controller"] == controller]):
            rows = (data["controller"] == controller) & (data["case"] == case)
            status = data["status"][rows]
            completed = status == "completed"
            tracking = "tracking_max_position_error_m" in data
            # On a path the step metrics measure nothing: no settling, no systematic misses.
            unsettled = {} if tracking else _unsettled(data, rows)
            missed = np.zeros(rows.sum(), int)
            for flags in unsettled.values():
                missed += flags
            cost = np.zeros(rows.sum())  # sum of settling times of the signals that move
            for signal in unsettled:
                times = data[f"{signal}_settling_time_s"][rows].astype(float)
                cost += np.where(np.isfinite(times), times, 0.0)
            if tracking:
                # A path: success is staying on it, within the tolerance after the transient;
                # the worst runs are those furthest off it.
                worst_error = data["tracking_max_position_error_m"][rows].astype(float)
                tolerance = float(data["tracking_tolerance_m"][rows][0])
                success = completed & (worst_error <= tolerance)
                cost = np.where(completed, worst_error, 0.0)
            else:
                success = completed & (missed == 0)
            # Worst first: ended early, then most signals unsettled, then slowest to settle.
            order = np.lexsort((data["run"][rows], -cost, -missed, completed))
            worst = []
            for k in order[:5]:
                entry = {
                    "run": int(data["run"][rows][k]),
                    "status": str(status[k]),
                    "t_end_s": float(data["t_end"][rows][k]),
                    "settling_sum_s": float(cost[k]) if success[k] and not tracking else None,
                    "max_position_error_m": float(cost[k]) if tracking and completed[k] else None,
                    "unsettled": {
                        signal: float(data[f"{signal}_final_error"][rows][k])
                        for signal, flags in unsettled.items()
                        if flags[k]
                    },
                }
                entry["text"] = _run_text(entry)
                worst.append(entry)
            metrics: dict[str, Any] = {}
            names = [f"{signal}_{m}" for signal in SIGNAL_INDEX for m in METRICS]
            names += [name for name in TRACKING_COLUMNS if name in data]
            for name in names:
                values = _finite(data[name][rows].astype(float))
                if values.size:
                    pct = np.percentile(values, [5, 50, 95])
                    metrics[name] = {
                        "n": int(values.size),
                        "p5": float(pct[0]),
                        "median": float(pct[1]),
                        "p95": float(pct[2]),
                        "max": float(values.max()),
                    }
            events = data["events"][rows].astype(np.int64)
            out[run_label(str(controller), str(case))] = {
                "controller": str(controller),
                "case": str(case),
                "runs": int(rows.sum()),
                "status": {s.name.lower(): int(np.sum(status == s.name.lower())) for s in Status},
                "events": {e.label: int(np.sum((events & e.value) != 0)) for e in EVENTS},
                "success_rate": float(success.mean()),
                "success": (
                    f"completed, and within {tolerance:g} m of the path after the transient"
                    if tracking
                    else "completed, and every signal that moves settled in its band"
                ),
                "metrics": metrics,
                "systematic": _systematic(data, rows, unsettled),
                "worst": worst,
            }
    return out


def write_summary(directory: Path, summary: dict[str, Any], table: pa.Table) -> list[Path]:
    """``summary.json``, ``summary.md`` and the distribution figures of ``table`` (the rows
    ``summary`` was made from), written atomically."""
    from quadtrack.report.figures import plot_distributions

    files = [write_json(directory / "summary.json", summary)]
    lines = ["# Monte Carlo summary", ""]
    for key, entry in summary.items():
        lines += [
            f"## {key}",
            "",
            f"{entry['runs']} runs; success rate {100 * entry['success_rate']:.2f} % "
            f"({entry['success']}).",
            "",
            "Status: " + ", ".join(f"{k} {v}" for k, v in entry["status"].items()) + ".  ",
            "Events: " + ", ".join(f"{k} {v}" for k, v in entry["events"].items()) + ".",
            "",
            "| metric | n | p5 | median | p95 | max |",
            "| --- | ---: | ---: | ---: | ---: | ---: |",
        ]
        for name, m in entry["metrics"].items():
            lines.append(
                f"| {name} | {m['n']} | {m['p5']:.4g} | {m['median']:.4g} | {m['p95']:.4g} "
                f"| {m['max']:.4g} |"
            )
        lines += ["", "Systematic failures:", ""]
        lines += [f"- {f['text']}" for f in entry["systematic"]] or ["- none"]
        order = "runs that ended early first, then " + (
            "those furthest off the path"
            if entry["success"].startswith("completed, and within")
            else "those with the most signals unsettled, then the largest sum of settling times"
        )
        lines += ["", f"Worst runs, {order} (replay one with `quadtrack run SCENARIO --mc-run "
                      "K`):", ""]  # fmt: skip
        lines += [f"- {w['text']}" for w in entry["worst"]]
        lines.append("")
    files.append(write_text(directory / "summary.md", "\n".join(lines)))
    # The figure names the campaign's scenario: a built-in one by its title, a file by its name.
    source = scenario_source(directory)
    kind, _, name = source.partition(":")
    title = builtin_title(name) if kind == "builtin" else Path(source).name
    files += plot_distributions(table, directory / "settling", title=title)
    return files
