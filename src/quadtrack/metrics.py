"""Time-domain performance metrics of recorded responses.

:func:`step_info` follows python-control's ``step_info`` (and so MATLAB's ``stepinfo``) for an
ordinary step from 0, and generalises it to any initial value, which a regulation to zero needs
(there "percent of the final value" is undefined: python-control issue #337). All percentages
and the settling band are relative to the size of the commanded change
``|y_final − y_initial|``:

* settling time: the first sample after which ``|y − y_final|`` stays below
  ``settling_band · |y_final − y_initial|`` (2 % by default);
* rise time: from reaching 10 % to reaching 90 % of the change;
* overshoot: the largest travel past ``y_final`` on the far side, in percent of the change;
* undershoot: the largest travel in the wrong direction from ``y_initial``, in percent;
* steady-state error: ``|y_final − y(t_end)|`` in percent of the change.

A response that never settles reports ``settled=False`` and ``settling_time_s=None``; metrics
are never NaN.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack.errors import ParameterError

if TYPE_CHECKING:
    from quadtrack.engine.result import SimResult

# The six regulated signals: their index in the state and their reference channel.
SIGNAL_INDEX = {"roll": 0, "pitch": 2, "yaw": 4, "x": 8, "y": 10, "z": 6}
SIGNAL_CHANNEL = {"roll": 0, "pitch": 1, "yaw": 2, "z": 3, "x": 4, "y": 5}
# A commanded change at or below this [rad or m] has no step metrics: percentages of it would
# measure rounding (and overflow for subnormal changes). Found by the property tests.
MIN_STEP = 1e-9


def moves(y_initial: float | np.ndarray, y_final: float | np.ndarray) -> np.ndarray:
    """Whether a signal has a step to measure: ``|y_final - y_initial| > MIN_STEP``."""
    return np.asarray(np.abs(np.asarray(y_final) - np.asarray(y_initial)) > MIN_STEP)


@dataclass(frozen=True)
class StepInfo:
    """Step-response metrics (see the module docstring for the definitions)."""

    settled: bool
    settling_time_s: float | None  # None when the response never settles
    rise_time_s: float | None  # None when 90 % of the change is never reached
    overshoot_pct: float
    undershoot_pct: float
    peak: float  # largest |y - y_initial| + ... : the largest absolute value of y
    peak_time_s: float
    steady_state_error_pct: float

    def as_dict(self) -> dict[str, Any]:
        """Plain dictionary (JSON-ready: no NaN)."""
        return asdict(self)


def _first(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def step_info(
    t: object,
    y: object,
    *,
    y_initial: float | None = None,
    y_final: float | None = None,
    settling_band: float = 0.02,
) -> StepInfo:
    """Settling time, rise time, overshoot, peak and steady-state error of a response.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], increasing.
    y : array_like, shape (n,)
        The response.
    y_initial : float, optional
        Value the change starts from; default ``y[0]``.
    y_final : float, optional
        Target value; default ``y[-1]`` (as python-control does for data).
    settling_band : float
        Half-width of the settling band as a fraction of the change.

    Returns
    -------
    StepInfo
    """
    times = np.asarray(t, dtype=float)
    values = np.asarray(y, dtype=float)
    if times.ndim != 1 or values.shape != times.shape or times.size < 2:
        raise ParameterError(
            f"t and y must be 1-D of the same length >= 2, got {times.shape}, {values.shape}"
        )
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(times))):
        raise ParameterError(
            "y must be finite: report a diverged run by its status, not its metrics"
        )
    if not 0.0 < settling_band < 1.0:
        raise ParameterError(f"settling_band must be in (0, 1), got {settling_band}")
    start = float(values[0] if y_initial is None else y_initial)
    target = float(values[-1] if y_final is None else y_final)
    change = target - start
    if abs(change) <= MIN_STEP:
        raise ParameterError(
            f"the step from y_initial to y_final is {abs(change):g}, at most {MIN_STEP:g}: "
            "too small for step metrics"
        )
    size = abs(change)
    direction = np.sign(change)
    progress = direction * (values - start)  # distance travelled towards the target
    outside = np.flatnonzero(np.abs(values - target) >= settling_band * size)
    settled_index = 0 if outside.size == 0 else int(outside[-1]) + 1
    settled = settled_index < times.size
    lower, upper = _first(progress >= 0.1 * size), _first(progress >= 0.9 * size)
    rise = None if lower is None or upper is None else float(times[upper] - times[lower])
    overshoot = max(0.0, float((progress.max() - size) / size * 100.0))
    undershoot = max(0.0, float(-progress.min() / size * 100.0))
    peak_index = int(np.abs(values).argmax())
    return StepInfo(
        settled=settled,
        settling_time_s=float(times[settled_index]) if settled else None,
        rise_time_s=rise,
        overshoot_pct=overshoot,
        undershoot_pct=undershoot,
        peak=float(abs(values[peak_index])),
        peak_time_s=float(times[peak_index]),
        steady_state_error_pct=float(abs(target - values[-1]) / size * 100.0),
    )


def reference_segments(reference: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``[a, b)`` of a recorded reference between its transitions.

    A segment starts at the first sample of each transition (a step's jump, or the first
    sample of a ramp or minimum-jerk move: a run of changing samples is one transition) and
    lasts until the next transition starts, or the record ends.

    Parameters
    ----------
    reference : ndarray, shape (n,)
        One channel's recorded reference value.

    Returns
    -------
    list of (int, int)
        ``[(0, a1), (a1, a2), …, (ak, n)]``; one range ``(0, n)`` for a constant reference.
    """
    changing = np.diff(reference) != 0.0
    begins = np.flatnonzero(changing & ~np.concatenate(([False], changing[:-1]))) + 1
    starts = [0, *(int(k) for k in begins), reference.size]
    return [(a, b) for a, b in itertools.pairwise(dict.fromkeys(starts)) if b > a]


