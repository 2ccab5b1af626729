"""Attitude-and-altitude PD with gravity compensation: the engine's reference controller.

A deliberately simple law used by the benchmarks and the demo. Per angle channel
``q in (phi, theta, psi)``::

    torque_q = I_q (kp_att (q_d - q) + kd_att (dq_d - dq))     (U2 = torque/l, U4 = torque)

and altitude::

    U1 = m (g + kp_z (z_d - z) + kd_z (dz_d - dz)) / (cos phi cos theta)

with the tilt divisor floored at ``min_tilt_cos``. x and y are not controlled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from quadtrack._validate import positive
from quadtrack.controllers.base import ATTITUDE_ALTITUDE, BoundController
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class PDGains:
    """Gains of :class:`PD` (natural-frequency form: ``kp = wn^2``, ``kd = 2 zeta wn``)."""

    kp_att: float = 36.0  # attitude stiffness [1/s^2]
    kd_att: float = 12.0  # attitude damping [1/s]
    kp_z: float = 4.0  # altitude stiffness [1/s^2]
    kd_z: float = 4.0  # altitude damping [1/s]
    min_tilt_cos: float = 0.2  # floor of cos(phi) cos(theta) in the thrust division [-]

    def __post_init__(self) -> None:
        for name in ("kp_att", "kd_att", "kp_z", "kd_z", "min_tilt_cos"):
            object.__setattr__(self, name, positive("PDGains", name, getattr(self, name)))


@dataclass(frozen=True)
class PD:
    """Attitude-and-altitude PD controller (see module docstring)."""

    gains: PDGains = PDGains()
    name: str = "pd"
    controls: ClassVar[frozenset[str]] = ATTITUDE_ALTITUDE  # no x/y loop

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack gains with the vehicle's mass and inertias."""
        k = self.gains
        packed = np.array(
            [
                k.kp_att,
                k.kd_att,
                k.kp_z,
                k.kd_z,
                k.min_tilt_cos,
                params.m,
                params.g,
                params.Ix / params.l,
                params.Iy / params.l,
                params.Iz,
            ]
        )
        from quadtrack.kernels.laws.pd import pd_law

        return BoundController(self.name, pd_law, packed)
