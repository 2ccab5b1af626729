"""Simulation results: named, time-first arrays and a termination status."""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadtrack import codes
from quadtrack.dynamics import STATE_NAMES
from quadtrack.ground import Ground, from_metadata
from quadtrack.params import QuadrotorParams


def _state_text(state: np.ndarray) -> str:
    return ", ".join(f"{n}={v:.4g}" for n, v in zip(STATE_NAMES, state, strict=True))


class Status(enum.IntEnum):
    """How a run ended."""

    COMPLETED = codes.COMPLETED
    DIVERGED = codes.DIVERGED
    LEFT_ENVELOPE = codes.LEFT_ENVELOPE
    UNSTABLE = codes.UNSTABLE
    CRASHED = codes.CRASHED
    CONTROLLER_NAN = codes.CONTROLLER_NAN

    def describe(
        self,
        t_end: float,
        state: np.ndarray,
        bound: float,
        runaway: float,
        ground: Ground | None = None,
    ) -> str:
        """One line saying what happened at ``t_end`` and what to try (``ground``: the run's,
        where it had one)."""
        if self is Status.COMPLETED:
            return f"completed at t = {t_end:g} s"
        if self is Status.CRASHED:
            speed = math.hypot(state[7], state[9], state[11])
            limit = "" if ground is None else f" (safe: {ground.safe_speed:g} m/s)"
            return (
                f"crashed into the ground after t = {t_end:g} s at {speed:.3g} m/s{limit}; "
                f"its last state above the ground: {_state_text(state)}; fly higher or "
                "touch down slower"
            )
        if self is Status.DIVERGED:
            return (
                f"diverged after t = {t_end:g} s (the next step was not finite; last finite "
                f"state: {_state_text(state)}); try a smaller dt, gentler gains or a feasible "
                "reference"
            )
        if self is Status.CONTROLLER_NAN:
            return (
                "the controller returned a non-finite command (NaN or infinity) in the step from "
                f"t = {t_end:g} s (state then: {_state_text(state)}); look in the law for a "
                "division by zero or a root or logarithm of a negative number at that state"
            )
        if self is Status.UNSTABLE:
            return (
                f"unstable: a state exceeded {runaway:g} in magnitude after t = {t_end:g} s "
                f"(last state inside: {_state_text(state)}); the closed loop is unstable with "
                "these gains"
            )
        return (
            f"left the envelope after t = {t_end:g} s: |phi| or |theta| reached "
            f"{np.degrees(bound):g} deg (phi={state[0]:.4g}, theta={state[2]:.4g} rad at the "
            "last state inside); the Euler-angle model is singular at 90 deg"
        )


class Event(enum.IntFlag):
    """What a command ran into; recorded with its first time and state, the run goes on."""

    THRUST_SINGULAR = codes.THRUST_SINGULAR
    TILT_DOMAIN = codes.TILT_DOMAIN
    ROTOR_LIMIT = codes.ROTOR_LIMIT
    EULER_SINGULAR = codes.EULER_SINGULAR

    @property
    def index(self) -> int:
        """Column of this event in ``SimResult.event_time`` and ``event_state``."""
        return int(self.value).bit_length() - 1

    @property
    def label(self) -> str:
        """Lower-case name, as in summaries (``"rotor_limit"``)."""
        return str(self.name).lower()

    @property
    def meaning(self) -> str:
        """What the event means, in words."""
        return _EVENT_MEANING[self]


EVENTS: tuple[Event, ...] = (
    Event.THRUST_SINGULAR, Event.TILT_DOMAIN, Event.ROTOR_LIMIT, Event.EULER_SINGULAR,
)  # fmt: skip
_EVENT_MEANING = {
    Event.THRUST_SINGULAR: (
        f"cos(phi) cos(theta) < {codes.THRUST_COS_FLOOR:g} in the measured state: U1's "
        "divisor is near zero (the controllers floor it)"
    ),
    Event.TILT_DOMAIN: (
        "the position loop asked for u_x^2 + u_y^2 > 1, outside the domain of the tilt "
        "inversion's asin (the controllers clip it)"
    ),
    Event.ROTOR_LIMIT: (
        "a command needed a squared rotor speed outside the rotors' range (negative, or beyond "
        "omega_min/omega_max)"
    ),
    Event.EULER_SINGULAR: (
        f"the rigid body pitched to within {math.degrees(math.acos(codes.EULER_COS_FLOOR)):.6g}"
        " deg of the ZYX Euler angles' singularity at theta = ±90 deg: its measured Euler-angle "
        f"rates divide by cos(theta), floored at {codes.EULER_COS_FLOOR:g}"
    ),
}