def signal_segments(
    t: np.ndarray, y: np.ndarray, reference: np.ndarray, y_start: float
) -> list[dict[str, Any]]:
    """Step metrics of every segment of one signal that moves (:func:`reference_segments`).

    Each segment is measured from its first sample, as a step from the value the signal had
    just before it (``y_start`` for the first) to the value the reference holds at its end;
    settling and every other time are counted from the segment's start and must come before
    the next one. A segment with no step to measure (:func:`moves`) or fewer than two samples
    is left out.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    y : ndarray, shape (n,)
        The recorded signal, finite.
    reference : ndarray, shape (n,)
        Its recorded reference value.
    y_start : float
        The signal's value at ``t[0]`` (the initial state).

    Returns
    -------
    list of dict
        Per segment ``from_s`` (its start [s]), ``target`` and the :class:`StepInfo` fields.
    """
    out = []
    for a, b in reference_segments(reference):
        y0 = float(y_start if a == 0 else y[a - 1])
        target = float(reference[b - 1])
        if b - a < 2 or not moves(y0, target):
            continue
        info = step_info(t[a:b] - t[a], y[a:b], y_initial=y0, y_final=target)
        out.append({"from_s": float(t[a]), "target": target, **info.as_dict()})
    return out


def worst_of(segments: list[dict[str, Any]]) -> dict[str, Any]:
    """One signal's step metrics reduced over its segments: the worst of each.

    ``settled`` if every segment settled; the longest settling and rise times (None if one
    never came); the largest overshoot, undershoot and steady-state error; the largest
    ``peak``. For one segment these are its own numbers.
    """

    def longest(key: str) -> float | None:
        values = [s[key] for s in segments]
        return None if any(v is None for v in values) else max(values)

    peak = max(segments, key=lambda s: s["peak"])
    return {
        "settled": all(s["settled"] for s in segments),
        "settling_time_s": longest("settling_time_s"),
        "rise_time_s": longest("rise_time_s"),
        "overshoot_pct": max(s["overshoot_pct"] for s in segments),
        "undershoot_pct": max(s["undershoot_pct"] for s in segments),
        "peak": peak["peak"],
        "peak_time_s": peak["from_s"] + peak["peak_time_s"],
        "steady_state_error_pct": max(s["steady_state_error_pct"] for s in segments),
    }


