"""A trajectory: a path in space, a yaw profile and an optional take-off, as a reference.

:class:`Trajectory` is a reference like :class:`~quadtrack.references.segments.Reference`: its
:meth:`~Trajectory.evaluate` gives the six channels ``(φ, θ, ψ, z, x, y)`` as (value, rate,
acceleration). x, y, z come from the path, ψ from the :class:`Yaw` profile, and roll and pitch
are the path's nominal attitude by differential flatness (:func:`quadtrack.flatness.attitude`)
for the controller's vehicle, which is what the position loops feed forward.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadtrack import flatness, jets
from quadtrack._validate import finite, positive
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.references.paths import (
    LEG_TIMES,
    ORDERS,
    SAMPLES,
    Path,
    _point,
    _row,
    polynomial_derivatives,
)

YAW_MODES = ("constant", "rate", "velocity")


@dataclass(frozen=True)
class Yaw:
    """The heading along a trajectory.

    ``"constant"``: ``ψ = value``. ``"rate"``: ``ψ = value + rate · t``. ``"velocity"``: facing
    the horizontal velocity, ``ψ = atan2(ẏ, ẋ)`` with its rate and acceleration; where the
    horizontal speed is below ``min_speed`` the heading is held (``value`` before the vehicle
    first moves), and it is unwrapped to stay continuous, starting within π of ``value``.
    Both the hold and the unwrapping follow the times in increasing order, so the velocity mode
    is meant to be evaluated on a time grid (as the engine does), not at scattered times.
    """

    mode: str = "constant"
    value: float = 0.0  # ψ at t = 0, or the held heading [rad]
    rate: float = 0.0  # ψ̇ of the "rate" mode [rad/s]
    min_speed: float = 0.1  # "velocity" mode: slowest horizontal speed with a heading [m/s]

    def __post_init__(self) -> None:
        if self.mode not in YAW_MODES:
            raise ConfigurationError(
                f"unknown yaw mode {self.mode!r}; allowed: {', '.join(YAW_MODES)}"
            )
        object.__setattr__(self, "value", finite("Yaw", "value", self.value))
        object.__setattr__(self, "rate", finite("Yaw", "rate", self.rate))
        object.__setattr__(self, "min_speed", positive("Yaw", "min_speed", self.min_speed))

    def evaluate(self, t: np.ndarray, position: np.ndarray) -> np.ndarray:
        """``(n, 3)``: ψ, ψ̇, ψ̈ at times ``t`` (n,), given the path's derivatives (n, 5, 3)."""
        out = np.zeros((t.size, 3))
        if self.mode == "constant":
            out[:, 0] = self.value
            return out
        if self.mode == "rate":
            out[:, 0] = self.value + self.rate * t
            out[:, 1] = self.rate
            return out
        moving = np.hypot(position[:, 1, 0], position[:, 1, 1]) >= self.min_speed
        # Where the vehicle is (nearly) still the heading is held below; a stand-in velocity
        # there keeps atan2 away from 0/0.
        still = ~moving[:, None]
        v_x = jets.Jet(*np.where(still, [1.0, 0.0, 0.0], position[:, 1:4, 0]).T)
        v_y = jets.Jet(*np.where(still, 0.0, position[:, 1:4, 1]).T)
        heading = jets.atan2(v_y, v_x).stack()
        heading[~moving] = 0.0
        order = np.argsort(t, kind="stable")
        sorted_heading = heading[order]
        sorted_moving = moving[order]
        # Hold: each sample takes the value of the last moving sample before it (or `value`).
        last = np.maximum.accumulate(np.where(sorted_moving, np.arange(t.size), -1))
        held = np.where(last >= 0, sorted_heading[np.maximum(last, 0), 0], self.value)
        angle = np.unwrap(np.concatenate([[self.value], held]))[1:]
        sorted_heading[:, 0] = angle
        out[order] = sorted_heading
        return out


@dataclass(frozen=True)
class Takeoff:
    """A lead-in from rest at ``start`` to the path's first point, in ``duration``.

    A polynomial of degree 9 per axis: at rest at ``start`` (velocity to snap zero) and equal
    to the path's position, velocity, acceleration, jerk and snap at its beginning, so the
    trajectory is continuous through snap where the path takes over. With ``start`` left out
    it begins at the path's first point: a smooth start from hover onto a moving path.
    """

    duration: float  # [s], 1 ms to 1e6 s (paths.LEG_TIMES, as a waypoint leg)
    start: tuple[float, float, float] | None = None  # [m]; None: the path's first point

    def __post_init__(self) -> None:
        duration = positive("Takeoff", "duration", self.duration)
        low, high = LEG_TIMES
        if not low <= duration <= high:
            raise ParameterError(
                f"Takeoff.duration must be in [{low:g}, {high:g}] s, got {duration!r}"
            )
        object.__setattr__(self, "duration", duration)
        if self.start is not None:
            object.__setattr__(self, "start", _point("Takeoff", "start", self.start))


