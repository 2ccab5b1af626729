"""Step metrics per segment of a recorded reference, and their reductions.

A recorded reference is cut at its transitions (:func:`reference_segments`); each segment is a
step of its own, measured by :func:`quadtrack.metrics.steps.step_info` from its first sample.
A signal's segments reduce to the worst of each metric (:func:`worst_of`), a run's signals to
the worst signal that moves (:func:`worst_signal`); :func:`batch_segments` does both for many
runs of one reference at once.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack.metrics.steps import (
    SIGNAL_CHANNEL,
    SIGNAL_INDEX,
    batch_step_metrics,
    moves,
    step_info,
)

if TYPE_CHECKING:
    from quadtrack.engine.result import SimResult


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