@dataclass(frozen=True)
class SimResult:
    """Output of :func:`quadtrack.simulate`.

    Arrays are time-first for a single run, ``(n_samples, ...)``, and run-first for a batch,
    ``(n_runs, n_samples, ...)``. Samples are taken every ``record_every`` integration steps.
    In a batch, samples after a run ended early (diverged, left the envelope, unstable,
    crashed) are NaN and ``status`` says why; a single run's arrays stop at its last good
    sample.
    ``state`` is always the 12 states of eq. (5), as a controller sees them without noise: on
    the rigid-body plant, measured from its quaternion and body rates (``plant_state``).
    ``events`` holds the :class:`Event` bits each run met, ``event_time`` and ``event_state``
    the time and true state of the first occurrence of each (NaN if never), in :data:`EVENTS`
    order.
    """

    t: np.ndarray  # sample times [s], shape (n_samples,)
    state: np.ndarray  # states, (..., n_samples, 12), eq. (5) order
    inputs: np.ndarray  # inputs realised by the rotors, (..., n_samples, 4); 6 for paper-literal
    rotor_speeds: np.ndarray  # (..., n_samples, 4) [rad/s]
    memory: np.ndarray  # controller memory, (..., n_samples, 12)
    reference: np.ndarray  # (n_samples, 6, 3): channel x (value, rate, acceleration)
    status: np.ndarray  # termination code per run (Status values), shape () or (n_runs,)
    t_end: np.ndarray  # time of the last good state [s], shape () or (n_runs,)
    final_state: np.ndarray  # last good state, (12,) or (n_runs, 12)
    envelope: float  # |phi|, |theta| bound [rad]
    events: np.ndarray  # Event bits met, shape () or (n_runs,)
    event_time: np.ndarray  # first time of each event [s], (4,) or (n_runs, 4); NaN if never
    event_state: np.ndarray  # true state then, (4, 12) or (n_runs, 4, 12)
    runaway: float = 1e4  # |state| bound of the unstable status [SI units]
    # The rigid-body plant's own state (quadtrack.plants.RIGID_BODY_STATE_NAMES), shaped like
    # `state` with 18 columns; None on the Euler plant, whose state is `state`.
    plant_state: np.ndarray | None = None
    # The wind at the recorded times, earth frame [m/s], shaped like `state` with 3 columns;
    # None in still air.
    wind: np.ndarray | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def is_batch(self) -> bool:
        """Whether this holds several runs."""
        return self.state.ndim == 3

    @property
    def n_runs(self) -> int:
        """Number of runs (1 for a single run)."""
        return int(self.state.shape[0]) if self.is_batch else 1

    def vehicle(self) -> QuadrotorParams | None:
        """The vehicle the run flew, where its metadata records it (``metadata["params"]``,
        written by :func:`quadtrack.simulate`); None for a result saved without it."""
        recorded = self.metadata.get("params")
        if not isinstance(recorded, Mapping):
            return None
        try:
            return QuadrotorParams(**recorded)
        except (TypeError, ValueError):
            return None

    def statuses(self) -> list[Status]:
        """Status of every run, as enum members."""
        return [Status(int(code)) for code in np.atleast_1d(self.status)]

    def status_counts(self) -> dict[str, int]:
        """How many runs ended in each status (every member listed, zeros included)."""
        codes = np.atleast_1d(self.status)
        return {member.name.lower(): int(np.sum(codes == member)) for member in Status}

    def event_counts(self) -> dict[str, int]:
        """How many runs met each event (every event listed, zeros included)."""
        bits = np.atleast_1d(self.events)
        return {e.label: int(np.sum((bits & e.value) != 0)) for e in EVENTS}

    def run_events(self, run: int = 0) -> list[tuple[Event, float]]:
        """The events run ``run`` met, with the time of the first occurrence of each [s]."""
        bits = int(np.atleast_1d(self.events)[run])
        times = np.atleast_2d(self.event_time)[run]
        return [(e, float(times[e.index])) for e in EVENTS if bits & e.value]

    def message(self, run: int = 0) -> str:
        """What happened to run ``run``, in one line (its events appended)."""
        status = self.statuses()[run]
        t_end = float(np.atleast_1d(self.t_end)[run])
        state = np.atleast_2d(self.final_state)[run]
        ground = from_metadata(self.metadata.get("ground"))
        text = status.describe(t_end, state, self.envelope, self.runaway, ground)
        met = self.run_events(run)
        if met:
            text += "; events: " + ", ".join(f"{e.label} from t = {t:g} s" for e, t in met)
        return text

    def run(self, k: int) -> SimResult:
        """Run ``k`` of a batch as a single-run result (truncated at its last good sample)."""
        if not self.is_batch:
            if k != 0:
                raise IndexError(f"a single-run result has only run 0, asked for {k}")
            return self
        valid = self.t <= self.t_end[k] + 1e-12
        return SimResult(
            t=self.t[valid],
            state=self.state[k, valid],
            inputs=self.inputs[k, valid],
            rotor_speeds=self.rotor_speeds[k, valid],
            memory=self.memory[k, valid],
            plant_state=None if self.plant_state is None else self.plant_state[k, valid],
            wind=None if self.wind is None else self.wind[k, valid],
            reference=self.reference[valid],
            status=self.status[k],
            t_end=self.t_end[k],
            final_state=self.final_state[k],
            envelope=self.envelope,
            events=self.events[k],
            event_time=self.event_time[k],
            event_state=self.event_state[k],
            runaway=self.runaway,
            metadata={**self.metadata, "run": k},
        )
