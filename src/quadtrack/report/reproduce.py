"""``quadtrack reproduce``: the paper's scenarios, Table 2, Figures 2-7 and a verdict per claim.

Every claim is judged twice, by a rule that can go either way: with each controller's default
gains, and with each controller tuned by the same search on the same objective and budget (the
gains in ``tuned_gains.toml``, written by ``scripts/tune_paper_gains.py``; this module never
tunes). Holds both times: *reproduced*; fails both times: *refuted*; otherwise *depends on
tuning*, saying which way. The rule, the numbers and the verdict are written side by side.

The events a run met (rotor saturation, the tilt clamp, the thrust floor, a negative thrust
demand, the tilt-inversion domain, the thrust singularity) are timed from the recording: the
commands are recomputed by calling the bound control law on the recorded state, reference and
memory (for a noise-free run these are the commands the engine applied).
"""

from __future__ import annotations

import base64
import csv
import dataclasses
import math
import multiprocessing
import os
import platform
import re
import tomllib
from collections.abc import Callable, Collection, Mapping
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from importlib import resources
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import quadtrack
from quadtrack import scenarios
from quadtrack.codes import THRUST_COS_FLOOR
from quadtrack.controllers import SMCBSGains
from quadtrack.engine.result import Event, SimResult, Status
from quadtrack.io import atomic_path, write_json, write_text
from quadtrack.metrics import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    chattering_index,
    integral_errors,
    regulation_metrics,
    signal_segments,
    step_info,
    tracking_metrics,
)
from quadtrack.params import QuadrotorParams
from quadtrack.references import Trajectory
from quadtrack.report import figures
from quadtrack.scenarios import Case, Scenario

# The paper's Table 2: signal -> controller -> (settling time s, overshoot %, steady-state error %).
PAPER_TABLE2 = {
    "roll": {"lqr": (5.9, 0.0, 0.0041), "smc-bs": (3.7, 0.0, 0.0014)},
    "pitch": {"lqr": (6.5, 0.0, 0.0032), "smc-bs": (3.8, 0.0, 0.0012)},
    "yaw": {"lqr": (6.9, 0.0, 0.0054), "smc-bs": (4.5, 0.0, 0.0023)},
    "x": {"lqr": (7.6, 1.8, 0.0056), "smc-bs": (4.2, 0.0, 0.0016)},
    "y": {"lqr": (5.5, 1.9, 0.0071), "smc-bs": (3.0, 0.0, 0.0027)},
    "z": {"lqr": (4.8, 1.8, 0.0064), "smc-bs": (3.5, 0.0, 0.0021)},
}
VERDICTS = ("reproduced", "refuted", "depends on tuning")
PAPER_CONTROLLERS = ("smc-bs", "lqr", "backstepping", "pid")
GAIN_SETS = ("default", "tuned")
# The paper prints overshoot to one decimal: its "0.0 %" means below 0.05 %. Our raw values are
# reported as measured (a 1e-8 % crossing shows as such); verdicts compare at the paper's precision.
ZERO_OVERSHOOT_PCT = 0.05
SETTLING_BAND = 0.02  # metrics.step_info's default band, a fraction of the step
TINY = 1e-6  # magnitudes below this print as "< 1e-6"
UNITS = {"roll": "rad", "pitch": "rad", "yaw": "rad", "x": "m", "y": "m", "z": "m"}
LABELS = {"smc-bs": "SMC-BS", "lqr": "LQR", "backstepping": "backstepping", "pid": "PID"}


@dataclass(frozen=True)
class Judgement:
    """Whether a claim's rule holds for one set of metrics, and the numbers that decide it."""

    holds: bool
    evidence: str


@dataclass
class Claim:
    """One claim of the paper, its rule, and what our numbers say about it."""

    claim: str
    where: str
    rule: str
    verdict: str  # one of VERDICTS
    how: str  # which way a "depends on tuning" goes, or "holds/fails with both gain sets"
    default: str  # evidence with the default gains
    tuned: str  # evidence with the tuned gains


@dataclass
class Reproduction:
    """Everything ``reproduce`` computed and wrote."""

    directory: Path
    results: dict[str, Any] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


# ---------------------------------------------------------------------------------------------
# Formatting


def _fmt(value: Any) -> str:
    """A number to three significant figures (magnitudes below 1e-6 as "< 1e-6")."""
    if value is None:
        return "not settled"
    if isinstance(value, float):
        if value == 0.0 or not math.isfinite(value):
            return f"{value:g}"
        if abs(value) < TINY:
            return f"< {TINY:g}"
        return f"{value:.3g}"
    return str(value)


def _signed(value: float) -> str:
    if value != 0.0 and abs(value) < TINY:
        return f"{'+' if value > 0 else '−'}< {TINY:g}"
    return f"{value:+.3g}"


def _label(name: str) -> str:
    return LABELS.get(name, name)


def _list(items: list[str]) -> str:
    return ", ".join(items) if items else "none"


# ---------------------------------------------------------------------------------------------
# The rules: each takes metrics and returns a Judgement that can go either way.


def _settling(m: Mapping[str, Any]) -> float:
    """Settling time [s]; a signal that never settles counts as infinitely slow."""
    value = m.get("settling_time_s")
    return math.inf if value is None else float(value)


def faster_than_lqr(smc: Mapping[str, Any], lqr: Mapping[str, Any]) -> Judgement:
    """Every one of the six settling times of SMC-BS shorter than LQR's."""
    faster: list[str] = []
    slower: list[str] = []
    for s in SIGNAL_INDEX:
        a, b = _settling(smc[s]), _settling(lqr[s])
        (faster if a < b else slower).append(f"{s} {_fmt_time(a)} vs {_fmt_time(b)} s")
    return Judgement(
        not slower,
        f"SMC-BS shorter in {len(faster)} of 6 ({_list(faster)}); not shorter: {_list(slower)}.",
    )


def _fmt_time(value: float) -> str:
    return "not settled" if math.isinf(value) else _fmt(value)


def zero_overshoot(smc: Mapping[str, Any], table2_settling: bool = False) -> Judgement:
    """Every overshoot of SMC-BS 0.0 % at the paper's printed precision (below 0.05 %).

    With ``table2_settling`` every settling time must also be within Table 2's SMC-BS value.
    """
    worst = max(SIGNAL_INDEX, key=lambda s: float(smc[s]["overshoot_pct"]))
    over = [s for s in SIGNAL_INDEX if float(smc[s]["overshoot_pct"]) >= ZERO_OVERSHOOT_PCT]
    text = (
        f"largest overshoot {_fmt(float(smc[worst]['overshoot_pct']))} % ({worst}); "
        f"0.0 % at one decimal fails in: {_list(over)}"
    )
    holds = not over
    if table2_settling:
        late = [
            f"{s} {_fmt_time(_settling(smc[s]))} > {PAPER_TABLE2[s]['smc-bs'][0]} s"
            for s in SIGNAL_INDEX
            if _settling(smc[s]) > PAPER_TABLE2[s]["smc-bs"][0]
        ]
        text += f"; slower than Table 2: {_list(late)}"
        holds = holds and not late
    return Judgement(holds, text + ".")


def tracks_better(smc: Mapping[str, Any], other: Mapping[str, Any]) -> Judgement:
    """Sum of the x, y, z RMS tracking errors of SMC-BS below backstepping's."""
    a = sum(float(smc[s]["tracking"]["rms"]) for s in ("x", "y", "z"))
    b = sum(float(other[s]["tracking"]["rms"]) for s in ("x", "y", "z"))
    return Judgement(
        a < b,
        f"sum of x, y, z RMS errors: SMC-BS {_fmt(a)} m, backstepping {_fmt(b)} m "
        f"(ratio {_fmt(a / b)}).",
    )


def half_time_of_pid(smc: Mapping[str, Any], pid: Mapping[str, Any]) -> Judgement:
    """SMC-BS's altitude settling time at most half PID's, with zero overshoot."""
    a, b = _settling(smc), _settling(pid)
    ratio = a / b if math.isfinite(b) else (0.0 if math.isfinite(a) else math.inf)
    overshoot = float(smc["overshoot_pct"])
    return Judgement(
        ratio <= 0.5 and overshoot < ZERO_OVERSHOOT_PCT,
        f"settling SMC-BS {_fmt_time(a)} s, PID {_fmt_time(b)} s: ratio {_fmt_time(ratio)} "
        f"(needs ≤ 0.5); SMC-BS overshoot {_fmt(overshoot)} % (needs < {ZERO_OVERSHOOT_PCT} %), "
        f"PID {_fmt(float(pid['overshoot_pct']))} %.",
    )


def disturbance_effect(
    clean: SimResult, disturbed: SimResult, initial: np.ndarray
) -> dict[str, dict[str, Any]]:
    """Per moving signal: the largest |with − without| after the undisturbed transient.

    The transient ends at the undisturbed run's settling time of that signal; the band is the
    signal's settling band, 2 % of its step. Units are the signal's (rad or m).
    """
    out: dict[str, dict[str, Any]] = {}
    clean_metrics = regulation_metrics(clean, initial)
    for signal, m in clean_metrics.items():
        if m.get("moved", True) is False:
            continue
        i = SIGNAL_INDEX[signal]
        step = abs(float(clean.reference[-1, SIGNAL_CHANNEL[signal], 0]) - float(initial[i]))
        after = m["settling_time_s"]
        late = clean.t >= (math.inf if after is None else after)
        gap = np.abs(disturbed.state[late, i] - clean.state[late, i])
        out[signal] = {
            "after_s": after,
            "max_difference": float(gap.max()) if gap.size else None,
            "band": SETTLING_BAND * step,
            "unit": UNITS[signal],
        }
    return out


