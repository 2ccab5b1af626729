"""Integral metrics of a recorded error or input: IAE, ISE, ITAE, effort and chattering."""

from __future__ import annotations

import numpy as np

from quadtrack.errors import ParameterError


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
