"""Paths in space with analytic derivatives up to snap: helix (and circle), lemniscate, waypoints.

A path is a function of time ``p(t)`` in the earth frame (x, y, z; z up) [m]. Each path
class offers :meth:`derivatives`, ``p`` and its first four time derivatives (velocity,
acceleration, jerk, snap), which is what the flatness map (:mod:`quadtrack.flatness`) needs
for the nominal roll and pitch rates and accelerations. Paths start at ``t = 0``; a
:class:`~quadtrack.references.trajectory.Trajectory` places one in time after a take-off.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from quadtrack._validate import finite, non_negative, positive
from quadtrack.errors import ConfigurationError, ParameterError

ORDERS = 5  # value, velocity, acceleration, jerk, snap
SNAP = 4  # the derivative a minimum-snap path minimises
# A waypoint leg (and a take-off) lasts at least a millisecond, the default step, and at most
# 1e6 s (11.6 days): outside, its snap (∝ T⁻⁴) describes nothing a vehicle flies.
LEG_TIMES = (1e-3, 1e6)  # [s]
# The shortest waypoint leg lasts at least this fraction of the longest: the scaled KKT
# system's condition grows like (longest / shortest)^7 (its reciprocal, in the 1-norm, about
# 1e-15 at 1/10, 1e-22 at 1/100, 1e-29 at 1/1000), and beyond 1/100 the solved path misses its
# waypoints by more than about 1e-9 of the path's extent (1e-6 at 1/1000, metres at 1e-6).
LEG_RATIO = 1e-2
# Samples per period, leg or take-off where a path is searched for its extremes: over a period,
# a sinusoid's sampled minimum misses the true one by at most (π/1024)²/2 = 5e-6 of its amplitude
# (2e-5 for the figure-8's vertical motion, two periods per figure).
SAMPLES = 1025


class Path(Protocol):
    """What a :class:`~quadtrack.references.trajectory.Trajectory` flies."""

    @property
    def duration(self) -> float:
        """Time the path takes [s]; ``inf`` for a periodic path that never ends."""
        ...

    def sample_times(self) -> np.ndarray:
        """Times [s] dense enough to find the extremes of the path's derivatives.

        One period of a periodic path, or every leg of a path that ends.
        """
        ...

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        """``(n, 5, 3)``: position and its first four derivatives at times ``t`` (n,) [s]."""
        ...


def _point(owner: str, name: str, value: Sequence[float]) -> tuple[float, float, float]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != 3:
        raise ConfigurationError(
            f"{owner}.{name} must be a list of 3 numbers [x, y, z], got {value!r}"
        )
    return (
        finite(owner, f"{name}[0]", value[0]),
        finite(owner, f"{name}[1]", value[1]),
        finite(owner, f"{name}[2]", value[2]),
    )


def _harmonic(t: np.ndarray, omega: float, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """``d^k/dt^k cos(ωt + φ)`` and ``d^k/dt^k sin(ωt + φ)`` for k = 0..4, shape (n, 5).

    Each derivative turns the phase a quarter turn, ``d^k cos(θ) = ω^k cos(θ + kπ/2)``, so one
    sine and one cosine give all five: cos(θ + kπ/2) cycles through c, −s, −c, s.
    """
    angle = omega * t + phase
    c, s = np.cos(angle), np.sin(angle)
    scale = omega ** np.arange(ORDERS)
    cos_k = np.stack([c, -s, -c, s, c], axis=1) * scale
    sin_k = np.stack([s, c, -s, -c, s], axis=1) * scale
    return cos_k, sin_k


@dataclass(frozen=True)
class Helix:
    """``x = cx + r cos(ωt + φ0)``, ``y = cy + r sin(ωt + φ0)``, ``z = cz + v_z t``.

    A circle is the helix with ``climb_rate = 0``. Periodic: it never ends.
    """

    radius: float  # r [m]
    angular_rate: float  # ω [rad/s]; negative flies clockwise seen from above
    climb_rate: float = 0.0  # v_z [m/s]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)  # (cx, cy, cz) [m]
    phase: float = 0.0  # φ0 [rad]

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", non_negative("Helix", "radius", self.radius))
        object.__setattr__(self, "angular_rate", finite("Helix", "angular_rate", self.angular_rate))
        object.__setattr__(self, "climb_rate", finite("Helix", "climb_rate", self.climb_rate))
        object.__setattr__(self, "center", _point("Helix", "center", self.center))
        object.__setattr__(self, "phase", finite("Helix", "phase", self.phase))

    @property
    def duration(self) -> float:
        return math.inf

    def sample_times(self) -> np.ndarray:
        # Its vertical motion is the constant climb: any times do; one turn for the rest.
        period = 2.0 * math.pi / abs(self.angular_rate) if self.angular_rate else 1.0
        return np.linspace(0.0, period, SAMPLES)

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        out = np.zeros((t.size, ORDERS, 3))
        cos_k, sin_k = _harmonic(t, self.angular_rate, self.phase)
        out[:, :, 0] = self.radius * cos_k
        out[:, :, 1] = self.radius * sin_k
        out[:, 0] += self.center
        out[:, 0, 2] += self.climb_rate * t
        out[:, 1, 2] = self.climb_rate
        return out


@dataclass(frozen=True)
class Lemniscate:
    """A figure-8: ``u = (L/2) sin(ωt)``, ``w = (W/2) sin(2ωt)`` with ``ω = 2π / period``.

    ``u`` runs along x; ``w`` runs along y, or, with a ``tilt``, along y rotated about the x
    axis by ``tilt`` (``y = w cos(tilt)``, ``z = w sin(tilt)``). The path passes through
    ``center`` at ``t = 0`` with its highest speed, ``ω √(L²/4 + W²)``. Periodic.
    """

    length: float  # L, extent along x [m]
    width: float  # W, extent across [m]
    period: float  # time of one figure-8 [s]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m]
    tilt: float = 0.0  # rotation of the figure's plane about x [rad]

    def __post_init__(self) -> None:
        for name in ("length", "width"):
            object.__setattr__(self, name, non_negative("Lemniscate", name, getattr(self, name)))
        object.__setattr__(self, "period", positive("Lemniscate", "period", self.period))
        object.__setattr__(self, "center", _point("Lemniscate", "center", self.center))
        object.__setattr__(self, "tilt", finite("Lemniscate", "tilt", self.tilt))

    @property
    def duration(self) -> float:
        return math.inf

    @property
    def peak_speed(self) -> float:
        """Speed through the centre, the highest [m/s]."""
        omega = 2.0 * math.pi / self.period
        return omega * math.hypot(self.length / 2.0, self.width)

    def sample_times(self) -> np.ndarray:
        return np.linspace(0.0, self.period, SAMPLES)

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        omega = 2.0 * math.pi / self.period
        _, sin_1 = _harmonic(t, omega, 0.0)
        _, sin_2 = _harmonic(t, 2.0 * omega, 0.0)
        across = 0.5 * self.width * sin_2
        out = np.zeros((t.size, ORDERS, 3))
        out[:, :, 0] = 0.5 * self.length * sin_1
        out[:, :, 1] = math.cos(self.tilt) * across
        out[:, :, 2] = math.sin(self.tilt) * across
        out[:, 0] += self.center
        return out


def _snap_cost(degree: int) -> np.ndarray:
    """``∫₀¹ (d⁴p/dτ⁴)² dτ`` as a quadratic form in the coefficients of ``p(τ) = Σ c_k τ^k``."""
    k = np.arange(degree + 1)
    falling = np.where(k >= SNAP, [math.perm(int(i), SNAP) for i in k], 0)
    power = k[:, None] + k[None, :] - 2 * SNAP + 1
    with np.errstate(divide="ignore"):
        cost = np.outer(falling, falling) / np.where(power > 0, power, 1)
    return np.where(power > 0, cost, 0.0)


def _row(degree: int, order: int, tau: float) -> np.ndarray:
    """Coefficients of ``d^order p / dτ^order`` at ``tau`` (a row of the constraint matrix)."""
    k = np.arange(degree + 1)
    row = np.zeros(degree + 1)
    use = k >= order
    row[use] = [math.perm(int(i), order) * tau ** (int(i) - order) for i in k[use]]
    return row


def polynomial_derivatives(
    coefficients: np.ndarray, tau: np.ndarray, duration: np.ndarray | float
) -> np.ndarray:
    """Value and first four time derivatives of ``p(τ) = Σ c_k τ^k`` with ``τ = t / duration``.

    Parameters
    ----------
    coefficients : ndarray, shape (n, degree + 1, 3) or (degree + 1, 3)
        Per sample (or shared) coefficients of the three axes.
    tau : ndarray, shape (n,)
        Normalised times.
    duration : float or ndarray, shape (n,)
        The time one unit of ``τ`` lasts [s].

    Returns
    -------
    ndarray, shape (n, 5, 3)
    """
    width = coefficients.shape[-2]
    k = np.arange(width)
    powers = tau[:, None] ** k[None, :]  # τ^k, shape (n, width)
    scale = np.asarray(duration, dtype=float).reshape(-1, 1)
    out = np.empty((tau.size, ORDERS, 3))
    for order in range(ORDERS):
        # d^r/dτ^r τ^k = k!/(k-r)! τ^(k-r); the column shifts by r.
        factor = np.array([math.perm(int(i), order) for i in k[order:]], dtype=float)
        basis = powers[:, : width - order] * factor
        c = coefficients[..., order:, :]
        value = np.einsum("nk,nkd->nd", basis, c) if c.ndim == 3 else basis @ c
        out[:, order] = value / scale**order
    return out


@dataclass(frozen=True)
class Waypoints:
    """A minimum-snap path through waypoints, at rest at the first and the last.

    One polynomial of degree 9 per leg, in normalised time ``τ = (t − t_i)/T_i``. The path
    minimises ``∫ |p⁗|² dt`` subject to: passing through every waypoint at its time, zero
    velocity, acceleration, jerk and snap at both ends, and continuity of velocity through snap
    at each interior waypoint (or, with ``stop``, rest there through snap). The path is thus
    continuous through snap everywhere, also where it comes to rest (it holds still before its
    start and after its end). This equality-constrained quadratic programme is solved exactly
    from its KKT system with ``scipy.linalg.solve`` (one factorisation for the three axes), in
    units of the shortest leg's time, so that its accuracy does not depend on the time scale.

    Degree 7 would be the unconstrained optimum's degree, but it cannot also bring the snap to
    0 at an end (a single leg from rest to rest through jerk already takes its 8 coefficients);
    degree 9 can, at the price of a higher snap cost than a path whose snap jumps at its ends
    (a quarter more on a 2 m square in legs of 2 s), and of the 5th and 6th derivatives, which
    jump at the interior waypoints.

    Parameters
    ----------
    points : sequence of (x, y, z)
        At least two waypoints [m]; consecutive points must differ.
    times : sequence of float, optional
        Arrival time at each waypoint [s], increasing from 0. Exactly one of ``times`` and
        ``max_speed`` is given. Each leg lasts 1 ms to 1e6 s (:data:`LEG_TIMES`), and the
        shortest at least 1/100 of the longest (:data:`LEG_RATIO`).
    max_speed : float, optional
        Highest speed of the path [m/s]: legs get times proportional to their length, then all
        times are scaled together (which keeps the minimum-snap shape) so that the peak speed,
        found on a grid of 400 points per leg, equals ``max_speed``. The leg times are bounded as
        for ``times``, so the shortest leg is at least 1/100 of the longest in length.
    stop : bool
        Come to rest at every waypoint (velocity, acceleration, jerk and snap zero there): each
        leg is then a straight line. Without stops the path keeps moving through the interior
        waypoints, and rounds, and overshoots, sharp corners.
    """

    points: Sequence[Sequence[float]]
    times: Sequence[float] | None = None
    max_speed: float | None = None
    stop: bool = False
    coefficients: np.ndarray = field(init=False, repr=False, compare=False)  # (legs, 10, 3)
    knots: np.ndarray = field(init=False, repr=False, compare=False)  # (legs + 1,) [s]

    DEGREE = 9

    def __post_init__(self) -> None:
        pts = [_point("Waypoints", f"points[{i}]", p) for i, p in enumerate(self.points)]
        if len(pts) < 2:
            raise ConfigurationError(f"Waypoints.points needs at least 2 points, got {len(pts)}")
        pts_arr = np.array(pts)
        legs = np.linalg.norm(np.diff(pts_arr, axis=0), axis=1)
        if np.any(legs == 0.0):
            k = int(np.flatnonzero(legs == 0.0)[0])
            raise ParameterError(f"Waypoints.points[{k + 1}] repeats points[{k}]")
        if (self.times is None) == (self.max_speed is None):
            raise ConfigurationError("Waypoints takes exactly one of times and max_speed")
        if self.times is not None:
            times = np.array(
                [finite("Waypoints", f"times[{i}]", v) for i, v in enumerate(self.times)]
            )
            if times.size != len(pts):
                raise ConfigurationError(
                    f"Waypoints.times must have one time per point ({len(pts)}), got {times.size}"
                )
            if times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
                raise ParameterError("Waypoints.times must start at 0 and increase")
            durations = np.diff(times)
            _check_leg_spread(durations, "times", "s", "space the times more evenly")
            _check_leg_times(durations, "Waypoints.times:", "times")
            object.__setattr__(self, "times", tuple(float(v) for v in times))
        else:
            object.__setattr__(
                self, "max_speed", positive("Waypoints", "max_speed", self.max_speed)
            )
            _check_leg_spread(
                legs,
                "points",
                "m",
                "with max_speed the leg times follow the lengths: drop a waypoint or give times",
            )
            durations = legs / legs.max()  # scaled to max_speed below
        object.__setattr__(self, "points", tuple(pts))
        if not isinstance(self.stop, bool):
            raise ConfigurationError(f"Waypoints.stop must be true or false, got {self.stop!r}")
        coefficients = self._solve(pts_arr, durations, self.stop)
        if self.max_speed is not None:
            # Scaling every leg's time by s keeps the τ-coefficients (the constraints and the
            # cost scale alike) and divides every speed by s.
            durations = durations * (self._peak_speed(coefficients, durations) / self.max_speed)
            _check_leg_times(durations, f"Waypoints.max_speed = {self.max_speed:g} m/s:", "points")
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "knots", np.concatenate([[0.0], np.cumsum(durations)]))

    @classmethod
    def _solve(cls, points: np.ndarray, durations: np.ndarray, stop: bool) -> np.ndarray:
        n_legs, width = durations.size, cls.DEGREE + 1
        n = n_legs * width
        cost = np.zeros((n, n))
        block = _snap_cost(cls.DEGREE)
        rows: list[np.ndarray] = []
        rhs: list[np.ndarray] = []

        def constraint(entries: list[tuple[int, np.ndarray]], value: np.ndarray) -> None:
            row = np.zeros(n)
            for leg, coefficients in entries:
                row[leg * width : (leg + 1) * width] += coefficients
            rows.append(row)
            rhs.append(value)

        zero = np.zeros(3)
        # Time is measured in units of the shortest leg, which makes the system independent of
        # the time scale: ∫ snap² dt = T^-7 ∫ (d⁴p/dτ⁴)² dτ, and d^r/dt^r = T^-r d^r/dτ^r.
        relative = durations.min() / durations
        rest = range(1, SNAP + 1)  # velocity through snap
        for i in range(n_legs):
            sl = slice(i * width, (i + 1) * width)
            cost[sl, sl] = block * relative[i] ** 7
            constraint([(i, _row(cls.DEGREE, 0, 0.0))], points[i])
            constraint([(i, _row(cls.DEGREE, 0, 1.0))], points[i + 1])
        for order in rest:  # at rest at both ends
            constraint([(0, _row(cls.DEGREE, order, 0.0))], zero)
            constraint([(n_legs - 1, _row(cls.DEGREE, order, 1.0))], zero)
        for i in range(n_legs - 1):
            for order in rest if stop else ():  # at rest on both sides of a stop
                constraint([(i, _row(cls.DEGREE, order, 1.0))], zero)
                constraint([(i + 1, _row(cls.DEGREE, order, 0.0))], zero)
            # A leg from rest to rest has no freedom left (10 conditions on 10 coefficients).
            for order in () if stop else rest:
                constraint(
                    [(i, _row(cls.DEGREE, order, 1.0) * relative[i] ** order),
                     (i + 1, -_row(cls.DEGREE, order, 0.0) * relative[i + 1] ** order)],
                    zero,
                )  # fmt: skip
        a, b = np.array(rows), np.array(rhs)
        # Each constraint row scaled to a largest entry of 1 and the cost to one of 1: the same
        # solution, the multipliers rescaled (it halves the error at the waypoints).
        row_scale = 1.0 / np.abs(a).max(axis=1, keepdims=True)
        a, b = a * row_scale, b * row_scale
        m = a.shape[0]
        kkt = np.block([[2.0 * cost / np.abs(cost).max(), a.T], [a, np.zeros((m, m))]])
        from scipy import linalg  # here: a scenario file is checked without SciPy

        with warnings.catch_warnings():
            # scipy warns below rcond = eps; the leg-time ratio bound keeps the solution accurate
            # to about 1e-9 of the path's extent there (LEG_RATIO), which the tests check.
            warnings.simplefilter("ignore", linalg.LinAlgWarning)
            solution = linalg.solve(kkt, np.concatenate([np.zeros((n, 3)), b]))
        return np.asarray(solution[:n].reshape(n_legs, width, 3))

    @classmethod
    def _peak_speed(cls, coefficients: np.ndarray, durations: np.ndarray) -> float:
        tau = np.linspace(0.0, 1.0, 400)
        k = np.arange(1, cls.DEGREE + 1)
        powers = tau[:, None] ** (k - 1)[None, :]
        velocity = np.einsum("tk,lkd->ltd", powers * k, coefficients[:, 1:])
        velocity /= durations[:, None, None]
        return float(np.linalg.norm(velocity, axis=-1).max())

    @property
    def duration(self) -> float:
        return float(self.knots[-1])

    def sample_times(self) -> np.ndarray:
        return np.linspace(self.knots[:-1], self.knots[1:], SAMPLES, axis=1).ravel()

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        """Position and four derivatives; before 0 and after the end, at rest at the ends."""
        clamped = np.clip(t, 0.0, self.duration)
        leg = np.searchsorted(self.knots, clamped, side="right") - 1
        leg = np.clip(leg, 0, self.knots.size - 2)
        durations = np.diff(self.knots)[leg]
        tau = (clamped - self.knots[leg]) / durations
        out = polynomial_derivatives(self.coefficients[leg], tau, durations)
        out[(t < 0.0) | (t > self.duration), 1:] = 0.0
        return out


def _check_leg_spread(sizes: np.ndarray, key: str, unit: str, remedy: str) -> None:
    """Refuse legs (times or lengths) whose shortest is below LEG_RATIO of the longest."""
    k = int(np.argmin(sizes))
    if sizes[k] < LEG_RATIO * sizes.max():
        raise ParameterError(
            f"Waypoints.{key}: the shortest leg ({key}[{k}] to {key}[{k + 1}], {sizes[k]:.3g} "
            f"{unit}) is less than 1/{1 / LEG_RATIO:g} of the longest ({sizes.max():.3g} {unit}); "
            f"{remedy}"
        )


def _check_leg_times(durations: np.ndarray, what: str, key: str) -> None:
    """Refuse leg times [s] outside LEG_TIMES; ``what`` heads the message."""
    low, high = LEG_TIMES
    outside = (durations < low) | (durations > high)
    if np.any(outside):
        k = int(np.flatnonzero(outside)[0])
        raise ParameterError(
            f"{what} leg {key}[{k}] to {key}[{k + 1}] lasts {durations[k]:.3g} s; each leg lasts "
            f"{low:g} s to {high:g} s"
        )
