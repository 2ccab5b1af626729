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

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from quadtrack import dynamics
from quadtrack._validate import positive
from quadtrack.controllers._common import attitude_reference, roll_pitch_inputs
from quadtrack.controllers.base import ZERO_MEMORY, BoundController
from quadtrack.errors import ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.trig import sincos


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
        for f in fields(self):
            object.__setattr__(
                self, f.name, positive("BacksteppingGains", f.name, getattr(self, f.name))
            )
        if self.max_tilt_deg >= 90.0:
            raise ParameterError(
                f"BacksteppingGains.max_tilt_deg must be < 90, got {self.max_tilt_deg}"
            )
        for name in ("min_tilt_cos", "min_thrust"):
            if getattr(self, name) >= 1.0:
                raise ParameterError(
                    f"BacksteppingGains.{name} must be < 1, got {getattr(self, name)}"
                )


G_A = 0  # 12 alphas
G_POSITION, G_LITERAL, G_SIN_TILT, G_MIN_COS, G_MIN_U1 = range(12, 17)
G_MODEL = 17


@njit(forceinline=True, error_model="numpy", cache=True)
def _step(e, rate_error, dd_ref, a_first, a_second):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The model-free part of the backstepping acceleration: z1 + q̈_d − α1(z2 + α1 z1) − α2 z2."""
    z2 = rate_error - a_first * e
    return e + dd_ref - a_first * (z2 + a_first * e) - a_second * z2


@njit(error_model="numpy", cache=True, forceinline=True)
def backstepping_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Classical backstepping (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    c = G_MODEL
    m = 1.0 / g[c + dynamics.C_INV_M]
    grav = g[c + dynamics.C_G]
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    _, c_phi = sincos(x[0])
    _, c_theta = sincos(x[2])
    tilt = max(c_phi * c_theta, g[G_MIN_COS])
    acc_z = (
        grav
        + g[c + dynamics.C_F4] * x[7]
        + _step(ref[9] - x[6], x[7] - ref[10], ref[11], g[6], g[7])
    )
    u1 = max(m * acc_z / tilt, g[G_MIN_U1] * m * grav)  # rotors cannot pull
    m_over_u1 = m / u1
    u_x = m_over_u1 * (
        g[c + dynamics.C_F5] * x[9] + _step(ref[12] - x[8], x[9] - ref[13], ref[14], g[8], g[9])
    )
    u_y = m_over_u1 * (
        g[c + dynamics.C_F6] * x[11]
        + _step(ref[15] - x[10], x[11] - ref[16], ref[17], g[10], g[11])
    )
    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, g[G_SIN_TILT], g[G_MIN_COS]
    )
    a1, a3, a5 = g[c + dynamics.C_A1], g[c + dynamics.C_A3], g[c + dynamics.C_A5]
    v_phi = (
        -a1 * x[3] * x[5]
        + g[c + dynamics.C_F1] * x[1]
        + _step(phi_d - x[0], x[1] - dphi_d, ddphi_d, g[0], g[1])
    )
    v_theta = (
        -a3 * x[1] * x[5]
        + g[c + dynamics.C_F2] * x[3]
        + _step(theta_d - x[2], x[3] - dtheta_d, ddtheta_d, g[2], g[3])
    )
    v_psi = (
        -a5 * x[1] * x[3]
        + g[c + dynamics.C_F3] * x[5]
        + _step(ref[6] - x[4], x[5] - ref[7], ref[8], g[4], g[5])
    )
    u4 = v_psi * (
        1.0 / g[c + dynamics.C_BZ]
    )  # loop-invariant reciprocal: hoisted, one division per run
    u2, u3 = roll_pitch_inputs(v_phi, v_theta, u1, u4, x[1], x[3], g, c)
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    return (u1, u2, u3, u4, out_x, out_y), ZERO_MEMORY


@dataclass(frozen=True)
class Backstepping:
    """Classical backstepping (module docstring)."""

    gains: BacksteppingGains = BacksteppingGains()
    position_control: bool = True
    name: str = "backstepping"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k = self.gains
        vector = np.zeros(G_MODEL + dynamics.N_COEFFICIENTS)
        vector[:12] = [getattr(k, f"a{i}") for i in range(1, 13)]
        vector[G_POSITION] = 1.0 if self.position_control else 0.0
        vector[G_LITERAL] = 1.0 if variant == "paper-literal" else 0.0
        vector[G_SIN_TILT] = math.sin(math.radians(k.max_tilt_deg))
        vector[G_MIN_COS] = k.min_tilt_cos
        vector[G_MIN_U1] = k.min_thrust
        vector[G_MODEL:] = dynamics.coefficients(params, variant)
        return BoundController(self.name, backstepping_law, vector)
