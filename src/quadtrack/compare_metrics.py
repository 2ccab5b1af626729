"""What a cell of a comparison measures: the ranked metrics and a run's value of each.

:data:`METRICS` are the leaderboard's columns; :func:`cell_metrics` reduces one completed run
to a value of each (the worst signal and step, as the tuning objectives do), and
:func:`task_outcome` says whether the run did its scenario's task. :func:`applicability` says
whether a controller can do a scenario's task at all: one that does not drive a signal the
scenario commands is listed, never run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack import controllers, metrics

if TYPE_CHECKING:
    from quadtrack.engine.result import SimResult
    from quadtrack.scenarios import Scenario


@dataclass(frozen=True)
class Metric:
    """One ranked column of the leaderboard; lower is better unless ``higher_is_better``."""

    key: str
    label: str
    unit: str
    definition: str
    higher_is_better: bool = False
    resolution: float = 1e-6  # [unit]: smaller values count as 0, closer ones as equal
    ranked: bool = True  # False: shown beside the ranked ones (a machine's wall time)


# The per-cell numbers and how they are reduced from a run's per-signal metrics. Reductions are
# the worst signal and segment (quadtrack.metrics.worst_signal: not a sum, and never a weighted
# score), the one the tuning objectives minimise: a cell is as good as its slowest, most
# overshooting step. Inputs keep their own columns: U1 is a force, U4 a torque. A resolution
# is one unit's threshold: smaller values print and rank as 0, values closer than it as equal.
METRICS: tuple[Metric, ...] = (
    Metric("settling_s", "settling", "s",
           "the longest 2 % settling time of the signals that move, each step of a reference "
           "measured from its own start; 'not settled' when one never does", resolution=1e-3),
    Metric("overshoot_pct", "overshoot", "%",
           "the largest overshoot of the signals that move, in % of the step", resolution=1e-3),
    Metric("steady_state_error_pct", "steady-state error", "%",
           "the largest error at the end of a step (before the next one, or at the end of the "
           "run) of the signals that move, in % of the step", resolution=1e-3),
    Metric("tracking_rms_m", "tracking RMS", "m",
           "RMS position error after the transient (tracking scenarios only: "
           "quadtrack.metrics.tracking_metrics)", resolution=1e-5),
    Metric("tracking_max_m", "tracking max", "m",
           "largest position error after the transient (tracking scenarios only)",
           resolution=1e-5),
    Metric("tracking_within_pct", "on the path", "%",
           "share of the time after the transient with the position error within the scenario's "
           "tolerance (tracking scenarios only)", higher_is_better=True, resolution=1e-2),
    Metric("effort_u1", "effort U1-mg", "N^2 s",
           "integral of (U1 - m g)^2 over the run: thrust beyond what hovering needs"),
    Metric("effort_u2", "effort U2", "N^2 s", "integral of U2^2 over the run"),
    Metric("effort_u3", "effort U3", "N^2 s", "integral of U3^2 over the run"),
    Metric("effort_u4", "effort U4", "N^2 m^2 s", "integral of U4^2 over the run",
           resolution=1e-9),
    Metric("chattering_u1", "chattering U1", "N/s",
           "total variation of U1 per second of run (quadtrack.metrics.chattering_index)"),
    Metric("chattering_u2", "chattering U2", "N/s", "total variation of U2 per second"),
    Metric("chattering_u3", "chattering U3", "N/s", "total variation of U3 per second"),
    Metric("chattering_u4", "chattering U4", "N m/s", "total variation of U4 per second",
           resolution=1e-8),
    Metric("mc_success_pct", "MC success", "%",
           "Monte Carlo: runs that completed with every signal that moves settled, in % (on a "
           "path: that stayed within the tolerance after the transient)",
           higher_is_better=True, resolution=1e-2),
    Metric("mc_settling_p95_s", "MC settling p95", "s",
           "Monte Carlo: 95th percentile over the runs of the cell's settling time (a run that "
           "fails or does not settle counts as not settled; regulation scenarios only)",
           resolution=1e-3),
    Metric("mc_tracking_p95_m", "MC tracking RMS p95", "m",
           "Monte Carlo: 95th percentile over the runs of the RMS position error after the "
           "transient (tracking scenarios only; a run that fails counts as infinite)",
           resolution=1e-5),
    Metric("compute_median_ms", "compute median", "ms",
           "a Python controller's wall time per sample, median over the run's samples "
           "(compiled laws run inside the engine's loop: none); not ranked, it is the "
           "machine's", resolution=1e-4, ranked=False),
    Metric("compute_p99_ms", "compute p99", "ms",
           "99th percentile of the wall time per sample (an observed sample)",
           resolution=1e-4, ranked=False),
    Metric("compute_max_pct", "compute worst", "% of period",
           "the slowest sample's wall time in % of the sample period: over 100, this "
           "controller could not have run in real time here", resolution=1e-2, ranked=False),
)  # fmt: skip
METRIC_KEYS = tuple(m.key for m in METRICS)


def cell_metrics(result: SimResult, scenario: Scenario, controller: str) -> dict[str, Any]:
    """The numbers of one completed run: per-signal metrics (as ``quadtrack run`` prints
    them), the cell's value of each metric of :data:`METRICS` (``None`` where it does not
    apply; ``inf`` settling: not settled), the tracking metrics where they apply, and whether
    the run did the task (``success``, ``failure``: :func:`task_outcome`)."""
    tracking = scenario.is_tracking
    # A path has tracking metrics; step metrics of a moving reference would mislead (what
    # quadtrack run prints, too).
    signals = None if tracking else scenario.step_metrics(result, controller)
    worst = None if signals is None else metrics.worst_signal(signals)
    values: dict[str, Any] = dict.fromkeys(METRIC_KEYS)
    if worst is not None:
        values["settling_s"] = worst["settling_time_s"]
        values["overshoot_pct"] = worst["overshoot_pct"]
        values["steady_state_error_pct"] = worst["steady_state_error_pct"]
    out: dict[str, Any] = {"signals": signals, "tracking": None}
    if tracking:
        settings = scenario.tracking
        found = metrics.tracking_metrics(result, settings.transient, settings.tolerance)
        out["tracking"] = found
        values["tracking_rms_m"] = float(found["rms_position_error_m"])
        values["tracking_max_m"] = float(found["max_position_error_m"])
        values["tracking_within_pct"] = 100.0 * float(found["time_within_tolerance"])
    u = np.array(result.inputs[:, :4], dtype=float)
    u[:, 0] -= scenario.params.m * scenario.params.g  # what hovering needs costs nothing
    for k, v in enumerate(metrics.control_effort(result.t, u)):
        values[f"effort_u{k + 1}"] = v
    # Chattering of U1 is that of U1 - m g: the offset has no variation.
    for k, v in enumerate(metrics.chattering_index(result.t, u)):
        values[f"chattering_u{k + 1}"] = v
    values.update(compute_values(result))
    out["values"] = values
    out["failure"] = task_outcome(signals, out["tracking"])
    out["success"] = out["failure"] is None
    return out


def compute_values(result: SimResult) -> dict[str, float]:
    """The compute-time metrics of a Python controller's run (none for a compiled law)."""
    compute = result.metadata.get("compute")
    if compute is None:
        return {}
    return {
        "compute_median_ms": 1e3 * compute["median_s"],
        "compute_p99_ms": 1e3 * compute["p99_s"],
        "compute_max_pct": 100.0 * compute["max_s"] / compute["period_s"],
    }