def _takeoff_coefficients(start: np.ndarray, end: np.ndarray, duration: float) -> np.ndarray:
    """``(10, 3)`` coefficients in ``τ = t / duration`` of the degree-9 lead-in.

    ``end`` is ``(5, 3)``: the path's position and derivatives at its beginning.
    """
    degree = 9
    rows = [_row(degree, order, 0.0) for order in range(ORDERS)]
    rows += [_row(degree, order, 1.0) / duration**order for order in range(ORDERS)]
    rhs = np.zeros((2 * ORDERS, 3))
    rhs[0] = start
    rhs[ORDERS:] = end
    return np.asarray(np.linalg.solve(np.array(rows), rhs))


@dataclass(frozen=True)
class Trajectory:
    """A path flown with a yaw profile, optionally after a take-off (module docstring).

    Parameters
    ----------
    path : Helix, Lemniscate or Waypoints (:mod:`quadtrack.references.paths`)
        Starts once the take-off (if any) has ended.
    yaw : Yaw, optional
        Default: constant 0.
    takeoff : Takeoff, optional
        A lead-in before the path.
    """

    path: Path
    yaw: Yaw = field(default_factory=Yaw)
    takeoff: Takeoff | None = None

    def __post_init__(self) -> None:
        if not all(hasattr(self.path, name) for name in ("derivatives", "sample_times")):
            raise ConfigurationError(
                f"Trajectory.path must be a Helix, Lemniscate or Waypoints, got "
                f"{type(self.path).__name__}"
            )

    def check_thrust(self, params: QuadrotorParams) -> None:
        """Refuse a trajectory that needs the thrust to point down (a tilt beyond 90°).

        The take-off and one period (or every leg) of the path are sampled densely
        (:data:`~quadtrack.references.paths.SAMPLES` per period, leg or take-off).

        Raises
        ------
        ParameterError
            Naming the worst time and its vertical acceleration.
        """
        times = self.path.sample_times() + self.path_start
        if self.takeoff is not None:
            times = np.concatenate([np.linspace(0.0, self.takeoff.duration, SAMPLES), times])
        self._refuse_downward_thrust(times, self.position(times), params)

    def _refuse_downward_thrust(
        self, times: np.ndarray, position: np.ndarray, params: QuadrotorParams
    ) -> None:
        need, g = flatness.vertical_need(position, params)
        k = int(np.argmin(need))
        if need[k] > -g:
            return
        part, remedy = (
            ("the take-off", "lengthen it")
            if times[k] < self.path_start
            else ("the path", "slow it down")
        )
        raise ParameterError(
            f"{part} needs downward thrust at t = {times[k]:.3g} s (vertical acceleration plus "
            f"drag {need[k]:.3g} m/s^2 <= -g = {-g:.3g} m/s^2); {remedy}"
        )

    @property
    def path_start(self) -> float:
        """Time the path begins [s] (the take-off's duration, or 0)."""
        return 0.0 if self.takeoff is None else self.takeoff.duration

    @property
    def duration(self) -> float:
        """Time the whole trajectory takes [s]; ``inf`` for a periodic path."""
        return self.path_start + self.path.duration

    def position(self, t: object) -> np.ndarray:
        """``(n, 5, 3)``: position and its first four derivatives (earth frame) at times ``t``."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        out = self.path.derivatives(times - self.path_start)
        if self.takeoff is None:
            return out
        before = times < self.path_start
        if np.any(before):
            begin = self.path.derivatives(np.zeros(1))[0]
            start = begin[0] if self.takeoff.start is None else np.array(self.takeoff.start)
            coefficients = _takeoff_coefficients(start, begin, self.takeoff.duration)
            tau = np.clip(times[before] / self.takeoff.duration, 0.0, 1.0)
            lead = polynomial_derivatives(coefficients, tau, self.takeoff.duration)
            lead[times[before] < 0.0, 1:] = 0.0
            out[before] = lead
        return out

    def evaluate(self, t: object, params: QuadrotorParams | None = None) -> np.ndarray:
        """Value, rate and acceleration of every channel at times ``t``.

        Parameters
        ----------
        t : array_like, shape (n,)
            Times [s], in increasing order for a ``"velocity"`` yaw.
        params : QuadrotorParams, optional
            The vehicle whose nominal attitude fills the roll and pitch channels (its drag and
            gravity; default: the paper's vehicle).

        Returns
        -------
        ndarray, shape (n, 6, 3)
            Channels (φ, θ, ψ, z, x, y) × (value, rate, acceleration).

        Raises
        ------
        ParameterError
            Where, at one of the times, the trajectory needs the thrust to point down (see
            :meth:`check_thrust`).
        """
        times = np.atleast_1d(np.asarray(t, dtype=float))
        vehicle = params or QuadrotorParams.preset("paper")
        position = self.position(times)
        self._refuse_downward_thrust(times, position, vehicle)
        yaw = self.yaw.evaluate(times, position)
        out = np.empty((times.size, 6, 3))
        out[:, 0:2] = flatness.attitude(position, yaw, vehicle)
        out[:, 2] = yaw
        out[:, 3] = position[:, :3, 2].reshape(-1, 3)
        out[:, 4] = position[:, :3, 0]
        out[:, 5] = position[:, :3, 1]
        return out