def disturbance_invisible(effect: Mapping[str, Mapping[str, Any]]) -> Judgement:
    """After the transient, every signal's largest with/without difference inside its band."""
    parts, visible = [], []
    for signal, e in effect.items():
        gap, band, unit = e["max_difference"], float(e["band"]), e["unit"]
        if gap is None:
            parts.append(f"{signal} never settles without disturbance")
            visible.append(signal)
            continue
        parts.append(
            f"{signal} {_fmt(float(gap))} {unit} against {_fmt(band)} {unit} after "
            f"{_fmt(float(e['after_s']))} s"
        )
        if gap >= band:
            visible.append(signal)
    return Judgement(
        not visible,
        f"largest difference with − without disturbance: {'; '.join(parts)}; "
        f"visible (not below the band): {_list(visible)}.",
    )


def verdict(default: Judgement, tuned: Judgement) -> tuple[str, str]:
    """The verdict of a claim judged with the default and the tuned gains, and which way."""
    if default.holds and tuned.holds:
        return "reproduced", "holds with the default and with the tuned gains"
    if not default.holds and not tuned.holds:
        return "refuted", "fails with the default and with the tuned gains"
    if default.holds:
        return "depends on tuning", "holds with the default gains, fails with the tuned gains"
    return "depends on tuning", "fails with the default gains, holds with the tuned gains"


def blocked_positions(initial: np.ndarray, target: np.ndarray, variant: str) -> list[str]:
    """Position axes that cannot reach their target unless some angle overshoots.

    In the coupled model ``ẍ = u_x U1/m − c ẋ`` and ``ÿ = u_y U1/m − c ẏ`` with
    ``u_x = cφ sθ cψ + sφ sψ`` and ``u_y = cφ sθ sψ − sφ cψ``. Without overshoot each angle
    stays between its start and its target; if that interval lies within ``[−π/2, 0]`` or
    ``[0, π/2]`` the sign of its sine is fixed, and if both terms of ``u_x`` (or ``u_y``) then
    share one sign σ, ``σ u ≥ 0`` throughout. With ``U1 ≥ 0`` (rotors cannot pull) and a start
    with ``σ v ≥ 0`` the axis can only move towards σ: a target on the other side is out of
    reach. In the paper-literal model ``u_x, u_y`` are inputs and nothing is blocked.

    Parameters
    ----------
    initial, target : ndarray, shape (12,)
        Initial state and the regulation target (eq. 5 order).
    variant : str
        Model variant.

    Returns
    -------
    list of str
        ``"x"`` and/or ``"y"``.
    """
    if variant != "coupled":
        return []
    signs = []
    for i in (0, 2, 4):
        lo, hi = sorted((float(initial[i]), float(target[i])))
        if lo >= -math.pi / 2 and hi <= 0.0:
            signs.append(-1)
        elif lo >= 0.0 and hi <= math.pi / 2:
            signs.append(1)
        else:
            return []
    s_phi, s_theta, s_psi = signs
    terms = {"x": ((8, 9), (s_theta, s_phi * s_psi)), "y": ((10, 11), (s_theta * s_psi, -s_phi))}
    blocked = []
    for axis, ((p, v), (a, b)) in terms.items():
        if a == b and a * float(initial[v]) >= 0.0 and a * (target[p] - initial[p]) < 0.0:
            blocked.append(axis)
    return blocked


# ---------------------------------------------------------------------------------------------
# Metrics of the scenarios


def segment_metrics(result: SimResult) -> dict[str, Any]:
    """Per reference segment and axis: step metrics (:func:`quadtrack.metrics.signal_segments`,
    as every command measures them); per axis: tracking-error integrals."""
    out: dict[str, Any] = {}
    for signal in ("x", "y", "z", "yaw"):
        i, ch = SIGNAL_INDEX[signal], SIGNAL_CHANNEL[signal]
        ref = result.reference[:, ch, 0]
        y = result.state[:, i]
        out[signal] = {
            "segments": signal_segments(result.t, y, ref, float(y[0])),
            "tracking": integral_errors(result.t, y - ref),
        }
    return out


def sliding_variables(result: SimResult, gains: SMCBSGains) -> dict[str, np.ndarray]:
    """SMC-BS sliding variables s = q̇ − q̇_d − α (q_d − q) of the attitude and altitude."""
    alphas = {
        "roll": gains.alpha_phi,
        "pitch": gains.alpha_theta,
        "yaw": gains.alpha_psi,
        "z": gains.alpha_z,
    }
    out = {}
    for signal, alpha in alphas.items():
        i, ch = SIGNAL_INDEX[signal], SIGNAL_CHANNEL[signal]
        e = result.reference[:, ch, 0] - result.state[:, i]
        out[signal] = result.state[:, i + 1] - result.reference[:, ch, 1] - alpha * e
    return out


# ---------------------------------------------------------------------------------------------
# Events and commanded attitude, from the recording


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


# ---------------------------------------------------------------------------------------------
# Tuned gains


def tuned_gains() -> dict[str, Any]:
    """The shipped tuned gains: ``search`` (how), ``objective`` and ``gains`` per controller."""
    text = resources.files("quadtrack.report").joinpath("tuned_gains.toml").read_text("utf-8")
    data: dict[str, Any] = tomllib.loads(text)
    return data


def with_gains(scenario: Scenario, gains: Mapping[str, Mapping[str, Any]]) -> Scenario:
    """``scenario`` with the gains of the controllers in ``gains`` replaced."""
    merged = {**scenario.gains, **{c: dict(g) for c, g in gains.items()}}
    return dataclasses.replace(scenario, gains=merged)


# ---------------------------------------------------------------------------------------------
# Tables and HTML


def _table2_rows(metrics: dict[str, dict[str, dict[str, Any]]]) -> list[dict[str, Any]]:
    rows = []
    for signal, by_ctrl in PAPER_TABLE2.items():
        for ctrl, (ts, os_, sse) in by_ctrl.items():
            ours = metrics[ctrl][signal]
            for quantity, paper_value, key in (
                ("settling time (s)", ts, "settling_time_s"),
                ("overshoot (%)", os_, "overshoot_pct"),
                ("steady-state error (%)", sse, "steady_state_error_pct"),
            ):
                value = ours.get(key)
                rows.append(
                    {
                        "signal": signal,
                        "controller": ctrl,
                        "quantity": quantity,
                        "paper": paper_value,
                        "ours": value,
                        "difference": None if value is None else value - paper_value,
                    }
                )
    return rows


def _table2_wide(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table 2's layout: a row per quantity and controller, a column per signal, with cells
    "paper → ours (difference)"."""
    wide: dict[tuple[str, str], dict[str, Any]] = {}
    for r in rows:
        key = (r["quantity"], r["controller"])
        row = wide.setdefault(key, {"quantity": r["quantity"], "controller": r["controller"]})
        diff = "" if r["difference"] is None else f" ({_signed(r['difference'])})"
        row[r["signal"]] = f"{_fmt(r['paper'])} → {_fmt(r['ours'])}{diff}"
    return list(wide.values())


TABLE2_NOTE = (
    "Each cell reads *paper → ours (ours − paper)*. Settling time: first time after which the "
    f"signal stays within {SETTLING_BAND:.0%} of its step from the target [s]; overshoot and "
    "steady-state error in % of the step. Three significant figures; magnitudes below "
    f"{TINY:g} print as “< {TINY:g}”; “not settled”: the signal never stays in the band."
)


def _markdown_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    # A "|" inside a cell would split it: cells use "‖" for absolute values instead.
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r[c]).replace("|", "‖") for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def _image_html(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{path.stem}" src="data:image/png;base64,{data}" style="max-width:100%">'


def _inline_html(text: str) -> str:
    """``**bold**``, ``*italic*``, backticks and ``[text](target)`` links as HTML."""
    text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    parts = text.split("**")
    return "".join(f"<b>{p}</b>" if k % 2 else p for k, p in enumerate(parts)).replace("*", "")


def _anchor(heading: str) -> str:
    """An HTML id for a section heading (``"Scenario II — tracking"`` -> ``"scenario-ii-
    tracking"``)."""
    return re.sub(r"[^a-z0-9]+", "-", heading.lower()).strip("-") or "section"


def _html(markdown_blocks: list[tuple[str, str]], title: str) -> str:
    body = []
    toc = []
    taken: set[str] = set()
    for kind, text in markdown_blocks:
        if kind == "h":
            anchor, n = _anchor(text), 1
            while anchor in taken:  # two sections of one name
                n += 1
                anchor = f"{_anchor(text)}-{n}"
            taken.add(anchor)
            toc.append(f'<li><a href="#{anchor}">{text}</a></li>')
            body.append(f'<a id="{anchor}"></a><h2>{text}</h2>')
        elif kind == "p":
            body.append(f"<p>{_inline_html(text)}</p>")
        elif kind == "list":
            items = "".join(f"<li>{_inline_html(line)}</li>" for line in text.splitlines())
            body.append(f"<ul>{items}</ul>")
        elif kind == "img":
            caption = FIGURE_CAPTIONS.get(Path(text).stem, "")
            body.append(
                f"<figure>{_image_html(Path(text))}<figcaption><b>{Path(text).stem}.</b> "
                f"{_inline_html(caption)}</figcaption></figure>"
            )
        elif kind == "table":
            lines = [ln for ln in text.splitlines() if not ln.startswith("|---")]
            cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
            head = "".join(f"<th>{c}</th>" for c in cells[0])
            rows = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in r) + "</tr>"
                for r in cells[1:]
            )
            body.append(f"<table><tr>{head}</tr>{rows}</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "vertical-align:top}th{background:#eee}figure{margin:1.5em 0}"
        "figcaption{font-size:0.92em;color:#333;margin-top:0.3em}nav{background:#f6f6f6;"
        "padding:0.5em 1.5em;border:1px solid #ddd}"
    )
    contents = f"<nav><b>Contents</b><ol>{''.join(toc)}</ol></nav>"
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
        f"<style>{style}</style></head><body><h1>{title}</h1>{contents}{''.join(body)}"
        "</body></html>\n"
    )