def task_outcome(
    signals: dict[str, dict[str, Any]] | None, tracking: dict[str, Any] | None
) -> str | None:
    """Why a completed run did not do its task, or None if it did.

    The task of a step scenario: every signal that moves settles in its band, in every
    segment of its reference. Of a path: the position stays within the scenario's tolerance
    after the transient (as a Monte Carlo campaign counts success).
    """
    if tracking is not None:
        worst, tolerance = tracking["max_position_error_m"], tracking["tolerance_m"]
        if worst <= tolerance:
            return None
        return f"off the path: {worst:.3g} m from it, tolerance {tolerance:g} m"
    missed = [name for name, m in (signals or {}).items() if m["moved"] and not m["settled"]]
    return f"not settled: {', '.join(missed)}" if missed else None


def applicability(scenario: Scenario, controller: str) -> str | None:
    """Why ``controller`` cannot do ``scenario``'s task, or None if it can: the signals the
    scenario commands (:func:`quadtrack.metrics.commanded_signals`) that the controller does
    not drive (:func:`quadtrack.controllers.controlled_signals`), or, for a Python controller,
    forces its path cannot integrate (:mod:`quadtrack.engine.vectorized`)."""
    if scenario.entry(controller).python:
        forces = [name for name, given in (
            ("disturbances", any(c.disturbance is not None for c in scenario.cases)),
            ("wind", scenario.wind is not None),
        ) if given]  # fmt: skip
        if forces:
            return (
                f"{controller} runs in Python, once per sample, where {' and '.join(forces)} "
                "cannot act yet (they need the compiled loop)"
            )
    commanded = metrics.commanded_signals(scenario.reference, scenario.initial_state)
    driven = controllers.controlled_signals(scenario.controller(controller))
    missing = [s for s in metrics.SIGNAL_INDEX if s in commanded - driven]
    if not missing:
        return None
    return (
        f"{controller} does not control {', '.join(missing)}, which the scenario commands "
        f"(it drives {', '.join(s for s in metrics.SIGNAL_INDEX if s in driven)})"
    )
