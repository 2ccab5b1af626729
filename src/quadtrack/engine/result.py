"""Simulation results: named, time-first arrays and a termination status."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadtrack.dynamics import STATE_NAMES
from quadtrack.engine import kernel


class Status(enum.IntEnum):
    """How a run ended."""

    COMPLETED = kernel.COMPLETED
    DIVERGED = kernel.DIVERGED
    LEFT_ENVELOPE = kernel.LEFT_ENVELOPE

    def describe(self, t_end: float, state: np.ndarray, bound: float) -> str:
        """One line saying what happened at ``t_end`` and what to try."""
        if self is Status.COMPLETED:
            return f"completed at t = {t_end:g} s"
        if self is Status.DIVERGED:
            bad = ", ".join(f"{n}={v:.4g}" for n, v in zip(STATE_NAMES, state, strict=True))
            return (
                f"diverged after t = {t_end:g} s (the next step was not finite; last finite "
                f"state: {bad}); try a smaller dt, gentler gains or a feasible reference"
            )
        return (
            f"left the envelope after t = {t_end:g} s: |phi| or |theta| reached "
            f"{np.degrees(bound):g} deg (phi={state[0]:.4g}, theta={state[2]:.4g} rad at the "
            "last state inside); the Euler-angle model is singular at 90 deg"
        )


@dataclass(frozen=True)
class SimResult:
    """Output of :func:`quadtrack.simulate`.

    Arrays are time-first for a single run, ``(n_samples, ...)``, and run-first for a batch,
    ``(n_runs, n_samples, ...)``. Samples are taken every ``record_every`` integration steps.
    In a batch, samples after a run ended early (diverged, left the envelope) are NaN and
    ``status`` says why; a single run's arrays stop at its last good sample.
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
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def is_batch(self) -> bool:
        """Whether this holds several runs."""
        return self.state.ndim == 3

    @property
    def n_runs(self) -> int:
        """Number of runs (1 for a single run)."""
        return int(self.state.shape[0]) if self.is_batch else 1

    def statuses(self) -> list[Status]:
        """Status of every run, as enum members."""
        return [Status(int(code)) for code in np.atleast_1d(self.status)]

    def status_counts(self) -> dict[str, int]:
        """How many runs ended in each status (every member listed, zeros included)."""
        codes = np.atleast_1d(self.status)
        return {member.name.lower(): int(np.sum(codes == member)) for member in Status}

    def message(self, run: int = 0) -> str:
        """What happened to run ``run``, in one line."""
        status = self.statuses()[run]
        t_end = float(np.atleast_1d(self.t_end)[run])
        state = np.atleast_2d(self.final_state)[run]
        return status.describe(t_end, state, self.envelope)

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
            reference=self.reference[valid],
            status=self.status[k],
            t_end=self.t_end[k],
            final_state=self.final_state[k],
            envelope=self.envelope,
            metadata={**self.metadata, "run": k},
        )
