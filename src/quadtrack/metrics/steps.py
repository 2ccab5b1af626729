"""Step-response metrics of recorded responses, and the six regulated signals.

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

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from quadtrack.errors import ParameterError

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