# ---------------------------------------------------------------------------------------------
# The job


def _claims(res: Mapping[str, Any], blocked: list[str]) -> list[Claim]:
    """Judge every claim with both gain sets."""
    specs: list[tuple[str, str, str, Callable[[Mapping[str, Any]], Judgement]]] = [
        (
            "SMC-BS settles faster than LQR in every angle and position",
            "Scenario I, coupled model",
            "every one of the six 2 % settling times of SMC-BS shorter than LQR's",
            lambda g: faster_than_lqr(g["I"]["coupled"]["smc-bs"], g["I"]["coupled"]["lqr"]),
        ),
        (
            "SMC-BS has 0 % overshoot in all six signals",
            "Scenario I, coupled model",
            f"every overshoot below {ZERO_OVERSHOOT_PCT} % (0.0 % at the paper's one decimal)",
            lambda g: zero_overshoot(g["I"]["coupled"]["smc-bs"]),
        ),
        (
            "SMC-BS has 0 % overshoot in all six signals, within Table 2's settling times",
            "Scenario I, paper-literal eq. (6) reading",
            f"every overshoot below {ZERO_OVERSHOOT_PCT} % and every settling time at most "
            "Table 2's SMC-BS value",
            lambda g: zero_overshoot(g["I"]["paper-literal"]["smc-bs"], table2_settling=True),
        ),
        (
            "SMC-BS tracks better than classical backstepping",
            "Scenario II",
            "sum of the x, y, z RMS tracking errors of SMC-BS lower than backstepping's",
            lambda g: tracks_better(g["II"]["smc-bs"], g["II"]["backstepping"]),
        ),
        (
            "SMC-BS reaches the altitude in half the time of PID, with zero overshoot",
            "Scenario III",
            "z settling-time ratio SMC-BS / PID ≤ 0.5 and SMC-BS overshoot below "
            f"{ZERO_OVERSHOOT_PCT} %",
            lambda g: half_time_of_pid(g["III"]["smc-bs"]["z"], g["III"]["pid"]["z"]),
        ),
        (
            "noise and disturbance are invisible in the states",
            "Scenario IV",
            "after each signal's undisturbed settling time, the largest absolute with − without "
            f"difference below that signal's settling band ({SETTLING_BAND:.0%} of its step, in "
            "its unit)",
            lambda g: disturbance_invisible(g["IV"]["disturbance_effect"]),
        ),
    ]
    claims = []
    for claim, where, rule, judge in specs:
        d, t = judge(res["default"]), judge(res["tuned"])
        v, how = verdict(d, t)
        evidence_d = d.evidence
        if claim == "SMC-BS has 0 % overshoot in all six signals" and blocked:
            evidence_d += (
                f" From this initial state {' and '.join(blocked)} cannot reach its target "
                "unless an angle overshoots (proof below), so the rule must fail here."
            )
        claims.append(Claim(claim, where, rule, v, how, evidence_d, t.evidence))
    return claims


def _proof(blocked: list[str], initial: np.ndarray) -> str:
    """The impossibility argument, stated for the axes :func:`blocked_positions` found."""
    if not blocked:
        return (
            "**Zero overshoot in every signal is not ruled out** from this initial state: the "
            "sign argument of the coupled model (each angle's sine keeps its sign without "
            "overshoot, which fixes the sign of a thrust direction) blocks no position axis."
        )
    angles = ", ".join(
        f"{n} = {_fmt(float(initial[i]))}" for n, i in (("φ", 0), ("θ", 2), ("ψ", 4))
    )
    axes = " and ".join(blocked)
    return (
        f"**Why zero overshoot in every signal is impossible in the coupled model "
        f"(Scenario I).** From {angles} rad, no overshoot keeps each angle between its start and "
        "0, so each sine keeps the sign it starts with and every cosine stays positive. Then "
        "in u_x = cφ sθ cψ + sφ sψ and u_y = cφ sθ sψ − sφ cψ a direction whose two terms share "
        "one sign σ keeps it: σ u ≥ 0. With U1 ≥ 0 (rotors cannot pull), ÿ = u_y U1/m − "
        "(K6 l/m) ẏ from rest gives σ ẏ ≥ 0: the axis can only move towards σ. This blocks "
        f"{axes}, whose target lies the other way, so some angle must overshoot for it to "
        "return. In the paper-literal reading u_x, u_y are inputs and the argument does not "
        "apply."
    )


def _run_set(
    gains: Mapping[str, Mapping[str, Any]], progress: Callable[[str], None], tag: str
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Every scenario with one gain set: (metrics, runs and the scenarios they came from)."""
    met: dict[str, Any] = {"I": {}}
    runs: dict[str, Any] = {"I": {}}
    one = with_gains(scenarios.load("I"), gains)
    for variant in ("coupled", "paper-literal"):
        progress(f"Scenario I ({variant}, {tag} gains)")
        r = {c: one.run(c, variant=variant) for c in one.controllers}
        runs["I"][variant] = r
        met["I"][variant] = {c: regulation_metrics(x, one.initial_state) for c, x in r.items()}
    progress(f"Scenario II ({tag} gains)")
    two = with_gains(scenarios.load("II"), gains)
    runs["II"] = {c: two.run(c) for c in two.controllers}
    met["II"] = {c: segment_metrics(x) for c, x in runs["II"].items()}
    progress(f"Scenario III ({tag} gains)")
    three = with_gains(scenarios.load("III"), gains)
    runs["III"] = {c: three.run(c) for c in three.controllers}
    met["III"] = {
        c: {
            "z": step_info(
                x.t,
                x.state[:, 6],
                y_initial=float(three.initial_state[6]),
                y_final=float(x.reference[-1, SIGNAL_CHANNEL["z"], 0]),
            ).as_dict()
        }
        for c, x in runs["III"].items()
    }
    progress(f"Scenario IV ({tag} gains)")
    four = with_gains(scenarios.load("IV"), gains)
    runs["IV"] = {case.name: four.run("smc-bs", case) for case in four.cases}
    clean_case, disturbed_case = _iv_cases(four)
    clean, disturbed = runs["IV"][clean_case.name], runs["IV"][disturbed_case.name]
    met["IV"] = {
        "metrics": {n: regulation_metrics(x, four.initial_state) for n, x in runs["IV"].items()},
        "disturbance_effect": disturbance_effect(clean, disturbed, four.initial_state),
    }
    runs["scenarios"] = {"I": one, "II": two, "III": three, "IV": four}
    return met, runs


def _final_reference(result: SimResult) -> np.ndarray:
    """The state a run's reference ends at (positions and angles; rates 0), shape (12,)."""
    r = result.reference[-1, :, 0]
    target = np.zeros(12)
    for signal, i in SIGNAL_INDEX.items():
        target[i] = r[SIGNAL_CHANNEL[signal]]
    return target


def _iv_cases(four: Scenario) -> tuple[Case, Case]:
    """Scenario IV's case without noise and disturbance, and the first one with them."""
    clean = next(c for c in four.cases if c.noise is None and c.disturbance is None)
    disturbed = next(c for c in four.cases if c is not clean)
    return clean, disturbed


CHANNEL_UNITS = {"phi": "rad/s²", "theta": "rad/s²", "psi": "rad/s²", "z": "m/s²", "x": "m/s²",
                 "y": "m/s²"}  # fmt: skip
SYMBOLS = {"phi": "φ", "theta": "θ", "psi": "ψ", "z": "z", "x": "x", "y": "y"}


def noise_and_disturbance(case: Case) -> str:
    """Scenario IV's noise and disturbance in words, read from the scenario's case."""
    parts = []
    if case.noise is not None:
        variances = ", ".join(
            f"{SYMBOLS.get(k, k)} {v:.3g} rad²" for k, v in case.noise.variance.items()
        )
        period = case.noise.sample_period
        parts.append(
            f"Noise ({case.name!r}): variances {variances} per sample, a new sample every "
            f"{period * 1e3:g} ms ({1.0 / period:g} Hz) on the measured angles (the paper's "
            "'mW' read as variances); its effect scales with the sample rate (power spectral "
            "density = variance × sample period)."
        )
    if case.disturbance is not None:
        terms = [
            f"{w.amplitude:g} sin({w.omega:g} t{f' + {w.phase:g}' if w.phase else ''}) "
            f"{CHANNEL_UNITS.get(w.channel, '')} on the {SYMBOLS.get(w.channel, w.channel)} "
            "acceleration"
            for w in case.disturbance.sinusoids
        ]
        terms += [
            f"a bias of {v:g} {CHANNEL_UNITS.get(k, '')} on the {SYMBOLS.get(k, k)} acceleration"
            for k, v in case.disturbance.bias.items()
        ]
        parts.append(f"Disturbance: {'; '.join(terms) or 'none'}.")
    return " ".join(parts) or f"Case {case.name!r} has neither noise nor disturbance."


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


# ---------------------------------------------------------------------------------------------
# Model mismatch: each controller again on the rigid body, with motor lag and a delayed,
# sampled measurement

MISMATCH_SCENARIOS = ("I", "helix", "figure8", "figure8-fast", "waypoints")
MISMATCH_CONTROLLERS = PAPER_CONTROLLERS
MISMATCH_PLANT = "rigid-body"
MOTOR_LAG_S = 0.02  # tau_m of the mismatched vehicle [s]
DELAY_S = 0.002  # measurement delay asked for [s]
CONTROL_PERIOD_S = 0.001  # control period asked for [s]; the delay needs sampled control
# Per kind of scenario: the main metric (ranked by the verdict) and a second one, each as
# (key, words, unit).
MISMATCH_METRICS = {
    "regulation": (
        ("settled_by_s", "last settling time", "s"),
        ("largest_overshoot_pct", "largest overshoot", "%"),
    ),
    "tracking": (
        ("rms_position_error_m", "RMS position error", "m"),
        ("max_position_error_m", "max position error", "m"),
    ),
}
STATUS_WORDS = {
    Status.COMPLETED: "completed",
    Status.DIVERGED: "diverged",
    Status.LEFT_ENVELOPE: "left the envelope",
    Status.UNSTABLE: "unstable",
}


@dataclass(frozen=True)
class MismatchSetting:
    """What the mismatched runs change: plant, motor lag, control period and delay."""

    dt: float  # the scenario's integration step [s]
    plant: str = MISMATCH_PLANT
    tau_m: float = MOTOR_LAG_S  # motor time constant [s]
    control_period: float = CONTROL_PERIOD_S  # [s], a whole multiple of dt
    delay: int = 2  # measurement delay [control periods]
    adjusted: bool = False  # control period or delay differ from the ones asked for

    @property
    def delay_s(self) -> float:
        """The measurement delay [s]."""
        return self.delay * self.control_period


def mismatch_setting(
    dt: float,
    control_period: float = CONTROL_PERIOD_S,
    delay_s: float = DELAY_S,
    tau_m: float = MOTOR_LAG_S,
) -> MismatchSetting:
    """The mismatch for a scenario integrated with step ``dt`` [s].

    The control period is the smallest whole multiple of ``dt`` at or above ``control_period``;
    the delay the whole number of those periods nearest ``delay_s`` (at least one).
    """
    steps = max(1, math.ceil(control_period / dt - 1e-9))
    period = steps * dt
    delay = max(1, round(delay_s / period))
    adjusted = not (math.isclose(period, control_period) and math.isclose(delay * period, delay_s))
    return MismatchSetting(dt, MISMATCH_PLANT, tau_m, period, delay, adjusted)


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3g} ms"


