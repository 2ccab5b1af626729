"""Monte Carlo draws: perturbed vehicles, initial states and disturbances, per run index.

Run ``k`` of a campaign with seed ``s`` reads its numbers from a counter-based generator,
``Philox`` keyed by the seed: :data:`N_SLOTS` uniforms at counter blocks that belong to run ``k``
alone (:func:`draws`), each quantity at its own slot. A run's draws therefore depend on
``(s, k)`` only: not on the batch size, the chunking, the thread or the worker that runs it,
nor on which other quantities are randomised; and a chunk of runs is drawn in one call.
The measurement-noise stream of run ``k`` is the engine's, from ``SeedSequence(s,
spawn_key=(k,))`` (:mod:`quadtrack.disturbances`), independent of these draws.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from quadtrack.disturbances import Disturbance, Sinusoid
from quadtrack.dynamics import N_STATES, STATE_NAMES
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.plants import LAG_STABILITY

# Vehicle fields a campaign may perturb (relative spreads); Jr, l and g are left to the file.
# The motors' fields draw from a stream of their own (MOTOR_STREAM), so that adding them left
# every earlier campaign's draws as they were.
VEHICLE_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "d", "K1", "K2", "K3", "K4", "K5", "K6")
MOTOR_FIELDS = ("tau_m", "omega_max")
PERTURBABLE = VEHICLE_FIELDS + MOTOR_FIELDS
DISTRIBUTIONS = ("uniform", "normal")
STREAM = 0x4D43  # spawn-key word of the campaign draws, apart from the noise streams
MOTOR_STREAM = 0x4D44  # the motors' fields and the measurement delay (4 slots a run)
MAX_SINUSOIDS = 16
# The most runs a campaign has (and the highest run index + 1): run k's draws start at Philox
# counter block k N_SLOTS / 4, far inside the counter's 64-bit word.
MAX_RUNS = 10**8
TRUNCATION = 3.0  # normal spreads are truncated at this many standard deviations
# Slots of the per-run draw vectors: vehicle fields, initial states, then per sinusoid.
_VEHICLE_SLOT = 0
_INITIAL_SLOT = len(VEHICLE_FIELDS)
_SINUSOID_SLOT = _INITIAL_SLOT + N_STATES
N_SLOTS = _SINUSOID_SLOT + 2 * MAX_SINUSOIDS


@dataclass(frozen=True)
class FieldSpread:
    """One quantity's spread: ``uniform`` in ``±size`` or ``normal`` with s.d. ``size``.

    Normal draws follow the normal distribution truncated at 3 s.d. (drawn by inverting its
    distribution function, so no draw sits on the bounds), so that a relative spread below 33 %
    can never make a mass or an inertia zero or negative.
    """

    size: float
    distribution: str = "uniform"

    def __post_init__(self) -> None:
        if self.distribution not in DISTRIBUTIONS:
            raise ConfigurationError(
                f"unknown distribution {self.distribution!r}; allowed: {', '.join(DISTRIBUTIONS)}"
            )
        if not (math.isfinite(self.size) and self.size >= 0.0):
            raise ParameterError(f"spread must be finite and >= 0, got {self.size!r}")

    @property
    def reach(self) -> float:
        """Largest deviation a draw can give (in the spread's unit)."""
        return self.size if self.distribution == "uniform" else 3.0 * self.size

    def sample(self, uniform: np.ndarray) -> np.ndarray:
        """The deviations for runs, from one uniform in [0, 1) each."""
        if self.distribution == "uniform":
            return self.size * (2.0 * uniform - 1.0)
        from scipy.special import ndtr, ndtri

        low = ndtr(-TRUNCATION)
        return np.asarray(self.size * ndtri(low + uniform * (1.0 - 2.0 * low)))


@dataclass(frozen=True)
class Spread:
    """What a Monte Carlo campaign randomises, and by how much.

    ``vehicle``: relative spreads [%] of :data:`VEHICLE_FIELDS`; ``initial``: absolute spreads
    of initial states [rad, rad/s, m, m/s] by name; ``amplitude_pct``: relative spread of every
    disturbance sinusoid's amplitude [%]; ``phase``: spread of their phases [rad]; ``delay``:
    the measurement delay varies by a whole number of control periods, uniform in
    ``±delay`` around the scenario's (and never below 0). The motors' fields (``tau_m``,
    ``omega_max``) spread like the vehicle's; a field the vehicle does not have (no rotor
    limit, ``tau_m = 0``) stays as it is.
    """

    vehicle: Mapping[str, FieldSpread] = field(default_factory=dict)
    initial: Mapping[str, FieldSpread] = field(default_factory=dict)
    amplitude_pct: FieldSpread = FieldSpread(0.0)
    phase: FieldSpread = FieldSpread(0.0)
    delay: int = 0  # [control periods]

    def __post_init__(self) -> None:
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise ParameterError(f"delay must be an integer >= 0, got {self.delay!r}")
        for name, spread in self.vehicle.items():
            if name not in PERTURBABLE:
                raise ConfigurationError(
                    f"unknown vehicle field {name!r}; allowed: {', '.join(PERTURBABLE)}"
                )
            if spread.reach >= 100.0:
                raise ParameterError(
                    f"the spread of {name} reaches {spread.reach:g} %, which can make it <= 0; "
                    "keep it below 100 % (below 33.3 % for a normal spread)"
                )
        for name in self.initial:
            if name not in STATE_NAMES:
                raise ConfigurationError(
                    f"unknown state {name!r}; allowed: {', '.join(STATE_NAMES)}"
                )
        if self.amplitude_pct.reach >= 100.0:
            raise ParameterError(
                f"the amplitude spread reaches {self.amplitude_pct.reach:g} %; keep it below 100 %"
            )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready description (stored with a campaign's results)."""
        return dataclasses.asdict(self)


DEFAULT_SPREAD = Spread(
    vehicle={name: FieldSpread(10.0) for name in VEHICLE_FIELDS},
    amplitude_pct=FieldSpread(20.0),
    phase=FieldSpread(math.pi),
)  # a scenario file without a [montecarlo] table: +-10 % vehicle, +-20 % and any phase


def check_reach(
    spread: Spread,
    params: QuadrotorParams,
    *,
    plant: str,
    dt: float,
    integrator: str,
    initial_state: np.ndarray,
    measurement_delay: int,
    control_samples: int,
) -> None:
    """Refuse a spread whose extreme draws give a run that cannot fly or be simulated, so that
    a campaign is refused before it starts, not part-way through.

    Each spread is taken at its ends: ``±size`` for a uniform spread, ``±3 SD`` for a normal
    one (its truncation, :data:`TRUNCATION`; no draw reaches further, but for rounding).
    Checked there: the lowest ``tau_m`` against the integrator's stability on the motor lag
    (:data:`quadtrack.plants.LAG_STABILITY`); the heaviest, weakest vehicle (``m`` up, ``b``
    and ``omega_max`` down) and the lightest, strongest one (``m`` down, ``b`` up) against
    hovering within the rotor limits (:class:`QuadrotorParams`); the largest ``|theta|`` of
    the initial state on the rigid-body plant (below 90 deg); and the longest measurement
    delay against the run's control samples (``control_samples``; 0 for continuous control).
    That a relative spread stays below 100 % (no field reaches 0) is :class:`Spread`'s check.

    Raises
    ------
    ParameterError
        Its message starts with the ``[montecarlo]`` key refused: ``montecarlo.KEY: …``.
    """

    _check_motor_lag(spread, params, plant, dt, integrator)
    _check_hover(spread, params)
    _check_pitch(spread, plant, initial_state)
    _check_delay(spread, measurement_delay, control_samples)


def _reach(spread: Spread, name: str) -> float:
    """The spread's largest relative change of vehicle field ``name`` (0: none)."""
    found = spread.vehicle.get(name)
    return 0.0 if found is None else 0.01 * found.reach


def _check_motor_lag(
    spread: Spread, params: QuadrotorParams, plant: str, dt: float, integrator: str
) -> None:
    """Refuse a ``tau_m`` spread whose shortest motor lag the integrator cannot damp at
    ``dt`` on the rigid-body plant."""
    if plant == "rigid-body" and params.tau_m > 0.0 and _reach(spread, "tau_m") > 0.0:
        lowest = params.tau_m * (1.0 - _reach(spread, "tau_m"))
        bound = LAG_STABILITY[integrator]
        if not dt < bound * lowest:
            raise ParameterError(
                f"montecarlo.vehicle.tau_m: the spread reaches tau_m = {lowest:.3g} s "
                f"(-{100 * _reach(spread, 'tau_m'):g} % of {params.tau_m:g} s), too short for "
                f"dt = {dt:g} s: {integrator} is stable on the motor lag only for dt < "
                f"{bound:.4g} tau_m; narrow the spread or lower dt"
            )


def _check_hover(spread: Spread, params: QuadrotorParams) -> None:
    """Refuse spreads whose corner vehicles cannot hover within the rotor limits."""
    # The corner vehicles that hover nearest omega_max (heavy, weak rotors) and nearest
    # omega_min (light, strong rotors): the hover speed sqrt(m g / (4 b)) is monotonic in each.
    corners = []
    if params.omega_max is not None:
        corners.append({"m": +1.0, "b": -1.0, "omega_max": -1.0})
    if params.omega_min is not None:
        corners.append({"m": -1.0, "b": +1.0})
    for corner in corners:
        moved = {name: sign for name, sign in corner.items() if _reach(spread, name) > 0.0}
        if not moved:
            continue
        changes = {
            name: getattr(params, name) * (1.0 + sign * _reach(spread, name))
            for name, sign in moved.items()
        }
        try:
            dataclasses.replace(params, **changes)
        except ParameterError as error:
            where = ", ".join(
                f"{name} {'+' if sign > 0 else '-'}{100 * _reach(spread, name):g} %"
                for name, sign in moved.items()
            )
            detail = str(error).removeprefix("QuadrotorParams.")
            raise ParameterError(
                f"montecarlo.vehicle: the draw at the spreads' extremes ({where}) cannot hover: "
                f"{detail}; narrow the spreads"
            ) from None


def _check_pitch(spread: Spread, plant: str, initial_state: np.ndarray) -> None:
    """Refuse a ``theta`` spread that reaches pi/2 in magnitude on the rigid-body plant."""
    theta = spread.initial.get("theta")
    if plant == "rigid-body" and theta is not None and theta.reach > 0.0:
        top = abs(float(initial_state[STATE_NAMES.index("theta")])) + theta.reach
        if top >= math.pi / 2:
            raise ParameterError(
                f"montecarlo.initial.theta: the spread reaches a pitch of {top:.4g} rad in "
                "magnitude, at or beyond pi/2, where the rigid-body plant's ZYX Euler angles "
                "are singular; keep abs(theta) + spread < pi/2"
            )


def _check_delay(spread: Spread, measurement_delay: int, control_samples: int) -> None:
    """Refuse a delay spread under continuous control, or one whose longest delay passes the
    run's control samples."""
    if spread.delay and control_samples == 0:
        raise ParameterError(
            "montecarlo.delay: counts control periods: it needs control_period (sampled control)"
        )
    longest = measurement_delay + spread.delay
    if spread.delay and longest > control_samples:
        raise ParameterError(
            f"montecarlo.delay: must keep measurement_delay + delay at most {control_samples} "
            f"(the control periods of the run), got {measurement_delay} + {spread.delay}"
        )


@functools.lru_cache(maxsize=64)
def _key(seed: int) -> np.ndarray:
    return np.random.SeedSequence(seed).generate_state(2, np.uint64)


def draws(seed: int, runs: range, stream: int = STREAM, slots: int = N_SLOTS) -> np.ndarray:
    """The uniforms of runs ``runs``: shape ``(len(runs), slots)``, in [0, 1).

    Philox is counter-based: the key comes from the seed, and run ``k`` owns the counter blocks
    ``k slots / 4`` onwards (four numbers a block) in the stream ``stream``, so any range of
    runs is one call that gives each run the numbers it would get alone.
    """
    start = np.array([runs.start * (slots // 4), 0, 0, stream], dtype=np.uint64)
    rng = np.random.Generator(np.random.Philox(key=_key(seed), counter=start))
    return rng.random((len(runs), slots))


Draw = tuple[QuadrotorParams, np.ndarray, Disturbance | None]


def delays(spread: Spread, seed: int, runs: range, delay: int) -> np.ndarray:
    """Each run's measurement delay [control periods]: ``delay`` moved by a whole number in
    ``±spread.delay``, each equally likely, and at least 0."""
    if spread.delay == 0:
        return np.full(len(runs), delay, dtype=np.int64)
    uniform = draws(seed, runs, MOTOR_STREAM, 4)[:, len(MOTOR_FIELDS)]
    shift = np.floor(uniform * (2 * spread.delay + 1)).astype(np.int64) - spread.delay
    return np.asarray(np.maximum(delay + shift, 0), dtype=np.int64)


def perturb_runs(
    spread: Spread,
    seed: int,
    runs: range,
    params: QuadrotorParams,
    initial_state: np.ndarray,
    disturbance: Disturbance | None,
) -> list[Draw]:
    """Vehicle, initial state and disturbance of each run of ``runs`` of the campaign ``seed``."""
    if runs.step != 1:
        raise ConfigurationError(f"runs must be consecutive, got {runs}")
    uniform = draws(seed, runs)
    motors = draws(seed, runs, MOTOR_STREAM, 4)
    scales = {
        name: 1.0
        + 0.01
        * s.sample(
            uniform[:, _VEHICLE_SLOT + VEHICLE_FIELDS.index(name)]
            if name in VEHICLE_FIELDS
            else motors[:, MOTOR_FIELDS.index(name)]
        )
        for name, s in spread.vehicle.items()
        if getattr(params, name) is not None
    }
    x0 = np.tile(np.asarray(initial_state, dtype=float), (len(runs), 1))
    for name, s in spread.initial.items():
        x0[:, STATE_NAMES.index(name)] += s.sample(
            uniform[:, _INITIAL_SLOT + STATE_NAMES.index(name)]
        )
    terms = () if disturbance is None else tuple(disturbance.sinusoids)
    if len(terms) > MAX_SINUSOIDS:
        raise ConfigurationError(
            f"a randomised disturbance may have at most {MAX_SINUSOIDS} sinusoids, got {len(terms)}"
        )
    amplitude = [1.0 + 0.01 * spread.amplitude_pct.sample(uniform[:, _SINUSOID_SLOT + 2 * i])
                 for i in range(len(terms))]  # fmt: skip
    shift = [spread.phase.sample(uniform[:, _SINUSOID_SLOT + 2 * i + 1]) for i in range(len(terms))]
    drawn: list[Draw] = []
    for k in range(len(runs)):
        changes = {name: getattr(params, name) * float(scale[k]) for name, scale in scales.items()}
        vehicle = dataclasses.replace(params, **changes) if changes else params
        own = disturbance
        if disturbance is not None and terms:
            own = Disturbance(bias=disturbance.bias, sinusoids=tuple(
                Sinusoid(t.channel, t.amplitude * float(amplitude[i][k]), t.omega,
                         t.phase + float(shift[i][k]))
                for i, t in enumerate(terms)))  # fmt: skip
        drawn.append((vehicle, x0[k], own))
    return drawn


def perturb(
    spread: Spread,
    seed: int,
    run: int,
    params: QuadrotorParams,
    initial_state: np.ndarray,
    disturbance: Disturbance | None,
) -> Draw:
    """Vehicle, initial state and disturbance of run ``run`` (:func:`perturb_runs`)."""
    return perturb_runs(spread, seed, range(run, run + 1), params, initial_state, disturbance)[0]