def measured_until(reference: np.ndarray, signal: str, position_loop: bool) -> int:
    """How many recorded samples a signal's step metrics read.

    With a position loop the roll and pitch a vehicle flies are the loop's, not the
    reference's: their steps are measured only until the horizontal reference first moves
    again (Scenario I's recovery from a tilt: the whole run; Scenario II's: until its second
    position step). Every other signal: the whole record.

    Parameters
    ----------
    reference : ndarray, shape (n, 6, 3)
        The recorded reference.
    signal : str
        A name of :data:`SIGNAL_INDEX`.
    position_loop : bool
        Whether the controller flies x and y (``quadtrack.controllers.drives_position``).
    """
    n = int(reference.shape[0])
    if not position_loop or signal not in ("roll", "pitch"):
        return n
    later = [
        a
        for axis in ("x", "y")
        for a, _ in reference_segments(reference[:, SIGNAL_CHANNEL[axis], 0])
        if a > 0
    ]
    return min(later, default=n)


def regulation_metrics(
    result: SimResult, initial: np.ndarray, position_loop: bool = False
) -> dict[str, dict[str, Any]]:
    """Step metrics of the six signals, per segment of their reference.

    Every transition of a signal's reference is a step of its own (:func:`signal_segments`):
    Scenario II's z goes 0 -> 2 -> 0 m and has two. A signal that moves gets ``moved: True``,
    its ``segments`` and, at the top level, the worst over them (:func:`worst_of`: for a
    signal with one segment, its :func:`step_info`); times in ``segments`` count from each
    segment's start (``from_s``), ``peak_time_s`` at the top level from t = 0. A signal
    without a step to measure (:func:`moves`) gets ``moved: False`` and its largest error
    from the reference. With ``position_loop``, roll and pitch are measured over
    :func:`measured_until`'s samples.
    """
    out: dict[str, dict[str, Any]] = {}
    for signal, i in SIGNAL_INDEX.items():
        n = measured_until(result.reference, signal, position_loop)
        ref = result.reference[:n, SIGNAL_CHANNEL[signal], 0]
        y = result.state[:n, i]
        segments = signal_segments(result.t[:n], y, ref, float(initial[i]))
        if not segments:
            out[signal] = {"moved": False, "max_abs_error": float(np.abs(y - ref).max())}
            continue
        out[signal] = {"moved": True, **worst_of(segments), "segments": segments}
    return out