def setting_text(scenario: Scenario, setting: MismatchSetting) -> str:
    """What the rigid-body runs of ``scenario`` change, in words, from the values used."""
    euler = (
        "continuous control (the law at every integrator stage)"
        if scenario.control_period is None
        else f"the law sampled every {_ms(scenario.control_period)}"
    )
    text = (
        f"plant {setting.plant!r} with tau_m = {_ms(setting.tau_m)} instead of the Euler plant "
        f"with instant rotors; the law sampled every {_ms(setting.control_period)} (held in "
        f"between) on the measurement {setting.delay} control period"
        f"{'s' if setting.delay != 1 else ''} ({_ms(setting.delay_s)}) old, instead of {euler}"
    )
    if setting.adjusted:
        text += (
            f" (asked for: {_ms(CONTROL_PERIOD_S)} and {_ms(DELAY_S)}; with dt = "
            f"{_ms(setting.dt)} the control period is the smallest multiple of dt at or above "
            f"{_ms(CONTROL_PERIOD_S)}, the delay the nearest whole number of periods)"
        )
    return text


def short_setting_text(setting: MismatchSetting) -> str:
    """The mismatch in a few words, for a table's caption."""
    text = (
        f"{setting.plant}, tau_m = {_ms(setting.tau_m)}, law sampled every "
        f"{_ms(setting.control_period)}, measurement delay {setting.delay} period"
        f"{'s' if setting.delay != 1 else ''} ({_ms(setting.delay_s)})"
    )
    if setting.adjusted:
        text += (
            f" — not the {_ms(CONTROL_PERIOD_S)} and {_ms(DELAY_S)} asked for: the control "
            f"period is the smallest multiple of dt = {_ms(setting.dt)} at or above "
            f"{_ms(CONTROL_PERIOD_S)}, the delay the nearest whole number of periods to "
            f"{_ms(DELAY_S)}"
        )
    return text


def run_mismatched(scenario: Scenario, name: str, setting: MismatchSetting) -> SimResult:
    """Controller ``name`` in ``scenario``'s first case, on the mismatched plant.

    Everything else (vehicle, gains, initial state, reference, integrator, step, duration,
    recording) is the scenario's; the controller is still designed for the vehicle without lag.
    """
    sampled = dataclasses.replace(
        scenario,
        plant=setting.plant,
        control_period=setting.control_period,
        measurement_delay=setting.delay,
    )
    return sampled.run(name, vehicle=dataclasses.replace(scenario.params, tau_m=setting.tau_m))


def _mismatch_task(scenario: Scenario, name: str, mismatched: bool) -> SimResult:
    """One run of the section: controller ``name`` on the mismatched plant, or on the Euler
    plant as the other sections run it."""
    if mismatched:
        return run_mismatched(scenario, name, mismatch_setting(scenario.dt))
    return scenario.run(name)


def run_summary(result: SimResult) -> str:
    """How a run ended, in a few words: status, when, where, and the events it met."""
    status = result.statuses()[0]
    text = STATUS_WORDS[status]
    if status is not Status.COMPLETED:
        x = np.atleast_1d(result.final_state)
        text += (
            f" at t = {_fmt(float(result.t_end))} s (φ = {_fmt(float(x[0]))}, θ = "
            f"{_fmt(float(x[2]))} rad, z = {_fmt(float(x[6]))} m)"
        )
    met = result.run_events()
    if met:
        text += "; " + ", ".join(
            f"{EVENT_WORDS.get(e.label, e.label)} from {_fmt(t)} s" for e, t in met
        )
    return text


def mismatch_metrics(scenario: Scenario, result: SimResult) -> dict[str, Any]:
    """The section's metrics of one run, its status, and what it ran into.

    A run that did not complete has no metrics (``None``): it is reported by its status.
    """
    status = result.statuses()[0]
    completed = status is Status.COMPLETED
    values: dict[str, Any] = {}
    if completed and scenario.is_tracking:
        settings = scenario.tracking
        values = tracking_metrics(result, settings.transient, settings.tolerance)
    elif completed:
        reg = regulation_metrics(result, scenario.initial_state)
        moved = {s: m for s, m in reg.items() if m.get("moved", True)}
        worst = max(moved, key=lambda s: float(moved[s]["overshoot_pct"]))
        values = {
            "settled_by_s": _last_settling(reg),
            "largest_overshoot_pct": float(moved[worst]["overshoot_pct"]),
            "largest_overshoot_signal": worst,
            "signals": reg,
        }
    return {
        "status": status.name.lower(),
        "completed": completed,
        "t_end_s": float(result.t_end),
        "summary": run_summary(result),
        "message": result.message(),
        "events": [{"event": e.label, "first_s": t} for e, t in result.run_events()],
        "chattering_per_s": chattering_index(result.t, result.inputs[:, :4])
        if result.t.size > 1
        else None,
        "metrics": values if completed else None,
    }


def relative_increase(euler: Mapping[str, Any], rigid: Mapping[str, Any], key: str) -> float | None:
    """(rigid − Euler) / Euler of metric ``key``: the table's relative change of one row.

    ``None`` (not ranked) where the Euler run gives no positive value to compare with;
    ``inf`` where the rigid-body run does not complete or never settles. The verdict ranks the
    absolute change instead (:func:`row_change`): divided by an Euler value near zero, a
    change the delay alone explains would look like thousands of percent.
    """
    base = None if euler["metrics"] is None else euler["metrics"].get(key)
    if base is None or not math.isfinite(float(base)) or float(base) <= 0.0:
        return None
    value = None if rigid["metrics"] is None else rigid["metrics"].get(key)
    if value is None or not math.isfinite(float(value)):
        return math.inf
    return (float(value) - float(base)) / float(base)


def row_score(row: Mapping[str, Any]) -> float | None:
    """A stored row's :func:`relative_increase` (JSON holds no infinity: ``rigid_fails``)."""
    if not row["ranked"]:
        return None
    return math.inf if row["rigid_fails"] else float(row["relative_increase"])


def row_change(row: Mapping[str, Any]) -> float | None:
    """A stored row's change of the main metric, rigid body − Euler, as the verdict ranks it.

    ``None`` (not ranked) where the Euler run gives no value; ``inf`` where the rigid-body run
    does not complete or never settles.
    """
    if not row["ranked"]:
        return None
    return math.inf if row["rigid_fails"] else float(row["main_change"])


@dataclass(frozen=True)
class Floor:
    """The change of a scenario's main metric below which two controllers count as equal."""

    value: float  # in the main metric's unit
    unit: str
    basis: str  # where the value comes from, in words


def path_speed_rms(path: Trajectory, times: np.ndarray) -> float:
    """RMS speed [m/s] of ``path`` over the sample ``times`` [s], from its own velocity."""
    velocity = path.position(times)[:, 1]
    return float(np.sqrt(np.mean(np.sum(velocity**2, axis=1))))


def verdict_floor(scenario: Scenario, setting: MismatchSetting) -> Floor:
    """The verdict's floor for ``scenario`` flown with the mismatch ``setting``.

    Tracking: measurement delay × the path's RMS speed over the tracking metrics' window (the
    recorded sample times from the end of the transient), the position error a vehicle that
    follows the measured position perfectly has from the stale measurement alone. Regulation
    (settling time): measurement delay + motor time constant, the dead time the mismatch adds
    to the loop (a first-order lag acts as a delay of its time constant at low frequency), and
    at least the time between recorded samples, which the settling time is read to.
    """
    sample = scenario.dt * scenario.record_every
    if isinstance(scenario.reference, Trajectory):
        times = np.arange(round(scenario.duration / sample) + 1) * sample
        speed = path_speed_rms(scenario.reference, times[times >= scenario.tracking.transient])
        return Floor(
            setting.delay_s * speed,
            "m",
            f"the {_ms(setting.delay_s)} measurement delay × the path's {_fmt(speed)} m/s RMS "
            f"speed after the {_fmt(scenario.tracking.transient)} s transient, the error the "
            "stale measurement alone explains",
        )
    lag = setting.delay_s + setting.tau_m
    return Floor(
        max(lag, sample),
        "s",
        f"the {_ms(setting.delay_s)} measurement delay + the {_ms(setting.tau_m)} motor time "
        "constant, the dead time the mismatch alone adds to the loop, and at least the "
        f"{_ms(sample)} between recorded samples, the settling time's resolution",
    )


