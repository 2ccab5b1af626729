"""The events a run met (rotor saturation, the tilt clamp, the thrust floor, a negative thrust
demand, the tilt-inversion domain, the thrust singularity), timed from the recording, and the
report's event paragraphs and tables.

The commands are recomputed by calling the bound control law on the recorded state, reference
and memory (for a noise-free run these are the commands the engine applied)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from quadtrack.codes import THRUST_COS_FLOOR
from quadtrack.engine.result import Event, SimResult
from quadtrack.params import QuadrotorParams
from quadtrack.report.formatting import _fmt, _label, _markdown_table
from quadtrack.scenarios import Scenario


def commands(scenario: Scenario, name: str, result: SimResult, variant: str) -> np.ndarray:
    """The commands ``(U1, U2, U3, U4, u_x, u_y)`` of ``name`` at every recorded sample.

    The bound law is called on the recorded true state, reference and memory; for a run
    without measurement noise these are the inputs the engine gave it.

    Returns
    -------
    ndarray, shape (n_samples, 6)
    """
    bound = scenario.controller(name).bind(scenario.params, variant).for_plant(scenario.plant)
    gains = tuple(float(v) for v in bound.gains)
    rows = [
        bound.law(
            float(t),
            tuple(float(v) for v in x),
            tuple(float(v) for v in r.ravel()),
            gains,
            tuple(float(v) for v in m),
        )[0]
        for t, x, r, m in zip(result.t, result.state, result.reference, result.memory, strict=True)
    ]
    return np.asarray(rows, dtype=float).reshape(len(rows), 6)


def commanded_attitude(
    scenario: Scenario, name: str, command: np.ndarray, result: SimResult, variant: str
) -> dict[str, np.ndarray] | None:
    """φ_d, θ_d [rad] a position loop commands through its thrust direction ``u_x, u_y``.

    The tilt inversion of the laws that send ``u_x, u_y`` (``kernels.laws._common``, documented in
    :mod:`quadtrack.controllers.smc_bs`), with the controller's tilt limit and divisor floor,
    and the clamp flag: where either argument was cut to ``sin(max tilt)``. ``None`` for a law
    whose command does not carry the direction (LQR, PID) or without position control.
    """
    controller = scenario.controller(name)
    gains = getattr(controller, "gains", None)
    if (
        variant != "coupled"
        or not getattr(controller, "position_control", False)
        or not hasattr(gains, "max_tilt_deg")
        or not np.any(command[:, 4:6] != 0.0)
    ):
        return None
    limit = math.sin(math.radians(float(gains.max_tilt_deg)))  # type: ignore[union-attr]
    floor = float(gains.min_tilt_cos)  # type: ignore[union-attr]
    psi = result.state[:, 4]
    u_x, u_y = command[:, 4], command[:, 5]
    a_raw = u_x * np.sin(psi) - u_y * np.cos(psi)
    a = np.clip(a_raw, -limit, limit)
    cos_phi = np.maximum(np.sqrt(1.0 - a * a), floor)
    b_raw = (u_x * np.cos(psi) + u_y * np.sin(psi)) / cos_phi
    b = np.clip(b_raw, -limit, limit)
    return {
        "phi": np.arcsin(a),
        "theta": np.arcsin(b),
        "clamped": (np.abs(a_raw) >= limit) | (np.abs(b_raw) >= limit),
    }


def _rotor_limited(result: SimResult, params: QuadrotorParams) -> np.ndarray:
    """Samples at which some rotor sits at a speed limit (0, or omega_min / omega_max)."""
    w = result.rotor_speeds
    low = params.omega_min or 0.0
    at_limit = w <= low * (1.0 + 1e-9)
    if params.omega_max is not None:
        at_limit |= w >= params.omega_max * (1.0 - 1e-9)
    return np.asarray(at_limit.any(axis=1))


def event_masks(
    scenario: Scenario,
    name: str,
    result: SimResult,
    variant: str,
    command: np.ndarray,
    attitude: dict[str, np.ndarray] | None,
) -> dict[str, np.ndarray]:
    """Per event, the recorded samples at which it is active (boolean, shape (n_samples,))."""
    c = np.cos(result.state[:, 0]) * np.cos(result.state[:, 2])
    masks = {
        Event.ROTOR_LIMIT.label: _rotor_limited(result, scenario.params),
        Event.TILT_DOMAIN.label: command[:, 4] ** 2 + command[:, 5] ** 2 > 1.0,
        Event.THRUST_SINGULAR.label: c < THRUST_COS_FLOOR,
        "negative_thrust_demanded": command[:, 0] < 0.0,
    }
    gains = getattr(scenario.controller(name), "gains", None)
    if hasattr(gains, "min_thrust"):
        floor = float(gains.min_thrust) * scenario.params.m * scenario.params.g  # type: ignore[union-attr]
        masks["thrust_floor"] = command[:, 0] <= floor * (1.0 + 1e-9)
    if attitude is not None:
        masks["tilt_clamp"] = attitude["clamped"]
    return masks


EVENT_WORDS = {
    "rotor_limit": "rotor saturation",
    "tilt_domain": "thrust direction outside the tilt inversion",
    "thrust_singular": "thrust singularity",
    "negative_thrust_demanded": "negative thrust demanded",
    "thrust_floor": "thrust floor",
    "tilt_clamp": "tilt clamp",
    "euler_singular": "Euler-angle singularity",
}


def event_rows(result: SimResult, masks: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """Each event met: its first time, how long it was active and when it last was [s].

    Engine events take their first time from the run's own record (integration-step
    resolution); durations count recorded samples (``record_every`` steps each).
    """
    step = float(result.t[1] - result.t[0]) if result.t.size > 1 else 0.0
    engine = {e.label: t for e, t in result.run_events()}
    rows = []
    for label, mask in masks.items():
        if not mask.any() and label not in engine:
            continue
        active = result.t[mask]
        rows.append(
            {
                "event": label,
                "first_s": engine.get(label, float(active[0]) if active.size else None),
                "duration_s": float(mask.sum()) * step,
                "last_s": float(active[-1]) if active.size else None,
                "share": float(mask.mean()),
            }
        )
    return rows


def event_sentence(name: str, rows: list[dict[str, Any]], settled_by: float | None) -> str:
    """One sentence on what a controller's events mean for the comparison."""
    who = _label(name)
    if not rows:
        return f"{who} meets no limit: its response is its law's alone."
    parts = [
        f"{EVENT_WORDS.get(r['event'], r['event'])} for {_fmt(r['duration_s'])} s"
        + ("" if r["first_s"] is None else f" from t = {_fmt(float(r['first_s']))} s")
        for r in rows
    ]
    ends = [r["last_s"] for r in rows if r["last_s"] is not None]
    last = max(ends) if ends else 0.0
    if settled_by is None:
        tail = "it never settles in every signal, so its metrics are those of a limited response"
    elif last <= settled_by:
        tail = (
            f"all of it ends by t = {_fmt(last)} s, before its last signal settles at "
            f"{_fmt(settled_by)} s: its transient, and the settling times compared, are partly "
            "flown at the limits rather than by its law"
        )
    else:
        tail = (
            f"active until t = {_fmt(last)} s, after its last signal settles at "
            f"{_fmt(settled_by)} s: its settled response is held by a limit, not by its law alone"
        )
    return f"{who}: {'; '.join(parts)}; {tail}."


