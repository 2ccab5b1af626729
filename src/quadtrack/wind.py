"""Wind: the velocity of the air the vehicle flies in, in the earth frame.

The plants' translational drag acts on the velocity relative to the air, ``v - w(t)``
(:mod:`quadtrack.kernels.model`, :mod:`quadtrack.kernels.rigid_body`). :class:`Wind` sums
three models, each optional:

* a steady wind, a constant vector [m/s];
* discrete gusts (:class:`Gust`), each the ``1 - cos`` ramp of MIL-F-8785C: zero before its
  start, ``peak (1 - cos(pi r)) / 2`` while it rises (``r`` the fraction of its rise time
  gone), then ``peak`` for the rest of the run. A gust that passes is two gusts: the second,
  later, with the opposite peak;
* Dryden turbulence (:class:`Dryden`): the along-wind component a first-order, the cross-wind
  and vertical components second-order Gauss-Markov processes with the autocorrelations of
  MIL-F-8785C, ``R_u(tau) = sigma_u^2 exp(-V tau / L_u)`` and
  ``R(tau) = sigma^2 (1 - V tau / (2 L)) exp(-V tau / L)``, where ``V`` is the speed at which
  the frozen turbulence field passes the vehicle (Taylor's hypothesis): the mean wind's, or
  ``airspeed`` where that is larger.

Turbulence is sampled every ``sample_period`` from a stream made of ``(seed, run)`` only, so run
*k* of a Monte Carlo campaign replays bit for bit, whatever its batch; the engine interpolates
it linearly between samples. The samples are exact: the discrete process is the continuous one
at the sample times (each filter's matrix exponential and its stationary covariance), started
from its stationary distribution.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadtrack._validate import finite, non_negative, positive
from quadtrack.errors import ParameterError
from quadtrack.streams import by_rows, standard_normals

FEET = 0.3048  # [m]
KNOTS = 1852.0 / 3600.0  # [m/s]
# MIL-F-8785C's wind speeds at 20 ft for light, moderate and severe low-altitude turbulence.
INTENSITIES = {"light": 15.0 * KNOTS, "moderate": 30.0 * KNOTS, "severe": 45.0 * KNOTS}
TURBULENCE_STREAM = 1  # spawn-key suffix: turbulence draws never share the noise's stream


def _vector(owner: str, name: str, value: object) -> tuple[float, float, float]:
    """Three finite numbers, as a tuple."""
    values = tuple(np.asarray(value, dtype=object).ravel()) if value is not None else ()
    if len(values) != 3:
        raise ParameterError(f"{owner}.{name} must be 3 numbers [x, y, z], got {value!r}")
    x, y, z = (finite(owner, name, v) for v in values)
    return x, y, z


@dataclass(frozen=True)
class Gust:
    """A discrete gust: the ``1 - cos`` ramp of MIL-F-8785C from ``start`` over ``rise``
    seconds to ``peak`` (earth frame) [m/s], held after."""

    start: float  # [s]
    rise: float  # [s]
    peak: tuple[float, float, float]  # [m/s]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", non_negative("Gust", "start", self.start))
        object.__setattr__(self, "rise", positive("Gust", "rise", self.rise))
        object.__setattr__(self, "peak", _vector("Gust", "peak", self.peak))


@dataclass(frozen=True)
class Dryden:
    """Dryden turbulence with intensities ``sigma`` [m/s] and scale lengths ``scale`` [m],
    each ``(along-wind u, cross-wind v, vertical w)``.

    ``u`` is along the steady wind's horizontal direction (the x axis where it has none),
    ``v`` horizontal to its left, ``w`` up. ``airspeed`` [m/s] is the least speed ``V`` of the
    field past the vehicle, which sets the time scales ``L / V``.
    """

    sigma: tuple[float, float, float]
    scale: tuple[float, float, float]
    airspeed: float = 0.0
    # [s]: 20 Hz, about 40 times the highest corner frequency V / (2 pi L) of the low-altitude
    # forms (L_w >= 10 ft) in winds up to 10 m/s; the engine interpolates between samples.
    sample_period: float = 0.05

    def __post_init__(self) -> None:
        sigma = _vector("Dryden", "sigma", self.sigma)
        scale = _vector("Dryden", "scale", self.scale)
        for name, values, check in (("sigma", sigma, non_negative), ("scale", scale, positive)):
            for value in values:
                check("Dryden", name, value)
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "airspeed", non_negative("Dryden", "airspeed", self.airspeed))
        object.__setattr__(
            self, "sample_period", positive("Dryden", "sample_period", self.sample_period)
        )

    @classmethod
    def low_altitude(
        cls, height: float, w20: float, *, airspeed: float = 0.0, sample_period: float = 0.05
    ) -> Dryden:
        """MIL-F-8785C's low-altitude intensities and scales at ``height`` [m] for the wind
        speed ``w20`` [m/s] at 20 ft (6.1 m).

        In feet, with ``h`` floored at 10 ft (the form's lower limit):
        ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``; ``sigma_w = 0.1 W20``,
        ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``. The forms hold below
        1000 ft (305 m); a greater height is refused.
        """
        h = positive("Dryden", "height", height) / FEET
        if h > 1000.0:
            raise ParameterError(
                f"Dryden.height must be <= {1000.0 * FEET:.1f} m (1000 ft, the low-altitude "
                f"forms' limit), got {height!r}"
            )
        h = max(h, 10.0)
        factor = 0.177 + 0.000823 * h
        length = h / factor**1.2 * FEET
        sigma_w = 0.1 * non_negative("Dryden", "w20", w20)
        sigma_uv = sigma_w / factor**0.4
        return cls(
            sigma=(sigma_uv, sigma_uv, sigma_w),
            scale=(length, length, h * FEET),
            airspeed=airspeed,
            sample_period=sample_period,
        )

    def speed(self, mean_wind: Sequence[float]) -> float:
        """``V`` [m/s]: the mean wind's speed, or ``airspeed`` where that is larger; refused
        where it is 0 and the turbulence is not (its time scales ``L / V`` need it)."""
        speed = max(float(np.linalg.norm(mean_wind)), self.airspeed)
        if speed == 0.0 and any(self.sigma):
            raise ParameterError(
                "wind.dryden: turbulence needs a mean wind or an airspeed: its time scales are "
                "L / V; give wind.steady or wind.dryden.airspeed (> 0)"
            )
        return speed

    def samples(
        self, duration: float, mean_wind: Sequence[float], seed: int, runs: Sequence[int]
    ) -> np.ndarray:
        """Turbulence of each run in ``runs`` at ``0, sample_period, ...`` past ``duration``,
        earth frame: shape ``(len(runs), n, 3)`` [m/s].

        Every sample of run ``k`` comes from the stream ``(seed, k)`` alone
        (:func:`standard_normals`), and each run's recursion reads its own draws only, so a
        run's samples do not depend on the others.
        """
        from quadtrack.kernels.turbulence import dryden_rows

        speed = self.speed(mean_wind)
        n = math.ceil(duration / self.sample_period) + 2
        draws = standard_normals(seed, runs, TURBULENCE_STREAM, (n, 5))
        h = self.sample_period
        e_u, e_v = _wind_axes(mean_wind)
        out = np.empty((len(runs), n, 3))
        filters = (
            np.array(_first_order(self.sigma[0], self.scale[0] / speed, h)),
            np.array(_second_order(self.sigma[1], self.scale[1] / speed, h)),
            np.array(_second_order(self.sigma[2], self.scale[2] / speed, h)),
            np.array([e_u[0], e_u[1], e_v[0], e_v[1]]),
        )
        by_rows(dryden_rows, (draws, *filters, out), rows=(0, 5))
        return out


def _wind_axes(mean_wind: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along the mean wind's horizontal direction and to its left."""
    x, y = float(mean_wind[0]), float(mean_wind[1])
    norm = math.hypot(x, y)
    e_u = np.array([1.0, 0.0, 0.0]) if norm == 0.0 else np.array([x / norm, y / norm, 0.0])
    return e_u, np.array([-e_u[1], e_u[0], 0.0])


def _first_order(sigma: float, tau: float, h: float) -> tuple[float, float, float]:
    """A stationary first-order Gauss-Markov process ``R(t) = sigma^2 exp(-t / tau)`` at steps
    ``h``: ``x' = a x + sigma sqrt(1 - a^2) n``, ``a = exp(-h / tau)``, started at
    ``sigma n``. Returns ``(sigma, a, sigma sqrt(1 - a^2))`` for
    :func:`quadtrack.kernels.turbulence.dryden_rows`."""
    a = math.exp(-h / tau)
    return sigma, a, sigma * math.sqrt(1.0 - a * a)


# Kept per (sigma, tau, h): a campaign's batches reuse them, and each takes 0.2 ms of LAPACK on
# one idle core, 10 ms or more where LAPACK's threads wait for busy cores.
@functools.lru_cache(maxsize=64)
def _second_order(sigma: float, tau: float, h: float) -> tuple[float, ...]:
    """A stationary process with ``R(t) = sigma^2 (1 - t / (2 tau)) exp(-t / tau)`` at steps
    ``h``, as :func:`quadtrack.kernels.turbulence.dryden_rows` steps it.

    The Dryden filter ``(1 + sqrt(3) tau s) / (1 + tau s)^2`` on white noise: states ``x1``,
    ``x2 = x1'`` with ``x2' = -x1 / tau^2 - 2 x2 / tau + w``, output
    ``c (x1 + sqrt(3) tau x2)``. Exact steps: ``x' = Phi x + L n`` with
    ``Phi = expm(A h)``, ``L L^T = P - Phi P Phi^T`` and ``P`` the stationary covariance,
    from which the first state is drawn (``x = S n``, ``S S^T = P``); ``c`` makes the
    output's variance ``sigma^2``.

    Returns
    -------
    tuple of 12 float
        ``S`` (lower: ``S00, S10, S11``), ``Phi`` row by row, ``L`` (lower), ``c``.
    """
    from scipy.linalg import cholesky, expm, solve_continuous_lyapunov

    a = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    p = solve_continuous_lyapunov(a, -np.array([[0.0, 0.0], [0.0, 1.0]]))
    row = np.array([1.0, math.sqrt(3.0) * tau])
    c = sigma / math.sqrt(float(row @ p @ row)) * row
    phi = expm(a * h)
    start = cholesky(p, lower=True)
    step = cholesky(p - phi @ p @ phi.T, lower=True)
    lower = ([0, 1, 1], [0, 0, 1])
    return tuple(np.concatenate([start[lower], phi.ravel(), step[lower], c]).tolist())


@dataclass(frozen=True)
class Wind:
    """The air's velocity: ``steady`` [m/s] plus ``gusts`` plus ``dryden`` turbulence."""

    steady: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gusts: tuple[Gust, ...] = ()
    dryden: Dryden | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "steady", _vector("Wind", "steady", self.steady))
        object.__setattr__(self, "gusts", tuple(self.gusts))

    @property
    def still(self) -> bool:
        """Whether the air is still: no steady wind, no gust, no turbulence."""
        calm = self.dryden is None or not any(self.dryden.sigma)
        return not any(self.steady) and not any(any(g.peak) for g in self.gusts) and calm