@dataclass(frozen=True)
class Ranking:
    """Which controllers degrade most and which least, by the section's rule."""

    worst: list[str]
    least: list[str]
    text: str


def _pct(score: float) -> str:
    return "fails" if math.isinf(score) else f"{_signed(100.0 * score)} %"


def _names(items: list[str]) -> str:
    labels = [_label(c) for c in items]
    if len(labels) < 2:
        return labels[0] if labels else "none"
    return f"{', '.join(labels[:-1])} and {labels[-1]}"


def _changes_text(items: list[str], changes: Mapping[str, float], unit: str) -> str:
    return _names([f"{_label(c)} ({_signed(changes[c])} {unit})" for c in items])


def scenario_ranking(
    changes: Mapping[str, float | None],
    metric: str,
    floor: Floor,
    flown: Mapping[str, float] | None = None,
) -> Ranking:
    """The verdict of one scenario from each controller's change (:func:`row_change`).

    Two changes of ``metric`` differ where they are more than ``floor`` apart. Degrades most:
    the controllers whose change is within the floor of the largest and more than the floor
    above the smallest; degrades least: those within the floor of the smallest and more than
    the floor below the largest; no controller differs where the largest and the smallest are
    within the floor. A rigid-body run that fails counts as an unbounded change: of several
    that fail, the one that ends first (``flown``: the time each rigid-body run lasted [s])
    degrades most, ties all named, and degrades least is found among the runs that complete.
    A controller without a change is not ranked.
    """
    ranked = {c: s for c, s in changes.items() if s is not None}
    unranked = [c for c, s in changes.items() if s is None]
    unit = floor.unit
    rule = (
        f"rule: the change of the {metric} from the Euler to the rigid-body run; two changes "
        f"differ only where more than the floor of {_fmt(floor.value)} {unit} apart "
        f"({floor.basis}); a rigid-body run that fails (does not complete, or never settles) "
        "counts as unbounded, and of several failing the first to end degrades most"
    )
    tail = f"; not ranked (no Euler value to compare with): {_names(unranked)}" if unranked else ""
    if not ranked:
        return Ranking([], [], f"No controller can be ranked ({rule}): no Euler run to compare.")
    finite = {c: s for c, s in ranked.items() if math.isfinite(s)}
    failed = [c for c in ranked if c not in finite]
    if failed:
        lasted = flown or {}
        first = min(lasted.get(c, 0.0) for c in failed)
        worst = [c for c in failed if lasted.get(c, 0.0) == first]
        how = f"fails: ends first, after {_fmt(first)} s" if first > 0 else "fails"
        text = f"Degrades most ({rule}): {_names(worst)} ({how})"
        if len(failed) > len(worst):
            text += f"; failing too: {_names([c for c in failed if c not in worst])}"
        least = [c for c, s in finite.items() if s <= min(finite.values()) + floor.value]
        if least:
            text += f"; degrades least: {_changes_text(least, finite, unit)}"
        else:
            text += "; none degrades least: every ranked rigid-body run fails"
        return Ranking(worst, least, text + tail + ".")
    high, low = max(finite.values()), min(finite.values())
    if high - low <= floor.value:
        order = sorted(finite, key=lambda c: finite[c])
        return Ranking(
            [],
            [],
            f"No controller differs ({rule}): every change lies within the floor of every "
            f"other, from {_changes_text(order[:1], finite, unit)} to "
            f"{_changes_text(order[-1:], finite, unit)}{tail}.",
        )
    worst = [c for c, s in finite.items() if s >= high - floor.value and s > low + floor.value]
    least = [c for c, s in finite.items() if s <= low + floor.value and s < high - floor.value]
    text = (
        f"Degrades most ({rule}): {_changes_text(worst, finite, unit)}; degrades least: "
        f"{_changes_text(least, finite, unit)}"
    )
    return Ranking(worst, least, text + tail + ".")


def overall_ranking(
    per_scenario: Mapping[str, tuple[Mapping[str, float | None], Ranking]],
) -> Ranking:
    """The verdict over all scenarios, from each scenario's changes and verdict.

    Degrades most: the controller whose rigid-body runs fail in the most scenarios, ties broken
    by the most scenarios whose verdict names it degrading most less those naming it degrading
    least. Degrades least: the fewest failures, ties broken by the same count, lowest first.
    No controller differs where every controller has the same failures and count.
    """
    names = list(dict.fromkeys(c for changes, _ in per_scenario.values() for c in changes))
    stats: dict[str, tuple[int, int, int, int]] = {}
    for c in names:
        scored = [
            (changes[c], r) for changes, r in per_scenario.values() if changes.get(c) is not None
        ]
        fails = sum(1 for v, _ in scored if v is not None and math.isinf(v))
        named_most = sum(1 for _, r in scored if c in r.worst)
        named_least = sum(1 for _, r in scored if c in r.least)
        stats[c] = (fails, len(scored), named_most, named_least)
    ranked = {c: s for c, s in stats.items() if s[1] > 0}
    rule = (
        "rule: most scenarios whose rigid-body run fails, then the most scenarios whose verdict "
        "names it degrading most less those naming it degrading least; degrades least: the "
        "fewest failures, then the lowest such count"
    )
    if not ranked:
        return Ranking([], [], f"Overall ({rule}): no controller can be ranked.")

    def key(c: str) -> tuple[int, int]:
        fails, _, most, least = ranked[c]
        return fails, most - least

    def said(c: str) -> str:
        fails, n, most, least = ranked[c]
        return (
            f"{_label(c)} (fails in {fails} of {n} ranked scenarios; named degrading most in "
            f"{most}, least in {least})"
        )

    top, bottom = max(key(c) for c in ranked), min(key(c) for c in ranked)
    if top == bottom:
        return Ranking(
            [],
            [],
            f"Overall ({rule}): no controller differs: {' and '.join(said(c) for c in ranked)}.",
        )
    worst = [c for c in ranked if key(c) == top]
    least = [c for c in ranked if key(c) == bottom]
    return Ranking(
        worst,
        least,
        f"Overall ({rule}): degrades most {' and '.join(said(c) for c in worst)}; degrades "
        f"least {' and '.join(said(c) for c in least)}.",
    )


def model_mismatch(
    chosen: Mapping[str, Scenario],
    controllers: Mapping[str, tuple[str, ...]],
    euler: Mapping[tuple[str, str], SimResult],
    mismatched: Mapping[tuple[str, str], SimResult],
) -> dict[str, Any]:
    """The section's numbers (results.json's ``model_mismatch``) from the runs.

    Parameters
    ----------
    chosen : mapping of scenario name to Scenario
    controllers : mapping of scenario name to the controllers flown in it
    euler, mismatched : mapping of (scenario, controller) to SimResult
        The runs on the Euler plant and on the mismatched rigid body.
    """
    out: dict[str, Any] = {"scenarios": {}}
    verdicts: dict[str, tuple[dict[str, float | None], Ranking]] = {}
    for name, scenario in chosen.items():
        kind = "tracking" if scenario.is_tracking else "regulation"
        (key, words, unit), (key2, _, _) = MISMATCH_METRICS[kind]
        setting = mismatch_setting(scenario.dt)
        rows = []
        for c in controllers[name]:
            e = mismatch_metrics(scenario, euler[name, c])
            r = mismatch_metrics(scenario, mismatched[name, c])
            row: dict[str, Any] = {"controller": c, "euler": e, "rigid_body": r}
            for k, tag in ((key, "main"), (key2, "second")):
                a = None if e["metrics"] is None else e["metrics"].get(k)
                b = None if r["metrics"] is None else r["metrics"].get(k)
                row[f"{tag}_change"] = None if a is None or b is None else float(b) - float(a)
            score = relative_increase(e, r, key)
            row["ranked"] = score is not None
            row["rigid_fails"] = score is not None and math.isinf(score)
            row["relative_increase"] = None if row["rigid_fails"] else score
            rows.append(row)
        changes = {row["controller"]: row_change(row) for row in rows}
        flown = {row["controller"]: float(row["rigid_body"]["t_end_s"]) for row in rows}
        floor = verdict_floor(scenario, setting)
        ranking = scenario_ranking(changes, f"{words} [{unit}]", floor, flown)
        verdicts[name] = changes, ranking
        out["scenarios"][name] = {
            "title": scenario.title,
            "kind": kind,
            "main_metric": key,
            "ranked_by": f"{words} [{unit}]",
            "second_metric": key2,
            "setting": asdict(setting),
            "changed": setting_text(scenario, setting),
            "short": short_setting_text(setting),
            "duration_s": scenario.duration,
            "rows": rows,
            "floor": asdict(floor),
            "degrades_most": ranking.worst,
            "degrades_least": ranking.least,
            "verdict": ranking.text,
        }
    overall = overall_ranking(verdicts)
    out["overall"] = {
        "degrades_most": overall.worst,
        "degrades_least": overall.least,
        "verdict": overall.text,
    }
    return out


def _cell(run: Mapping[str, Any], key: str) -> Any:
    """A metric cell: the value, or how the run ended where it did not complete."""
    if run["metrics"] is None:
        return STATUS_WORDS[Status[run["status"].upper()]]
    value = run["metrics"].get(key)
    return None if value is None else float(value)


