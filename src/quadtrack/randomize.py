"""Monte Carlo draws: perturbed vehicles, initial states and disturbances, per run index.

Run ``k`` of a campaign with seed ``s`` draws everything from one counter-based generator,
``Philox`` keyed by the seed with its counter set by ``k`` (:func:`draws`), and reads its
numbers from fixed slots (a fixed number of uniforms and normals per run, each quantity at its
own slot). A run's draws therefore depend on ``(s, k)`` only: not on the batch size, the
chunking, the thread or the worker that runs it, nor on which other quantities are randomised.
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

# Vehicle fields a campaign may perturb (relative spreads); Jr, l and g are left to the file.
VEHICLE_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "d", "K1", "K2", "K3", "K4", "K5", "K6")
DISTRIBUTIONS = ("uniform", "normal")
STREAM = 0x4D43  # spawn-key word of the campaign draws, apart from the noise streams
MAX_SINUSOIDS = 16
# Slots of the per-run draw vectors: vehicle fields, initial states, then per sinusoid.
_VEHICLE_SLOT = 0
_INITIAL_SLOT = len(VEHICLE_FIELDS)
_SINUSOID_SLOT = _INITIAL_SLOT + N_STATES
N_SLOTS = _SINUSOID_SLOT + 2 * MAX_SINUSOIDS


@dataclass(frozen=True)
class FieldSpread:
    """One quantity's spread: ``uniform`` in ``±size`` or ``normal`` with s.d. ``size``.

    Normal draws are truncated at 3 s.d. so that a relative spread below 33 % can never make a
    mass or an inertia zero or negative.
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

    def sample(self, uniform: float, normal: float) -> float:
        """The deviation for a run, from its uniform in [0, 1) and its standard normal."""
        if self.distribution == "uniform":
            return self.size * (2.0 * uniform - 1.0)
        return self.size * min(max(normal, -3.0), 3.0)


@dataclass(frozen=True)
class Spread:
    """What a Monte Carlo campaign randomises, and by how much.

    ``vehicle``: relative spreads [%] of :data:`VEHICLE_FIELDS`; ``initial``: absolute spreads
    of initial states [rad, rad/s, m, m/s] by name; ``amplitude_pct``: relative spread of every
    disturbance sinusoid's amplitude [%]; ``phase``: spread of their phases [rad].
    """

    vehicle: Mapping[str, FieldSpread] = field(default_factory=dict)
    initial: Mapping[str, FieldSpread] = field(default_factory=dict)
    amplitude_pct: FieldSpread = FieldSpread(0.0)
    phase: FieldSpread = FieldSpread(0.0)

    def __post_init__(self) -> None:
        for name, spread in self.vehicle.items():
            if name not in VEHICLE_FIELDS:
                raise ConfigurationError(
                    f"unknown vehicle field {name!r}; allowed: {', '.join(VEHICLE_FIELDS)}"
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


@functools.lru_cache(maxsize=64)
def _key(seed: int) -> np.ndarray:
    return np.random.SeedSequence(seed).generate_state(2, np.uint64)


def draws(seed: int, run: int) -> tuple[np.ndarray, np.ndarray]:
    """The uniforms and standard normals of run ``run``: two arrays of :data:`N_SLOTS`.

    Philox is counter-based: the key comes from the seed, and run ``k`` starts its counter at
    ``(0, 0, k, STREAM)``, 2**128 blocks away from any other run's, so runs never share draws.
    """
    counter = np.array([0, 0, run, STREAM], dtype=np.uint64)
    rng = np.random.Generator(np.random.Philox(key=_key(seed), counter=counter))
    return rng.random(N_SLOTS), rng.standard_normal(N_SLOTS)


def perturb(
    spread: Spread,
    seed: int,
    run: int,
    params: QuadrotorParams,
    initial_state: np.ndarray,
    disturbance: Disturbance | None,
) -> tuple[QuadrotorParams, np.ndarray, Disturbance | None]:
    """Vehicle, initial state and disturbance of run ``run`` of the campaign ``seed``."""
    uniform, normal = draws(seed, run)
    changes = {}
    for name, s in spread.vehicle.items():
        slot = _VEHICLE_SLOT + VEHICLE_FIELDS.index(name)
        deviation = s.sample(float(uniform[slot]), float(normal[slot]))
        changes[name] = getattr(params, name) * (1.0 + 0.01 * deviation)
    vehicle = dataclasses.replace(params, **changes) if changes else params
    x0 = np.array(initial_state, dtype=float)
    for name, s in spread.initial.items():
        slot = _INITIAL_SLOT + STATE_NAMES.index(name)
        x0[STATE_NAMES.index(name)] += s.sample(uniform[slot], normal[slot])
    if disturbance is None or not disturbance.sinusoids:
        return vehicle, x0, disturbance
    if len(disturbance.sinusoids) > MAX_SINUSOIDS:
        raise ConfigurationError(
            f"a randomised disturbance may have at most {MAX_SINUSOIDS} sinusoids, "
            f"got {len(disturbance.sinusoids)}"
        )
    terms = []
    for i, term in enumerate(disturbance.sinusoids):
        a, p = _SINUSOID_SLOT + 2 * i, _SINUSOID_SLOT + 2 * i + 1
        scale = 1.0 + 0.01 * spread.amplitude_pct.sample(uniform[a], normal[a])
        shift = spread.phase.sample(uniform[p], normal[p])
        terms.append(Sinusoid(term.channel, term.amplitude * scale, term.omega, term.phase + shift))
    return vehicle, x0, Disturbance(bias=disturbance.bias, sinusoids=tuple(terms))
