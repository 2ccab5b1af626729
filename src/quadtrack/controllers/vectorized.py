"""Plain-Python controllers called once per sample for every run of a batch at once.

A compiled law (:mod:`quadtrack.controllers.base`) runs inside the engine's loop, one vehicle
at a time. A controller that is not a numba function (an MPC, an estimator, a policy network)
runs in Python instead, at its own sample rate, and sees the whole batch in one call: the
engine integrates every run between samples in compiled code
(:class:`quadtrack.Stepper`), so the Python cost is one call per sample, not per run or step.
:func:`quadtrack.simulate` takes such an object where it takes a controller
(``docs/controllers.md``).

The contract (:class:`VectorizedController`):

- ``name: str``: the name results, tables and figures use;
- ``sample_rate: float``: calls per second [Hz]; the command is held in between;
- ``start(params, n_runs)``: called once before a run, with the design (nominal) vehicle;
- ``__call__(t, x, ref)``: ``t`` [s]; ``x`` the measured states, ``(n_runs, 12)`` in eq. (5)
  order ``(phi, dphi, theta, dtheta, psi, dpsi, z, dz, x, dx, y, dy)`` [rad, rad/s, m, m/s];
  ``ref`` the reference at ``t``, ``(18,)``: for phi, theta, psi, z, x, y each
  ``(value, rate, acceleration)``, the layout a compiled law receives as ``ref``; returns the
  commands ``(n_runs, 4)``: ``U1 .. U4`` [N, N, N, N m].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from quadtrack.controllers.pd import PDGains
from quadtrack.params import QuadrotorParams


@runtime_checkable
class VectorizedController(Protocol):
    """A plain-Python controller for a whole batch (module docstring)."""

    name: str
    sample_rate: float  # [Hz]

    def start(self, params: QuadrotorParams, n_runs: int) -> None:
        """Prepare for a run of ``n_runs`` vehicles designed as ``params``."""
        ...

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Commands ``(n_runs, 4)`` for the measured states ``x`` ``(n_runs, 12)`` at ``t``."""
        ...


def is_vectorized(controller: object) -> bool:
    """Whether ``controller`` offers the vectorised contract (and is not a compiled-law
    controller, which has ``bind``)."""
    return (
        not hasattr(controller, "bind")
        and hasattr(controller, "sample_rate")
        and hasattr(controller, "start")
        and callable(controller)
    )


@dataclass
class NumpyPD:
    """:class:`quadtrack.controllers.PD` written in NumPy for a whole batch: the example of the
    contract, and the reference it is checked and timed against (the same formulas, with
    ``np.cos`` in place of the compiled law's own cosine)."""

    gains: PDGains = field(default_factory=PDGains)
    sample_rate: float = 100.0  # [Hz]
    name: str = "numpy-pd"

    def start(self, params: QuadrotorParams, n_runs: int) -> None:
        """Keep the design vehicle's mass and inertias."""
        self._m, self._g = params.m, params.g
        self._inertia = np.array([params.Ix / params.l, params.Iy / params.l, params.Iz])

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """``U2 .. U4 = I_q (kp (q_d - q) + kd (dq_d - dq))`` per angle, and
        ``U1 = m (g + kp_z (z_d - z) + kd_z (dz_d - dz)) / max(cos phi cos theta, floor)``."""
        k = self.gains
        angles, rates = x[:, 0:6:2], x[:, 1:6:2]  # (phi, theta, psi) and their rates: views
        u = np.empty((x.shape[0], 4))
        u[:, 1:] = self._inertia * (k.kp_att * (ref[0:9:3] - angles)
                                    + k.kd_att * (ref[1:9:3] - rates))  # fmt: skip
        tilt = np.maximum(np.cos(x[:, 0]) * np.cos(x[:, 2]), k.min_tilt_cos)
        vertical = self._g + k.kp_z * (ref[9] - x[:, 6]) + k.kd_z * (ref[10] - x[:, 7])
        u[:, 0] = np.maximum(self._m * vertical / tilt, 0.0)
        return u