def mismatch_rows(section: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One table row per controller of one scenario of the section."""
    (key, words, unit), (key2, words2, unit2) = MISMATCH_METRICS[section["kind"]]
    rows = []
    for row in section["rows"]:
        e, r = row["euler"], row["rigid_body"]
        score = row_score(row)
        rows.append(
            {
                "controller": _label(row["controller"]),
                f"Euler: {words} ({unit})": _cell(e, key),
                f"rigid body: {words} ({unit})": _cell(r, key),
                "change": "—" if row["main_change"] is None else _signed(row["main_change"]),
                "relative": "—" if score is None else _pct(score),
                f"Euler: {words2} ({unit2})": _cell(e, key2),
                f"rigid body: {words2} ({unit2})": _cell(r, key2),
                f"change, {words2}": "—"
                if row["second_change"] is None
                else _signed(row["second_change"]),
                "rigid-body run": r["summary"],
            }
        )
    return rows


def _mismatch_blocks(
    mismatch: Mapping[str, Any], reused: list[tuple[str, str]]
) -> list[tuple[str, str]]:
    """The report's "Model mismatch" section; ``reused``: the (scenario, controller) Euler
    runs taken from the other sections."""
    blocks: list[tuple[str, str]] = [("h", "Model mismatch")]
    by_scenario: dict[str, list[str]] = {}
    for n, c in reused:
        by_scenario.setdefault(n, []).append(c)
    taken = [f"Scenario {n} with {_names(cs)}" for n, cs in by_scenario.items()]
    first = next(iter(mismatch["scenarios"].values()))
    blocks.append(
        (
            "p",
            "Every controller, with its default gains, flown a second time on a plant it was not "
            f"designed on: {first['changed']}. The rigid body is Newton–Euler with a unit "
            "quaternion, body rates and the rotors' gyroscopic torque; the controllers see its "
            "12 Euler-angle states as before. Everything else is each scenario's own (vehicle, "
            "gains, initial state, reference, integrator, step, duration); the controllers are "
            "still designed for the vehicle without motor lag. Euler runs reused from the "
            f"sections above: {_list(taken)}; the others are run here the same way. A run that "
            "does not complete has no metric: its cell says how it ended.",
        )
    )
    for name, sc in mismatch["scenarios"].items():
        rows = mismatch_rows(sc)
        blocks += [
            ("h", f"Model mismatch — {sc['title']}"),
            (
                "p",
                f"Scenario {name}, {_fmt(float(sc['duration_s']))} s at dt = "
                f"{_ms(float(sc['setting']['dt']))}; rigid-body runs: {sc['short']}. Change: "
                "rigid body − Euler; relative: change / Euler value of the first metric (not "
                "what the verdict ranks: an Euler value near zero makes any change look large); "
                "“fails”: the rigid-body run does not complete, or never settles.",
            ),
            ("table", _markdown_table(rows, list(rows[0]))),
            ("p", f"**Verdict, Scenario {name}.** {sc['verdict']}"),
        ]
    blocks.append(("p", f"**Verdict, model mismatch.** {mismatch['overall']['verdict']}"))
    return blocks


def _start_mismatch(
    pool: Executor | None, reused: Collection[tuple[str, str]]
) -> dict[tuple[str, str, bool], Any]:
    """The section's runs, keyed (scenario, controller, mismatched): every mismatched run, and
    the Euler runs not in ``reused`` (those another section runs anyway).

    With a pool they are futures run in its processes, beside the other sections (compiling
    the rigid-body kernels takes most of their time, on a core the other sections leave
    idle); the mismatched runs go first, so that the Euler kernels the other sections compile
    meanwhile are in the cache when the Euler runs here start. Without a pool they run here.
    """
    loaded = {name: scenarios.load(name) for name in MISMATCH_SCENARIOS}
    jobs = [
        (name, c, mismatched)
        for mismatched in (True, False)
        for name in MISMATCH_SCENARIOS
        for c in MISMATCH_CONTROLLERS
        if mismatched or (name, c) not in reused
    ]
    if pool is None:
        return {job: _mismatch_task(loaded[job[0]], job[1], job[2]) for job in jobs}
    return {job: pool.submit(_mismatch_task, loaded[job[0]], job[1], job[2]) for job in jobs}


def reproduce(
    directory: Path, progress: Callable[[str], None] = lambda message: None
) -> Reproduction:
    """Run the four scenarios with both gain sets; write figures, tables and the report."""
    out = Reproduction(Path(directory))
    d = out.directory
    shipped = tuned_gains()
    tuned = {c: shipped["gains"][c] for c in PAPER_CONTROLLERS}
    # Scenario I's coupled runs with the default gains are the model-mismatch section's Euler
    # runs of Scenario I: they are reused, not run again.
    reused = {("I", c) for c in scenarios.load("I").controllers if c in MISMATCH_CONTROLLERS}
    workers = min(4, os.cpu_count() or 1)
    context = multiprocessing.get_context("spawn")  # as figures.draw_all: no fork of numba
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending = _start_mismatch(pool, reused)
        met, runs = {}, {}
        for tag, gains in (("default", {}), ("tuned", tuned)):
            met[tag], runs[tag] = _run_set(gains, progress, tag)
        progress("model mismatch")
        done = {job: future.result() for job, future in pending.items()}
    euler = {(n, c): r for (n, c, m), r in done.items() if not m}
    euler.update({(n, c): runs["default"]["I"]["coupled"][c] for n, c in reused})
    mismatch = model_mismatch(
        {name: scenarios.load(name) for name in MISMATCH_SCENARIOS},
        {name: MISMATCH_CONTROLLERS for name in MISMATCH_SCENARIOS},
        euler,
        {(n, c): r for (n, c, m), r in done.items() if m},
    )
    sc = runs["default"]["scenarios"]
    one, four = sc["I"], sc["IV"]
    blocked = blocked_positions(
        one.initial_state, _final_reference(runs["default"]["I"]["coupled"]["smc-bs"]), "coupled"
    )
    out.claims = _claims(met, blocked)

    progress("figures and events")
    drawings: list[figures.Drawing] = []

    def draw(function: Callable[..., list[Path]], *args: Any, **kwargs: Any) -> None:
        drawings.append((function, args, kwargs))

    blocks_events: list[tuple[str, str]] = []
    tables: list[tuple[str, str]] = []
    figs: dict[str, Path] = {}
    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        r = runs["default"]["I"][variant]
        ev = _events(one, r, variant, None)
        opts = _figure_options(ev)
        untracked = (0, 2) if variant == "coupled" else ()
        draw(
            figures.plot_responses,
            r, d / f"fig2_{tag}",
            title=f"Fig. 2 — {one.title}\n{variant} model, default gains",
            untracked=untracked, **opts,
        )  # fmt: skip
        draw(
            figures.plot_inputs,
            r, d / f"inputs_I_{tag}",
            title=f"Inputs — {one.title}\n{variant} model, default gains",
            shading=opts["shading"], params=one.params,
        )  # fmt: skip
        figs[f"fig2_{tag}"] = d / f"fig2_{tag}.png"
        figs[f"inputs_I_{tag}"] = d / f"inputs_I_{tag}.png"
        blocks_events += _event_blocks(
            f"Scenario I, {variant} model", ev, met["default"]["I"][variant], {}
        )
    rt = runs["tuned"]["I"]["coupled"]
    ev_t = _events(runs["tuned"]["scenarios"]["I"], rt, "coupled", None)
    draw(
            figures.plot_responses,
        rt, d / "fig2_coupled_tuned", title=f"{one.title}\ncoupled model, tuned gains",
        untracked=(0, 2), **_figure_options(ev_t),
    )  # fmt: skip
    figs["fig2_coupled_tuned"] = d / "fig2_coupled_tuned.png"

    two = sc["II"]
    r2 = runs["default"]["II"]
    ev2 = _events(two, r2, "coupled", None)
    opts2 = _figure_options(ev2)
    draw(
            figures.plot_responses,
        r2, d / "fig3_positions", title=f"Fig. 3 — positions\n{two.title}",
        signals=[figures.SIGNALS[i] for i in (5, 3, 4)], shading=opts2["shading"],
    )  # fmt: skip
    draw(
            figures.plot_responses,
        r2, d / "fig4_angles", title=f"Fig. 4 — angles\n{two.title}",
        signals=figures.SIGNALS[:3],
        untracked=(0, 2), **opts2,
    )  # fmt: skip
    figs["fig3_positions"], figs["fig4_angles"] = d / "fig3_positions.png", d / "fig4_angles.png"
    seg_settle = {
        c: {s: {"settling_time_s": _segments_settled(m[s])} for s in ("x", "y", "z", "yaw")}
        for c, m in met["default"]["II"].items()
    }
    blocks_events += _event_blocks("Scenario II", ev2, seg_settle, {})

    three = sc["III"]
    r3 = runs["default"]["III"]
    ev3 = _events(three, r3, "coupled", None)
    draw(
            figures.plot_responses,
        r3, d / "fig5_altitude", title=f"Fig. 5 — altitude\n{three.title}",
        signals=[figures.SIGNALS[5]], shading=_figure_options(ev3)["shading"],
    )  # fmt: skip
    figs["fig5_altitude"] = d / "fig5_altitude.png"
    blocks_events += _event_blocks("Scenario III", ev3, met["default"]["III"], {})

    r4 = runs["default"]["IV"]
    clean_case, disturbed_case = _iv_cases(four)
    ev4 = _events(four, r4, four.variant, "smc-bs")
    effect = met["default"]["IV"]["disturbance_effect"]
    bands = {SIGNAL_INDEX[s]: e["band"] for s, e in effect.items()}
    after = {SIGNAL_INDEX[s]: e["after_s"] for s, e in effect.items()}
    for stem, title, signals in (
        ("fig6_angles", f"Fig. 6 — angles, SMC-BS\n{four.title}", figures.SIGNALS[:3]),
        ("fig7_altitude", f"Fig. 7 — altitude, SMC-BS\n{four.title}", [figures.SIGNALS[5]]),
    ):
        draw(
            figures.plot_difference,
            r4, d / stem, baseline=clean_case.name, title=title, signals=signals,
            bands=bands, after=after,
        )  # fmt: skip
        figs[stem] = d / f"{stem}.png"
    sliding = {name: sliding_variables(x, SMCBSGains()) for name, x in r4.items()}
    draw(
        figures.plot_series,
        r4[clean_case.name].t,
        sliding,
        d / "sliding_IV",
        title=f"SMC-BS sliding variables s = ė + α e\n{four.title}",
        units={"roll": "rad/s", "pitch": "rad/s", "yaw": "rad/s", "z": "m/s"},
        controller="smc-bs",
    )
    draw(
        figures.plot_inputs,
        r4,
        d / "inputs_IV",
        title=f"Inputs, SMC-BS\n{four.title}",
        shading=_figure_options(ev4)["shading"],
        params=four.params,
    )
    figs["sliding_IV"], figs["inputs_IV"] = d / "sliding_IV.png", d / "inputs_IV.png"
    noisy = {c.name: c.noise is not None for c in four.cases}
    blocks_events += _event_blocks("Scenario IV (SMC-BS)", ev4, met["default"]["IV"]["metrics"],
                                   noisy)  # fmt: skip

    out.files += figures.draw_all(drawings)

    res_json = {
        "gain_sets": {
            tag: {
                "scenarios": {
                    "I": met[tag]["I"]["coupled"],
                    "I-paper-literal": met[tag]["I"]["paper-literal"],
                    "II": met[tag]["II"],
                    "III": met[tag]["III"],
                    "IV": met[tag]["IV"]["metrics"],
                },
                "scenario_IV_disturbance_effect": met[tag]["IV"]["disturbance_effect"],
            }
            for tag in GAIN_SETS
        },
        "scenarios": {
            "I": met["default"]["I"]["coupled"],
            "I-paper-literal": met["default"]["I"]["paper-literal"],
            "II": met["default"]["II"],
            "III": met["default"]["III"],
            "IV": met["default"]["IV"]["metrics"],
        },
        "scenario_IV_disturbance_effect": effect,
        "model_mismatch": mismatch,
        "claims": [asdict(c) for c in out.claims],
        "events": {
            "I": {
                v: {k: e["rows"] for k, e in _events(one, runs["default"]["I"][v], v, None).items()}
                for v in ("coupled", "paper-literal")
            },
            "II": {k: e["rows"] for k, e in ev2.items()},
            "III": {k: e["rows"] for k, e in ev3.items()},
            "IV": {k: e["rows"] for k, e in ev4.items()},
        },
        "model_variants": ["coupled", "paper-literal"],
        "parameters": asdict(one.params),
        "gains": {c: _gains(one.controller(c)) for c in PAPER_CONTROLLERS},
        "tuned": shipped,
        "seeds": {"IV": four.seed},
        "versions": {
            "quadtrack": quadtrack.__version__,
            "numpy": np.__version__,
            "numba": version("numba"),
            "python": platform.python_version(),
        },
    }
    out.results = res_json
    out.files.append(write_json(d / "results.json", res_json))

    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        rows = _table2_rows(met["default"]["I"][variant])
        with atomic_path(d / f"table2_{tag}.csv") as tmp, tmp.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        out.files.append(d / f"table2_{tag}.csv")
        table = _markdown_table(_table2_wide(rows), ["quantity", "controller", *SIGNAL_INDEX])
        out.files.append(
            write_text(
                d / f"table2_{tag}.md",
                f"# Table 2, {variant} model\n\n{table}\n\n{TABLE2_NOTE}\n",
            )
        )
        tables += [
            ("h", f"Table 2 — Scenario I, {variant} model, default gains"),
            ("table", table),
            ("p", TABLE2_NOTE),
            ("img", str(figs[f"fig2_{tag}"])),
            ("img", str(figs[f"inputs_I_{tag}"])),
        ]
    tuned_rows = _table2_rows(met["tuned"]["I"]["coupled"])
    tables += [
        ("h", "Table 2 — Scenario I, coupled model, tuned gains"),
        (
            "table",
            _markdown_table(_table2_wide(tuned_rows), ["quantity", "controller", *SIGNAL_INDEX]),
        ),
        ("p", TABLE2_NOTE),
        ("img", str(figs["fig2_coupled_tuned"])),
    ]
    claim_rows = [
        {
            "claim": f"{c.claim} ({c.where})",
            "rule": c.rule,
            "verdict": f"**{c.verdict}**: {c.how}",
            "default gains": c.default,
            "tuned gains": c.tuned,
        }
        for c in out.claims
    ]
    blocks: list[tuple[str, str]] = [
        ("h", "The paper's claims"),
        ("p", _gain_sets_text(shipped)),
        (
            "table",
            _markdown_table(
                claim_rows, ["claim", "rule", "verdict", "default gains", "tuned gains"]
            ),
        ),
        ("p", _proof(blocked, one.initial_state)),
        ("p", _objective_text(shipped)),
        (
            "table",
            _markdown_table(
                _objective_rows(shipped), ["controller", "objective, default", "objective, tuned"]
            ),
        ),
        *tables,
        ("h", "Scenario II — tracking"),
        ("img", str(figs["fig3_positions"])),
        ("img", str(figs["fig4_angles"])),
        ("h", "Scenario III — altitude"),
        ("img", str(figs["fig5_altitude"])),
        ("h", "Scenario IV — noise and disturbance"),
        ("p", noise_and_disturbance(disturbed_case)),
        ("img", str(figs["fig6_angles"])),
        ("img", str(figs["fig7_altitude"])),
        ("img", str(figs["sliding_IV"])),
        ("img", str(figs["inputs_IV"])),
        *_mismatch_blocks(mismatch, sorted(reused)),
        ("h", "Events: what the runs ran into"),
        ("p", _EVENTS_NOTE),
        *blocks_events,
    ]
    blocks = [*introduction(sc, d), *blocks, *GLOSSARY_BLOCKS]
    md = ["# quadtrack reproduction of 'Tracking Control Design for Quadrotor UAV'", ""]
    md += ["Contents: " + " · ".join(text for kind, text in blocks if kind == "h"), ""]
    for kind, text in blocks:
        if kind == "img":
            stem = Path(text).stem
            md.append(f"![{stem}]({Path(text).name})")
            md.append("")
            md.append(f"*{stem}.* {FIGURE_CAPTIONS.get(stem, '')}".rstrip())
        elif kind == "list":
            md.append("\n".join(f"- {line}" for line in text.splitlines()))
        else:
            md.append(f"## {text}" if kind == "h" else text)
        md.append("")
    out.files.append(write_text(d / "report.md", "\n".join(md)))
    out.files.append(write_text(d / "report.html", _html(blocks, "quadtrack reproduction")))
    return out


def _controllers_doc(directory: Path | None) -> str:
    """``docs/controllers.md`` as a link relative to the report's ``directory`` where the
    source checkout holds it (a report written inside the checkout, say to ``quadtrack-out``,
    links ``../docs/controllers.md``), else as the repository path."""
    doc = Path(quadtrack.__file__).resolve().parents[2] / "docs" / "controllers.md"
    if directory is None or not doc.is_file():
        return "`docs/controllers.md` of the quadtrack repository"
    link = Path(os.path.relpath(doc, Path(directory).resolve())).as_posix()
    return f"[docs/controllers.md]({link})"


# What each paper scenario asks of a controller, one clause (the numbers are the files' titles).
SCENARIO_PURPOSE = {
    "I": "regulation from a large tilt back to hover at the origin (Table 2 and Fig. 2)",
    "II": "tracking a sequence of position and yaw steps (Figs. 3 and 4)",
    "III": "an altitude step from the ground (Fig. 5)",
    "IV": "the attitude and altitude step of Figs. 6 and 7, once without and once with "
    "measurement noise on the angles and a sin(2t) disturbance on z",
}
CONTROLLER_LINES = {
    "smc-bs": "the paper's sliding-mode control with backstepping (SMC-BS), the law under test",
    "lqr": "a linear-quadratic regulator designed on the model linearised at hover",
    "backstepping": "integrator backstepping (Bouabdallah & Siegwart, 2005), the paper's "
    "reference [20]",
    "pid": "cascaded PID: a position loop commanding roll and pitch to an attitude loop",
}


def introduction(
    scenarios_: Mapping[str, Scenario], directory: Path | None = None
) -> list[tuple[str, str]]:
    """The report's opening: the paper, what is checked, the scenarios and the controllers
    (``directory``: where the report is written, for the link to the controllers' page)."""
    rows = []
    for name in ("I", "II", "III", "IV"):
        sc = scenarios_[name]
        x0 = sc.initial_state
        start = (
            f"starts at roll, pitch, yaw = {_fmt(x0[0])}, {_fmt(x0[2])}, {_fmt(x0[4])} rad and "
            f"x, y, z = {_fmt(x0[8])}, {_fmt(x0[10])}, {_fmt(x0[6])} m, at rest"
        )
        rows.append(
            f"**Scenario {name}**: {SCENARIO_PURPOSE[name]}. It {start}; in short: "
            f"{sc.title.split(': ', 1)[-1]}. Flown by {' and '.join(sc.controllers)} for "
            f"{sc.duration:g} s."
        )
    controllers = [f"**{c}**: {line}." for c, line in CONTROLLER_LINES.items()]
    return [
        ("h", "What this report is"),
        (
            "p",
            "The paper: *Tracking Control Design for Quadrotor Unmanned Aerial Vehicle* "
            "(the text the project works from gives its title, abstract and keywords — "
            "quadrotor UAV, backstepping control, sliding mode control, Lyapunov stability — "
            "but not its authors, journal or year). It proposes a sliding-mode controller "
            "built by backstepping for the position and attitude of a quadrotor, and claims "
            "from simulations that it settles faster than an LQR, with no overshoot, tracks "
            "better than classical backstepping, reaches an altitude in half the time of a "
            "PID, and that noise and a disturbance are invisible in its states.",
        ),
        (
            "p",
            "quadtrack simulates the paper's model (its typos corrected, each correction "
            "listed in `docs/paper-errata.md`) with the paper's vehicle (Table 1), flies the "
            "paper's four scenarios with each controller, and judges each claim by a stated "
            "rule that can go either way — twice: with every controller's default gains, and "
            "with every controller tuned by the same search. Below: the claims and verdicts, "
            "Table 2 and Figures 2–7 as quadtrack computes them, the same controllers flown "
            "on a plant they were not designed for (model mismatch), and the events the runs "
            "met (a rotor at its speed limit, a tilt clipped, …). Terms of art are explained "
            "in the glossary at the end.",
        ),
        ("h", "The scenarios and the controllers"),
        ("list", "\n".join(rows)),
        (
            "p",
            "Each signal's reference is its target (a step at the times given); under "
            "position control roll and pitch have no reference of their own: the position "
            "loop sets them. The controllers, each described in "
            + _controllers_doc(directory)
            + ":",
        ),
        ("list", "\n".join(controllers)),
    ]


GLOSSARY = {
    "settling time": "the time after which a signal stays within 2 % of its step (the "
    "settling band) around its target; measured per step when a reference steps more than "
    "once.",
    "overshoot": "how far a signal goes past its target, in % of the step.",
    "steady-state error": "the distance from the target at the end of the run, in % of the step.",
    "coupled model": "the paper's model with its typos corrected: x and y move only by "
    "tilting the thrust (u_x, u_y follow from roll, pitch and yaw), as on a real quadrotor.",
    "paper-literal eq. (6) reading": "the model as the paper's eq. (6) and its controller "
    "design read it: u_x and u_y (the horizontal components of the thrust direction) are two "
    "extra, free inputs, so x and y move without tilting. Not physical, but the reading under "
    "which the paper's design and numbers make sense; reported beside the coupled model.",
    "position loop": "the outer part of a controller that turns a position error into the "
    "roll and pitch the inner (attitude) part must fly.",
    "tilt inversion": "solving for the roll and pitch that point the thrust along the "
    "direction (u_x, u_y) the position loop asks for. It has a solution only when "
    "u_x² + u_y² ≤ 1; 'thrust direction outside the tilt inversion' means the loop asked "
    "for more horizontal thrust than any tilt gives.",
    "tilt clamp": "the roll or pitch the position loop asks for, cut to the controller's "
    "largest allowed tilt.",
    "rotor saturation": "a rotor at a speed limit (or at 0 when the law would need it to "
    "pull): the applied thrust and torques then differ from the law's command.",
    "thrust floor": "the least total thrust a law allows itself (a fraction of the weight).",
    "thrust singularity": "cos φ cos θ near 0: the vehicle on its side, where thrust "
    "cannot hold altitude and the laws' 1/(cos φ cos θ) terms blow up.",
    "sliding variable": "in a sliding-mode controller, s = ė + α e for a tracking error e: "
    "the law drives s to 0, and on s = 0 the error decays as e' = −α e.",
    "boundary layer": "a band |s| < Φ in which the sliding-mode law's switching term sign(s) "
    "is replaced by the linear s/Φ (the law uses sat(s/Φ); the paper's sat is Φ = 1), "
    "trading a small error for no chattering.",
    "chattering": "fast switching of a sliding-mode command about s = 0.",
    "default and tuned gains": "default: each controller's gains as shipped; tuned: each "
    "controller's gains after the same optimisation (TPE, same objective, same trial budget) "
    "on Scenario I.",
    "Euler plant, rigid-body plant": "two models of the vehicle: the paper's equations in "
    "Euler angles with instant rotors, and a Newton–Euler rigid body with a quaternion, "
    "rotor gyroscopic torque and motor lag (used for the model-mismatch runs).",
    "verdict": "reproduced (the claim's rule holds with both gain sets), refuted (fails with "
    "both), depends on tuning (holds with one).",
    "floor (model mismatch)": "the smallest change a verdict counts as a difference between "
    "controllers: what the mismatch alone adds (the measurement delay and the motor lag, or "
    "the delay times the path's speed); changes closer together than the floor are ties.",
    "tau_m": "the motor time constant [s]: how slowly a rotor follows its commanded speed.",
    "envelope": "the bounds on the state (angles, rates, distances) beyond which a run is "
    "stopped as 'left the envelope' instead of simulated further.",
    "RMS position error": "the root mean square of the distance to the reference after the "
    "transient, for a path to follow.",
}
GLOSSARY_BLOCKS: list[tuple[str, str]] = [
    ("h", "Glossary"),
    ("list", "\n".join(f"**{term}**: {text}" for term, text in GLOSSARY.items())),
]
FIGURE_CAPTIONS = {
    "fig2_coupled": "Scenario I in the coupled model, default gains: the six signals of each "
    "controller against their references (dashed black; dotted: the roll and pitch the "
    "position loop commands). Bars under each panel: when a rotor was at a speed limit or "
    "the tilt was clamped.",
    "fig2_literal": "Scenario I in the paper-literal reading of eq. (6), default gains; as "
    "fig2_coupled.",
    "fig2_coupled_tuned": "Scenario I in the coupled model with the tuned gains.",
    "inputs_I_coupled": "The four inputs of Scenario I (coupled model): solid, what the "
    "rotors applied (the mixer of the recorded rotor speeds); dashed, the law's command "
    "where the rotors did not deliver it (a negative thrust command, for instance, is "
    "applied as 0). An axis cut short of a spike says so above the panel.",
    "inputs_I_literal": "The inputs of Scenario I in the paper-literal reading; as "
    "inputs_I_coupled.",
    "fig3_positions": "Scenario II: z, x and y of SMC-BS and backstepping against the "
    "stepping reference.",
    "fig4_angles": "Scenario II: roll, pitch and yaw; roll and pitch are set by each "
    "position loop (dotted: what it commanded).",
    "fig5_altitude": "Scenario III: the altitude step of SMC-BS and PID.",
    "fig6_angles": "Scenario IV, SMC-BS: the angles without (solid) and with noise and "
    "disturbance (darker, thinner); below, their difference against the settling band "
    "(green) from the end of the undisturbed transient (dashed line). A difference outside "
    "the band is visible in the settling metrics.",
    "fig7_altitude": "Scenario IV, SMC-BS: the altitude without and with the sin(2t) "
    "disturbance; below, the difference, as fig6_angles.",
    "sliding_IV": "Scenario IV, SMC-BS: the sliding variables s = ė + α e of roll, pitch, "
    "yaw [rad/s] and z [m/s], without and with noise and disturbance.",
    "inputs_IV": "Scenario IV, SMC-BS: the inputs without and with noise and disturbance "
    "(applied solid, command dashed where it differs); the bars mark rotor saturation.",
}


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


def _gain_sets_text(shipped: Mapping[str, Any]) -> str:
    s = shipped["search"]
    return (
        "Each claim is judged by its rule twice: with every controller's default gains, and "
        f"with every controller tuned by the same search ({s['sampler'].upper()}, seed "
        f"{s['seed']}, {s['trials']} trials from its defaults, objective {s['objective']!r} on "
        f"Scenario {s['scenario']}; gains shipped in tuned_gains.toml, regenerated by "
        "scripts/tune_paper_gains.py). Holds both times: reproduced; fails both times: refuted; "
        "otherwise: depends on tuning, which way said."
    )


def _objective_text(shipped: Mapping[str, Any]) -> str:
    """What the table of objective values below it holds."""
    s = shipped["search"]
    what = (
        ": the longest settling time of the signals that move [s] (the run's duration where one "
        "never settles) plus 0.1 × the largest overshoot [%]"
        if s["objective"] == "settling+overshoot"
        else ""
    )
    return (
        f"The search's objective, {s['objective']!r} on Scenario {s['scenario']}{what}; lower "
        "is better. Each controller's value with its default and with its tuned gains:"
    )


def _objective_rows(shipped: Mapping[str, Any]) -> list[dict[str, Any]]:
    return [
        {
            "controller": _label(c),
            "objective, default": float(shipped["objective"][c]["default"]),
            "objective, tuned": float(shipped["objective"][c]["tuned"]),
        }
        for c in PAPER_CONTROLLERS
    ]


def _gains(controller: Any) -> dict[str, Any]:
    """The gains dataclass of a built-in controller, as a dictionary."""
    return asdict(controller.gains)


def summary_lines(rep: Reproduction) -> list[str]:
    """A short terminal summary: one line per claim."""
    return [f"{c.verdict:<18} {c.claim} ({c.where}): {c.how}" for c in rep.claims]


__all__ = [
    "VERDICTS",
    "Claim",
    "Floor",
    "Judgement",
    "MismatchSetting",
    "Ranking",
    "Reproduction",
    "blocked_positions",
    "disturbance_effect",
    "disturbance_invisible",
    "faster_than_lqr",
    "half_time_of_pid",
    "mismatch_setting",
    "model_mismatch",
    "overall_ranking",
    "relative_increase",
    "reproduce",
    "row_change",
    "run_mismatched",
    "scenario_ranking",
    "summary_lines",
    "tracks_better",
    "verdict",
    "verdict_floor",
    "zero_overshoot",
]