def lane_rows(winds: Sequence[Wind]) -> tuple[np.ndarray, int]:
    """The engine's per-lane rows of the deterministic wind of each run.

    Returns
    -------
    rows : ndarray, shape (3 + 5 n_gusts, n_runs)
        Steady wind, then per gust its start [s], ``1 / rise`` [1/s] and peak [m/s]. Runs with
        fewer gusts than the most get gusts of zero peak.
    n_gusts : int
    """
    # A batch often repeats one Wind: each object's column is built once and copied to its runs.
    runs = _by_object(winds)
    n_gusts = max(len(winds[members[0]].gusts) for members in runs.values())
    rows = np.zeros((3 + 5 * n_gusts, len(winds)))
    for members in runs.values():
        wind = winds[members[0]]
        column = np.zeros(rows.shape[0])
        column[3 + 1 :: 5] = 1.0
        column[:3] = wind.steady
        for q, gust in enumerate(wind.gusts):
            column[3 + 5 * q : 8 + 5 * q] = (gust.start, 1.0 / gust.rise, *gust.peak)
        rows[:, members] = column[:, None]
    return rows, n_gusts


def _by_object(winds: Sequence[Wind]) -> dict[int, list[int]]:
    """The runs of each distinct Wind object of a batch, by ``id``, in run order; a batch of
    one object (the usual case) is told without a pass over its runs' dictionary."""
    if winds and all(wind is winds[0] for wind in winds):
        return {id(winds[0]): list(range(len(winds)))}
    runs: dict[int, list[int]] = {}
    for k, wind in enumerate(winds):
        runs.setdefault(id(wind), []).append(k)
    return runs


