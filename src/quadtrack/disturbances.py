"""External disturbances and measurement noise.

* :class:`Disturbance`: additive accelerations on the six second-order channels, each a bias
  plus sinusoids (the paper's ``sin(2t)`` on the z acceleration is one term). Deterministic; it
  compiles to a table the engine evaluates at every integrator stage.
* :class:`MeasurementNoise`: white Gaussian noise added to the measured state the controller
  sees, drawn at a sample rate and held between samples. Draws come from a
  ``numpy.random.Generator`` made from ``(seed, run index)`` only, so run *k* of a batch sees
  the same noise whatever the batch size.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from quadtrack._validate import finite, non_negative, positive, whole_multiple
from quadtrack.dynamics import N_STATES, STATE_NAMES
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.references import CHANNELS
from quadtrack.streams import standard_normals


@dataclass(frozen=True)
class Sinusoid:
    """``amplitude * sin(omega t + phase)`` on one channel's acceleration."""

    channel: str  # one of CHANNELS
    amplitude: float  # [rad/s^2] or [m/s^2]
    omega: float  # angular frequency [rad/s]
    phase: float = 0.0  # [rad]

    def __post_init__(self) -> None:
        if self.channel not in CHANNELS:
            raise ConfigurationError(
                f"unknown disturbance channel {self.channel!r}; allowed: {', '.join(CHANNELS)}"
            )
        for name in ("amplitude", "omega", "phase"):
            object.__setattr__(self, name, finite("Sinusoid", name, getattr(self, name)))


@dataclass(frozen=True)
class Disturbance:
    """Additive accelerations: per-channel constant ``bias`` plus a sum of ``sinusoids``."""

    bias: Mapping[str, float] = field(default_factory=dict)
    sinusoids: Sequence[Sinusoid] = ()

    def __post_init__(self) -> None:
        for name, value in self.bias.items():
            if name not in CHANNELS:
                raise ConfigurationError(
                    f"unknown disturbance channel {name!r}; allowed: {', '.join(CHANNELS)}"
                )
            finite("Disturbance.bias", name, value)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Compile to ``(bias (6,), terms (n, 4))``; a term is channel, amplitude, omega, phase."""
        bias = np.array([float(self.bias.get(ch, 0.0)) for ch in CHANNELS])
        terms = np.array(
            [[CHANNELS.index(s.channel), s.amplitude, s.omega, s.phase] for s in self.sinusoids],
            dtype=float,
        ).reshape(-1, 4)
        return bias, terms

    def evaluate(self, t: object) -> np.ndarray:
        """Accelerations at times ``t``: shape (n, 6), channels in :data:`CHANNELS` order."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        bias, terms = self.table()
        result = np.tile(bias, (times.size, 1))
        for channel, amplitude, omega, phase in terms:
            result[:, int(channel)] += amplitude * np.sin(omega * times + phase)
        return result


def lane_table(runs: Sequence[Disturbance]) -> tuple[np.ndarray, np.ndarray]:
    """Compile one disturbance per run into the engine's per-lane form.

    All runs must have sinusoids on the same channels at the same frequencies, in the same
    order; amplitudes, phases and biases may differ (a Monte Carlo draw). Run ``k``'s term
    ``A sin(w t + phi_k)`` is stored as ``P = A cos(phi_k)``, ``Q = A sin(phi_k)`` on
    ``sin(w t)`` and ``cos(w t)``: a run's coefficients depend on its own draw only, never on
    the other runs of its batch, so it gives the same bits in any batch.

    Returns
    -------
    terms : ndarray, shape (n_terms, 4)
        Channel index, amplitude of run 0, omega [rad/s], and 0 (the phase of the basis).
    lanes : ndarray, shape (6 + 2 n_terms, n_runs)
        Bias rows in :data:`CHANNELS` order, then ``P_i``, ``Q_i`` per term.
    """
    _, terms = runs[0].table()
    lanes = np.zeros((6 + 2 * terms.shape[0], len(runs)))
    shared = all(run is runs[0] for run in runs)  # one disturbance for all: one column
    for k, run in enumerate(runs[:1] if shared else runs):
        bias, own = run.table()
        if own.shape != terms.shape or not np.array_equal(own[:, [0, 2]], terms[:, [0, 2]]):
            raise ConfigurationError(
                f"disturbance[{k}] must have sinusoids on the same channels and frequencies as "
                "disturbance[0]; only amplitudes, phases and biases may differ between runs"
            )
        lanes[:6, k] = bias
        lanes[6::2, k] = own[:, 1] * np.cos(own[:, 3])
        lanes[7::2, k] = own[:, 1] * np.sin(own[:, 3])
    if shared:
        lanes[:, 1:] = lanes[:, :1]
    terms[:, 3] = 0.0
    return terms, lanes


@dataclass(frozen=True)
class MeasurementNoise:
    """Zero-mean white Gaussian noise on measured states, sampled every ``sample_period``.

    ``variance`` maps a state name (``"phi"``, ``"dz"``, ...) to a variance per sample
    [rad^2, m^2, ...]. The noise's power spectral density is ``variance * sample_period``: the
    same variance at a higher sample rate is weaker noise in every frequency band.
    """

    variance: Mapping[str, float]
    sample_period: float  # time between independent samples [s]

    def __post_init__(self) -> None:
        for name, value in self.variance.items():
            if name not in STATE_NAMES:
                raise ConfigurationError(
                    f"unknown noisy state {name!r}; allowed: {', '.join(STATE_NAMES)}"
                )
            non_negative("MeasurementNoise.variance", name, value)
        object.__setattr__(
            self, "sample_period", positive("MeasurementNoise", "sample_period", self.sample_period)
        )

    def samples(self, n_steps: int, dt: float, seed: int, run: int = 0) -> np.ndarray:
        """Noise added to the measured state at each integration step.

        Parameters
        ----------
        n_steps : int
            Steps of the simulation.
        dt : float
            Integration step [s]; ``sample_period`` must be a whole multiple of it.
        seed : int
            Campaign seed.
        run : int
            Run index; the stream depends on ``(seed, run)`` only.

        Returns
        -------
        ndarray, shape (n_steps, 12)
        """
        samples: np.ndarray = self.batch(n_steps, dt, seed, [run])[0]
        return samples

    def batch(self, n_steps: int, dt: float, seed: int, runs: Sequence[int]) -> np.ndarray:
        """:meth:`samples` of each run in ``runs``, stacked: ``(len(runs), n_steps, 12)``.

        Run ``k``'s draws are ``np.random.default_rng(np.random.SeedSequence(seed,
        spawn_key=(k,))).standard_normal((n_samples, 12))``, one sample per ``sample_period``,
        scaled by each state's standard deviation; a batch draws them at once
        (:func:`quadtrack.streams.standard_normals`).
        """
        hold = whole_multiple(self.sample_period, dt)
        if hold is None:
            raise ParameterError(
                f"MeasurementNoise.sample_period must be a whole multiple of dt={dt}, got "
                f"{self.sample_period}"
            )
        std = np.zeros(N_STATES)
        for name, value in self.variance.items():
            std[STATE_NAMES.index(name)] = math.sqrt(value)
        n_samples = -(-n_steps // hold)
        draws = standard_normals(seed, runs, None, (n_samples, N_STATES))
        draws *= std
        if hold == 1:
            return draws[:, :n_steps]
        return np.repeat(draws, hold, axis=1)[:, :n_steps]
