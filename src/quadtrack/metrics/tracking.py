"""How closely a run followed its reference path: position and attitude errors."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from quadtrack.errors import ParameterError

if TYPE_CHECKING:
    from quadtrack.engine.result import SimResult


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