def worst_signal(signals: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    """The step metrics of a run reduced to one value each: the worst signal that moves, of
    :func:`regulation_metrics` (each already the worst of its segments).

    The one reduction every command ranks and tunes on: ``settled`` (every signal that moves
    settled in every segment), ``settling_time_s`` (the longest; ``inf`` if one never
    settled), ``overshoot_pct`` and ``steady_state_error_pct`` (the largest). None when no
    signal moves.
    """
    moved = [m for m in signals.values() if m["moved"]]
    if not moved:
        return None
    settled = all(m["settled"] for m in moved)
    return {
        "settled": settled,
        "settling_time_s": max(m["settling_time_s"] for m in moved) if settled else math.inf,
        "overshoot_pct": max(m["overshoot_pct"] for m in moved),
        "steady_state_error_pct": max(m["steady_state_error_pct"] for m in moved),
    }


def commanded_signals(reference: object, initial: np.ndarray) -> frozenset[str]:
    """The signals a reference commands to move from ``initial`` (before any run).

    For a path (:class:`quadtrack.references.Trajectory`): x, y, z and yaw. For per-channel
    segments (:class:`quadtrack.references.Reference`): each signal whose initial value or a
    segment's target differs from the value before it (:func:`moves`).
    """
    from quadtrack.references import CHANNELS, Reference

    if not isinstance(reference, Reference):
        return frozenset({"x", "y", "z", "yaw"})
    out = set()
    for signal, i in SIGNAL_INDEX.items():
        channel = CHANNELS[SIGNAL_CHANNEL[signal]]
        values = [float(initial[i]), float(reference.initial.get(channel, 0.0))]
        values += [seg.target for seg in reference.segments.get(channel, ())]
        if any(moves(a, b) for a, b in itertools.pairwise(values)):
            out.add(signal)
    return frozenset(out)


def rotation(phi: Any, theta: Any, psi: Any) -> np.ndarray:
    """Body-to-earth rotation matrices ``R = Rz(ψ) Ry(θ) Rx(φ)`` (ZYX Euler angles).

    Parameters
    ----------
    phi, theta, psi : float or ndarray
        Roll, pitch and yaw [rad]; arrays broadcast together.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``R @ v_body`` is ``v`` in earth coordinates (z up).
    """
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    sf, cf, st, ct, sp, cp = np.broadcast_arrays(sf, cf, st, ct, sp, cp)
    rows = (
        (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
        (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
        (-st, ct * sf, ct * cf),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def attitude_error(state: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Angle of the rotation from the reference attitude to the vehicle's [rad].

    ``2 asin(|R − R_ref|_F / (2√2))``, which equals ``acos((tr(R_refᵀ R) − 1)/2)`` but keeps its
    precision for small angles. ``state`` is ``(..., 12)``, ``reference`` ``(..., 6, 3)``.
    """
    r = rotation(state[..., 0], state[..., 2], state[..., 4])
    r_ref = rotation(reference[..., 0, 0], reference[..., 1, 0], reference[..., 2, 0])
    chord = np.linalg.norm(r - r_ref, axis=(-2, -1)) / (2.0 * np.sqrt(2.0))
    return np.asarray(2.0 * np.arcsin(np.minimum(chord, 1.0)))


def tracking_metrics(
    result: SimResult, transient_s: float = 3.0, tolerance_m: float = 0.1
) -> dict[str, Any]:
    """How closely one run followed its reference path, after a transient.

    Over the recorded samples with ``t >= transient_s`` (uniform in time, so sample means are
    time averages): the RMS and the largest 3-D position error ``|p − p_ref|``, the RMS error
    per axis, the RMS attitude error (:func:`attitude_error`, against the reference's roll,
    pitch and yaw: a path's nominal attitude), and the fraction of that time with the position
    error within ``tolerance_m``.

    Parameters
    ----------
    result : SimResult
        One completed run (samples after a run ended are NaN, so a run that did not complete
        has no tracking metrics: check its status first).
    transient_s : float
        Time excluded at the start [s], >= 0 and shorter than the run.
    tolerance_m : float
        Position error counted as on the path [m], > 0.

    Returns
    -------
    dict
        ``rms_position_error_m``, ``max_position_error_m``, ``rms_axis_error_m``
        (``{"x", "y", "z"}``), ``rms_attitude_error_rad``, ``time_within_tolerance`` (0..1),
        ``tolerance_m``, ``transient_s``.
    """
    from quadtrack.engine.result import Status

    if result.statuses()[0] is not Status.COMPLETED:
        raise ParameterError("tracking metrics need a completed run; this one ended early")
    state = result.state if result.state.ndim == 2 else result.state[0]
    got = batch_tracking(result.t, state[None], result.reference, transient_s, tolerance_m)
    return {
        "rms_position_error_m": float(got["rms_position_error_m"][0]),
        "max_position_error_m": float(got["max_position_error_m"][0]),
        "rms_axis_error_m": {axis: float(got[f"rms_{axis}_error_m"][0]) for axis in "xyz"},
        "rms_attitude_error_rad": float(got["rms_attitude_error_rad"][0]),
        "time_within_tolerance": float(got["time_within_tolerance"][0]),
        "tolerance_m": float(tolerance_m),
        "transient_s": float(transient_s),
    }


def batch_tracking(
    t: np.ndarray,
    state: np.ndarray,
    reference: np.ndarray,
    transient_s: float = 3.0,
    tolerance_m: float = 0.1,
) -> dict[str, np.ndarray]:
    """:func:`tracking_metrics` of every run of a batch, one value per run.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    state : ndarray, shape (n_runs, n, 12)
        Recorded states; a run that ended early has NaN samples and gets NaN metrics.
    reference : ndarray, shape (n, 6, 3)
        The reference at the sample times.
    transient_s, tolerance_m : float
        As for :func:`tracking_metrics`.

    Returns
    -------
    dict of str to ndarray, shape (n_runs,)
        ``rms_position_error_m``, ``max_position_error_m``, ``rms_x_error_m``,
        ``rms_y_error_m``, ``rms_z_error_m``, ``rms_attitude_error_rad``,
        ``time_within_tolerance``.
    """
    if not transient_s >= 0.0 or not transient_s < t[-1]:
        raise ParameterError(
            f"transient_s must be in [0, {t[-1]:g}) s (the run's length), got {transient_s}"
        )
    if not tolerance_m > 0.0:
        raise ParameterError(f"tolerance_m must be > 0, got {tolerance_m}")
    keep = t >= transient_s
    x, ref = state[:, keep], reference[keep]
    axis_error = x[..., [8, 10, 6]] - ref[None, :, [4, 5, 3], 0]  # x, y, z
    distance = np.linalg.norm(axis_error, axis=-1)
    angle = attitude_error(x, ref[None])
    # A run that ended early has NaN samples: its metrics are NaN, not those of its start.
    ended = ~np.all(np.isfinite(x), axis=(1, 2))
    out = {
        "rms_position_error_m": np.sqrt(np.mean(distance**2, axis=1)),
        "max_position_error_m": distance.max(axis=1),
        **{
            f"rms_{a}_error_m": np.sqrt(np.mean(axis_error[..., k] ** 2, axis=1))
            for k, a in enumerate("xyz")
        },
        "rms_attitude_error_rad": np.sqrt(np.mean(angle**2, axis=1)),
        "time_within_tolerance": np.mean(distance <= tolerance_m, axis=1),
    }
    return {name: np.where(ended, np.nan, values) for name, values in out.items()}


def _check(t: object, e: object) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(t, dtype=float)
    values = np.asarray(e, dtype=float)
    if times.ndim != 1 or values.shape[0] != times.size:
        raise ParameterError(
            "t must be 1-D and match the first axis of the signal, "
            f"got {times.shape}, {values.shape}"
        )
    if not np.all(np.isfinite(values)):
        raise ParameterError(
            "signal must be finite: report a diverged run by its status, not its metrics"
        )
    return times, values


def integral_errors(t: object, error: object) -> dict[str, float]:
    """IAE, ISE, ITAE (trapezoidal), RMS and max of a tracking error ``error(t)``."""
    times, e = _check(t, error)
    duration = times[-1] - times[0]
    return {
        "iae": float(np.trapezoid(np.abs(e), times)),
        "ise": float(np.trapezoid(e**2, times)),
        "itae": float(np.trapezoid((times - times[0]) * np.abs(e), times)),
        "rms": float(np.sqrt(np.trapezoid(e**2, times) / duration)),
        "max_abs": float(np.abs(e).max()),
    }


def control_effort(t: object, inputs: object) -> list[float]:
    """``∫ U_k² dt`` of each input column (trapezoidal)."""
    times, u = _check(t, inputs)
    return [float(v) for v in np.trapezoid(np.atleast_2d(u.T) ** 2, times, axis=-1)]


def chattering_index(t: object, inputs: object) -> list[float]:
    """Total variation per second of each input column, ``Σ|ΔU_k| / T`` [unit/s]."""
    times, u = _check(t, inputs)
    tv = np.abs(np.diff(np.atleast_2d(u.T), axis=-1)).sum(axis=-1)
    return [float(v) for v in tv / (times[-1] - times[0])]


def batch_step_metrics(
    t: np.ndarray,
    y: np.ndarray,
    y_initial: np.ndarray,
    y_final: np.ndarray,
    settling_band: float = 0.02,
) -> dict[str, np.ndarray]:
    """:func:`step_info`'s settling time and overshoot, plus IAE and max error, for many runs.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    y : ndarray, shape (n_runs, n)
        Responses, finite; any strides (a column of a recorded state is read in place).
    y_initial, y_final : ndarray, shape (n_runs,)
        Start and target of each run, with a step to measure (:func:`moves`).
    settling_band : float
        Half-width of the settling band as a fraction of the change.

    Returns
    -------
    dict of ndarray, shape (n_runs,)
        ``settled`` (bool), ``settling_time_s`` (meaningful where settled), ``overshoot_pct``,
        ``iae`` (of ``y - y_final``, trapezoidal) and ``max_abs_error``; the same numbers as
        :func:`step_info` and :func:`integral_errors` give run by run (the IAE summed in time
        order, so to rounding).
    """
    out = np.empty((y.shape[0], 5))
    from quadtrack.kernels.metrics import step_rows

    step_rows(
        np.asarray(t, float), y, np.asarray(y_initial, float), np.asarray(y_final, float),
        float(settling_band), out,
    )  # fmt: skip
    return {
        "settled": out[:, 0] != 0.0,
        "settling_time_s": out[:, 1],
        "overshoot_pct": out[:, 2],
        "iae": out[:, 3],
        "max_abs_error": out[:, 4],
    }


def batch_segments(
    t: np.ndarray,
    y: np.ndarray,
    reference: np.ndarray,
    y_start: np.ndarray,
    settling_band: float = 0.02,
) -> dict[str, np.ndarray]:
    """:func:`signal_segments` reduced by :func:`worst_of`, for many runs of one reference.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    y : ndarray, shape (n_runs, n)
        Responses; any strides. A run that ended early (NaN samples) gets meaningless values:
        mask it by its status.
    reference : ndarray, shape (n,)
        The reference value all runs share.
    y_start : ndarray, shape (n_runs,)
        Each run's initial value.
    settling_band : float
        Half-width of the settling band as a fraction of each segment's step.

    Returns
    -------
    dict of ndarray, shape (n_runs,)
        ``moved`` (bool: some segment has a step to measure), ``settled`` (every such segment
        settled), ``settling_time_s`` (the longest, from its segment's start; meaningful where
        settled), ``overshoot_pct`` (the largest), and over the whole run ``iae`` and
        ``max_abs_error`` of ``y - reference``.
    """
    n_runs = y.shape[0]
    moved = np.zeros(n_runs, bool)
    settled = np.ones(n_runs, bool)
    settling = np.zeros(n_runs)
    overshoot = np.zeros(n_runs)
    for a, b in reference_segments(reference):
        if b - a < 2:
            continue
        start = np.asarray(y_start, float) if a == 0 else y[:, a - 1]
        target = np.full(n_runs, reference[b - 1])
        got = batch_step_metrics(t[a:b] - t[a], y[:, a:b], start, target, settling_band)
        step = moves(start, target)
        moved |= step
        settled &= got["settled"] | ~step
        settling = np.where(step, np.fmax(settling, got["settling_time_s"]), settling)
        overshoot = np.where(step, np.fmax(overshoot, got["overshoot_pct"]), overshoot)
    errors = np.empty((n_runs, 2))
    from quadtrack.kernels.metrics import error_rows

    error_rows(np.asarray(t, float), y, np.ascontiguousarray(reference, float), errors)
    return {
        "moved": moved,
        "settled": settled,
        "settling_time_s": settling,
        "overshoot_pct": overshoot,
        "iae": errors[:, 0],
        "max_abs_error": errors[:, 1],
    }


def batch_effort(t: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """:func:`control_effort` of many runs: ``∫ U_k² dt`` per run and input column.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    inputs : ndarray, shape (n_runs, n, m)
        Recorded inputs; any strides.

    Returns
    -------
    ndarray, shape (n_runs, m)
        Trapezoidal integrals, summed in time order [unit² s].
    """
    out = np.empty((inputs.shape[0], inputs.shape[2]))
    from quadtrack.kernels.metrics import effort_rows

    effort_rows(np.asarray(t, float), inputs, out)
    return out
