"""What acts on a stepper's vehicles besides their rotors: wind and disturbances, per vehicle.

``simulate``'s runs share one clock, so its loop evaluates the wind and the disturbances of a
block at one time; a :class:`~quadtrack.engine.stepper.Stepper`'s vehicles are reset apart,
each on its own clock. :class:`StepperForces` lays the same tables out over the vehicles, for
the stepper's passes to read at each vehicle's own stage times
(:func:`~quadtrack.engine.steps.lane_air_rows`,
:func:`~quadtrack.engine.steps.lane_disturbance_rows`):

- the wind's per-vehicle rows (:func:`quadtrack.wind.lane_rows`) and each vehicle's Dryden
  turbulence, drawn at every reset for ``horizon`` seconds and a step: vehicle ``g``'s
  ``e``-th start from the stream ``(seed, first_run + g + e n_vehicles)`` unless the reset
  names the streams, so that a first start is run ``first_run + g`` of ``simulate``;
- the disturbance's coefficients per vehicle (:func:`quadtrack.disturbances.lane_table`) and
  its sines at every stage of every step of the horizon, computed as ``simulate`` computes its
  own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from quadtrack import codes
from quadtrack.disturbances import Disturbance, lane_table
from quadtrack.engine.tableau import scheme
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.wind import Wind, any_wind, lane_rows, turbulence_period, turbulence_table


class StepperForces:
    """The wind and disturbance tables of ``n_vehicles`` vehicles padded to ``n_pad`` lanes.

    Parameters
    ----------
    winds, disturbances : sequence
        One checked :class:`~quadtrack.wind.Wind` and one
        :class:`~quadtrack.disturbances.Disturbance` per vehicle.
    n_pad : int
        Lanes of the stepper's blocks (padded lanes repeat the last vehicle's).
    integrator : str
        The stepper's scheme, whose stage nodes time the stages.
    dt : float
        Integration step [s].
    horizon : float or None
        How long a vehicle flies after a reset [s]; needed where there is turbulence or a
        sinusoidal disturbance, which are tabulated that far and a step more.
    seed, first_run : int
        Where the turbulence streams start (module docstring).
    """

    def __init__(
        self,
        winds: Sequence[Wind],
        disturbances: Sequence[Disturbance],
        n_pad: int,
        *,
        integrator: str,
        dt: float,
        horizon: float | None,
        seed: int,
        first_run: int,
    ) -> None:
        self.winds, self.n_vehicles, self.dt = list(winds), len(winds), dt
        self.horizon, self.seed, self.first_run = horizon, seed, first_run
        distinct = {id(w): w for w in winds}.values()  # a batch often repeats one Wind
        turbulence = [w.dryden for w in distinct if w.dryden is not None and any(w.dryden.sigma)]
        self.turbulent = bool(turbulence)
        period = turbulence_period(turbulence) if turbulence else 1.0  # [s]
        terms, dist_lanes = lane_table(disturbances)
        self.windy = any_wind(winds)
        self.disturbed = any(
            d.sinusoids or d.bias for d in {id(d): d for d in disturbances}.values()
        )
        self.max_steps: int | None = None  # how far a vehicle may fly after a reset, if bounded
        if self.turbulent or terms.shape[0]:
            if horizon is None:
                raise ConfigurationError(
                    "Stepper: the wind's turbulence and a disturbance's sines are tabulated "
                    "ahead: give horizon= [s], how long a vehicle flies after a reset"
                )
            # The horizon's steps and one more (the step after an episode's last, say).
            self.max_steps = math.floor(horizon / dt + 1e-9) + 1
        # Each lane's disturbance coefficients, for the stepper's work rows (none undisturbed).
        lanes = dist_lanes if self.disturbed else dist_lanes[:0]
        pad = n_pad - self.n_vehicles
        self.lanes = np.concatenate([lanes, np.repeat(lanes[:, -1:], pad, 1)], 1)
        self._episodes = np.zeros(self.n_vehicles, dtype=np.int64)
        self.tables = self._lay_out(n_pad, period, terms, integrator)

    def _lay_out(self, n_pad: int, period: float, terms: np.ndarray, integrator: str) -> Any:
        """``(wind, gusts, turbulence, inv_step, nodes, trig, terms)``, what the stepper's
        compiled passes read (:func:`quadtrack.engine.stepper_loop._step`)."""
        wind, gusts = lane_rows(self.winds)
        wind = np.concatenate([wind, np.repeat(wind[:, -1:], n_pad - self.n_vehicles, 1)], 1)
        tableau = scheme(integrator)
        nodes = np.full(codes.MAX_STAGES, tableau.c[-1])
        nodes[: tableau.stages] = tableau.c
        # Drawn past the last step's end: the same samples as simulate's, and more of them.
        samples = 0
        if self.turbulent:
            samples = math.ceil(self.max_steps * self.dt / period) + 2  # type: ignore[operator]
        self._turbulence = np.zeros((samples, 3, n_pad))
        trig = np.zeros((0, codes.MAX_STAGES, 0, 2))
        if terms.shape[0]:  # the stage times of every step of the horizon, as simulate's
            times = (np.arange(self.max_steps)[:, None] + nodes[None, :]) * self.dt  # type: ignore[arg-type]
            angle = times[:, :, None] * terms[None, None, :, 2]
            trig = np.ascontiguousarray(np.stack([np.sin(angle), np.cos(angle)], axis=-1))
        return (
            np.ascontiguousarray(wind), gusts, self._turbulence, 1.0 / period, nodes, trig,
            np.ascontiguousarray(terms),
        )  # fmt: skip

    def check_step(self, steps: np.ndarray, status: np.ndarray, substeps: int) -> None:
        """Refuse a step that would carry a running vehicle past what is tabulated for it
        (``steps`` and ``status`` per vehicle)."""
        if self.max_steps is None:
            return
        running = np.flatnonzero(status == codes.RUNNING)
        if running.size == 0:
            return
        latest = running[np.argmax(steps[running])]
        if steps[latest] + substeps > self.max_steps:
            raise ParameterError(
                f"Stepper.step: vehicle {latest} would fly past horizon={self.horizon:g} s "
                f"after its reset (it is at {steps[latest] * self.dt:g} s); reset it, or "
                "build the stepper with a longer horizon"
            )

    def start(self, index: np.ndarray, runs: object) -> None:
        """Vehicles ``index`` start again: their turbulence for the next ``horizon`` seconds,
        from the streams ``runs`` (one per vehicle) or each start's own."""
        if runs is not None or self.turbulent:  # checked where nothing is drawn, too
            streams = self._streams(index, runs)
            if self.turbulent:
                winds = [self.winds[k] for k in index]
                duration = self.max_steps * self.dt  # type: ignore[operator]
                table, _ = turbulence_table(winds, duration, self.seed, runs=streams)
                if table.shape[1]:
                    self._turbulence[:, :, index] = table.transpose(1, 2, 0)
        self._episodes[index] += 1

    def _streams(self, index: np.ndarray, runs: object) -> list[int]:
        """The turbulence stream of each vehicle ``index`` starts: ``runs``, or the default."""
        if runs is None:
            default = self.first_run + index + self.n_vehicles * self._episodes[index]
            return [int(r) for r in default]
        chosen = np.asarray(runs)
        if (
            chosen.shape != index.shape
            or chosen.dtype.kind not in "iu"
            or (chosen.size and chosen.min() < 0)
        ):
            raise ConfigurationError(
                f"Stepper.reset: runs must be {index.size} integers >= 0 (one per vehicle "
                f"reset), got {chosen.dtype} of shape {chosen.shape}"
            )
        return [int(r) for r in chosen]