def any_wind(winds: Sequence[Wind]) -> bool:
    """Whether any run of a batch flies in moving air (each distinct object looked at once)."""
    return any(not w.still for w in {id(w): w for w in winds}.values())


def turbulence_period(turbulence: Sequence[Dryden]) -> float:
    """The one sample period [s] of a batch's turbulence (``turbulence`` not empty)."""
    periods = {dryden.sample_period for dryden in turbulence}
    if len(periods) > 1:
        raise ParameterError(
            "wind.dryden.sample_period must be the same for every run of a batch, got "
            + ", ".join(f"{p:g}" for p in sorted(periods))
        )
    return periods.pop()


def turbulence_table(
    winds: Sequence[Wind],
    duration: float,
    seed: int,
    first_run: int = 0,
    *,
    runs: Sequence[int] | None = None,
) -> tuple[np.ndarray, float]:
    """Each run's turbulence samples ``(n_runs, n, 3)`` and their period [s]; ``n = 0`` where
    no run has turbulence. Run ``k`` draws from ``(seed, first_run + k)``, or from
    ``(seed, runs[k])`` where ``runs`` is given (the stepper's vehicles, each episode its own
    stream)."""
    streams = range(first_run, first_run + len(winds)) if runs is None else runs
    # Runs with the same turbulence and mean wind are drawn together (one set of filter
    # coefficients; each run's samples are its own either way). A batch often repeats one Wind:
    # runs are sorted by object first, so that each is hashed once.
    groups: dict[tuple[Dryden, tuple[float, float, float]], list[int]] = {}
    for members in _by_object(winds).values():
        wind = winds[members[0]]
        if wind.dryden is not None and any(wind.dryden.sigma):
            groups.setdefault((wind.dryden, wind.steady), []).extend(members)
    if not groups:
        return np.zeros((len(winds), 0, 3)), 1.0
    period = turbulence_period([dryden for dryden, _ in groups])
    n = math.ceil(duration / period) + 2
    if len(groups) == 1:
        (dryden, steady), members = next(iter(groups.items()))
        if members == list(range(len(winds))):  # one turbulence for all: no copy into a table
            return dryden.samples(duration, steady, seed, list(streams)), period
    table = np.zeros((len(winds), n, 3))
    for (dryden, steady), members in groups.items():
        chosen = [streams[k] for k in members]
        table[members] = dryden.samples(duration, steady, seed, chosen)[:, :n]
    return table, period
