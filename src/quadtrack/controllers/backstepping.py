"""Classical integrator backstepping (Bouabdallah & Siegwart, ICRA 2005, the paper's ref. 20).

Per channel, with ``z1 = q_d − q`` and ``z2 = q̇ − q̇_d − α1 z1``, the Lyapunov function
``V = (z1² + z2²)/2`` and the choice ``ż2 = z1 − α2 z2`` give ``V̇ = −α1 z1² − α2 z2²``. Since
``ż1 = −(z2 + α1 z1)``, the roll law is (their eq. for U2, with this model's terms)

    U2 = (1/b1) (z1 − a1 θ̇ ψ̇ + (Jr/Ix) θ̇ Ω_r + (K1 l/Ix) φ̇ + φ̈_d − α1 (z2 + α1 z1) − α2 z2),

and likewise for pitch, yaw and altitude (``U1 = m (...)/(cos φ cos θ)``). Bouabdallah and
Siegwart control attitude and altitude; for the paper's position-tracking scenario the same
step closes x and y through the virtual inputs ``u_x, u_y`` and the tilt inversion shared with
SMC-BS. There is no switching term: this is the law SMC-BS is compared with in Scenario II.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadtrack import layout
from quadtrack.controllers.base import BoundController, check_gains, pack_cascade
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class BacksteppingGains:
    """Pairs ``(α_2i−1, α_2i)`` per channel [1/s]; error poles are the roots of
    ``λ² + (α1 + α2) λ + (1 + α1 α2)``."""

    a1: float = 12.0  # roll, first step
    a2: float = 12.0  # roll, second step
    a3: float = 12.0  # pitch
    a4: float = 12.0
    a5: float = 5.0  # yaw
    a6: float = 2.0
    a7: float = 2.5  # z
    a8: float = 5.0
    a9: float = 1.7  # x
    a10: float = 3.7
    a11: float = 1.7  # y
    a12: float = 3.7
    max_tilt_deg: float = 60.0  # limit of the tilt commanded by the position loop [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ and cos φ_d in divisions [-]
    min_thrust: float = 0.05  # floor of the thrust command U1, as a fraction of m g [-]

    def __post_init__(self) -> None:
        check_gains(self)


@dataclass(frozen=True)
class Backstepping:
    """Classical backstepping (module docstring)."""

    gains: BacksteppingGains = BacksteppingGains()
    position_control: bool = True
    feedforward: bool = True  # desired roll/pitch rates from the reference (SMCBS.feedforward)
    name: str = "backstepping"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k, at = self.gains, layout.BACKSTEPPING
        vector = np.zeros(at["size"])
        vector[at["a"] : at["a"] + 12] = [getattr(k, f"a{i}") for i in range(1, 13)]
        pack_cascade(vector, at, self, params, variant)
        from quadtrack.kernels.laws.backstepping import backstepping_law

        return BoundController(self.name, backstepping_law, vector)