def _last_settling(metrics: Mapping[str, Any]) -> float | None:
    times = [m.get("settling_time_s") for m in metrics.values() if m.get("moved", True)]
    if any(t is None for t in times):
        return None
    return max((float(t) for t in times if t is not None), default=0.0)


def _events(
    scenario: Scenario, runs: Mapping[str, SimResult], variant: str, controller: str | None
) -> dict[str, dict[str, Any]]:
    """Per run (controller or case): commands, commanded attitude, event masks and rows."""
    out = {}
    for key, result in runs.items():
        name = controller or key
        command = commands(scenario, name, result, variant)
        attitude = commanded_attitude(scenario, name, command, result, variant)
        masks = event_masks(scenario, name, result, variant, command, attitude)
        out[key] = {"attitude": attitude, "masks": masks, "rows": event_rows(result, masks)}
    return out


def _figure_options(events: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Commanded roll/pitch and the shaded intervals of each run, for the figures."""
    commanded = {
        k: {0: e["attitude"]["phi"], 2: e["attitude"]["theta"]}
        for k, e in events.items()
        if e["attitude"] is not None
    }
    shading = {
        k: {
            label: e["masks"][key]
            for key, label in (("rotor_limit", "rotor saturated"), ("tilt_clamp", "tilt clamp"))
            if key in e["masks"] and e["masks"][key].any()
        }
        for k, e in events.items()
    }
    return {"commanded": commanded, "shading": shading}


def _event_blocks(
    title: str,
    events: Mapping[str, Mapping[str, Any]],
    metrics: Mapping[str, Mapping[str, Any]],
    noisy: Mapping[str, bool],
) -> list[tuple[str, str]]:
    rows = [
        {
            "run": _label(k),
            "event": EVENT_WORDS.get(r["event"], r["event"]),
            "first (s)": r["first_s"],
            "active (s)": r["duration_s"],
            "last (s)": r["last_s"],
            "share of run": f"{r['share']:.1%}",
        }
        for k, e in events.items()
        for r in e["rows"]
    ]
    sentences = []
    for k, e in events.items():
        text = event_sentence(k, e["rows"], _last_settling(metrics[k]))
        if noisy.get(k):
            text += (
                " (Its commands are recomputed from the true state; the law saw noisy "
                "measurements.)"
            )
        sentences.append(text)
    blocks: list[tuple[str, str]] = [("p", f"**Events, {title}.** " + " ".join(sentences))]
    if rows:
        columns = ["run", "event", "first (s)", "active (s)", "last (s)", "share of run"]
        blocks.append(("table", _markdown_table(rows, columns)))
    return blocks


_EVENTS_NOTE = (
    "Each run's events with the time they first occurred (the engine's record, to the "
    "integration step), how long they were active and when last (counted on the recorded "
    "samples). Rotor saturation: a rotor at a speed limit (0 when it would have to pull); "
    "thrust floor: the law's U1 at its floor; negative thrust demanded: the law's U1 below 0; "
    "tilt clamp: the roll or pitch the position loop asks for cut to its tilt limit; thrust "
    "direction outside the tilt inversion: u_x² + u_y² > 1; thrust singularity: "
    f"cos φ cos θ < {THRUST_COS_FLOOR:g}."
)


def _segments_settled(m: Mapping[str, Any]) -> float | None:
    """When the last reference segment of a tracked signal settled [s from t = 0]."""
    last = 0.0
    for seg in m["segments"]:
        if seg["settling_time_s"] is None:
            return None
        last = max(last, float(seg["from_s"]) + float(seg["settling_time_s"]))
    return last
