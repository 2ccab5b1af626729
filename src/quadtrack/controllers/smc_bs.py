"""Sliding-mode control with backstepping (SMC-BS), the paper's §3.1, eqs. (7)-(12).

Per channel ``q`` (roll, pitch, yaw, z, x, y) with tracking error ``z_q = q_d − q`` and sliding
variable ``s_q = q̇ − q̇_d − α_q z_q`` (eq. 7), the law makes

    ṡ_q = −k_sat,q · sat(s_q / Φ) − k_lin,q · s_q

so that ``V = s²/2`` has ``V̇ = s ṡ ≤ 0`` (the paper's §3.1.4). The derivation is in
``docs/derivations/smc-bs.md``; the differences from the printed laws are in
``docs/paper-errata.md`` (E10-E14). The default ``law="derived"`` is the derivation; ``law="paper"``
is eqs. (8)-(12) as printed, with only eq. (12)'s switching sign corrected (as printed the x/y
loops are unstable unless ``k10 > α5 + k9``).

The cascade: U1 from the altitude channel (eq. 11); with position control, the virtual inputs
``u_x, u_y`` (eq. 12) become desired roll and pitch through
``φ_d = asin(u_x sψ − u_y cψ)``, ``θ_d = asin((u_x cψ + u_y sψ)/cos φ_d)`` (their rates taken as
zero: the attitude loop is much faster), and U2-U4 come from the attitude channels (eqs. 8-10).
In the paper-literal model ``u_x, u_y`` are sent directly and the attitude tracks its own
reference. Divisions are guarded: ``cos φ cos θ`` ≥ ``min_tilt_cos`` and ``cos φ_d`` ≥
``min_tilt_cos``; the thrust command is floored at ``min_thrust`` × m g (rotors cannot pull, and
``m/U1`` then stays bounded and consistent with the thrust actually commanded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from quadtrack import dynamics
from quadtrack._validate import positive
from quadtrack.controllers._common import attitude_reference, roll_pitch_inputs, switch
from quadtrack.controllers.base import ZERO_MEMORY, BoundController
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.trig import sincos

LAWS = ("derived", "paper")
SWITCHING = ("sat", "sign")


@dataclass(frozen=True)
class SMCBSGains:
    """Gains of :class:`SMCBS`. ``k_*`` follow the paper's numbering (k1, k2 roll; … k11, k12 y).

    Each channel's boundary-layer dynamics are ``ż = −α z − s``, ``ṡ = −(k_sat/Φ + k_lin) s``:
    two real poles ``α`` and ``k_sat/Φ + k_lin`` [1/s]. The defaults were tuned on Scenario I
    (see ``docs/derivations/smc-bs.md``, "Default gains").
    """

    alpha_phi: float = 10.0  # α1 [1/s]
    alpha_theta: float = 10.0  # α2 [1/s]
    alpha_psi: float = 4.0  # α3 [1/s]
    alpha_z: float = 4.0  # α4 [1/s]
    alpha_x: float = 2.5  # α5 [1/s]
    alpha_y: float = 2.5  # α6 [1/s]
    k1: float = 1.0  # roll switching gain [rad/s^2]
    k2: float = 20.0  # roll linear gain [1/s]
    k3: float = 1.0  # pitch switching gain [rad/s^2]
    k4: float = 20.0  # pitch linear gain [1/s]
    k5: float = 1.0  # yaw switching gain [rad/s^2]
    k6: float = 12.0  # yaw linear gain [1/s]
    k7: float = 0.5  # z switching gain [m/s^2]
    k8: float = 6.0  # z linear gain [1/s]
    k9: float = 0.3  # x switching gain [m/s^2]
    k10: float = 5.0  # x linear gain [1/s]
    k11: float = 0.3  # y switching gain [m/s^2]
    k12: float = 5.0  # y linear gain [1/s]
    boundary_layer: float = 1.0  # Φ in sat(s/Φ); 1 is the paper's sat [same unit as s]
    switching: str = "sat"  # "sat" (boundary layer) or "sign" (discontinuous, chatters)
    max_tilt_deg: float = 60.0  # limit of the tilt commanded by the position loop [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ and cos φ_d in divisions [-]
    min_thrust: float = 0.05  # floor of the thrust command U1, as a fraction of m g [-]

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "switching":
                continue
            object.__setattr__(self, f.name, positive("SMCBSGains", f.name, getattr(self, f.name)))
        if self.switching not in SWITCHING:
            raise ConfigurationError(
                f"SMCBSGains.switching must be one of {', '.join(SWITCHING)}, "
                f"got {self.switching!r}"
            )
        if self.max_tilt_deg >= 90.0:
            raise ParameterError(f"SMCBSGains.max_tilt_deg must be < 90, got {self.max_tilt_deg}")
        for name in ("min_tilt_cos", "min_thrust"):
            if getattr(self, name) >= 1.0:
                raise ParameterError(f"SMCBSGains.{name} must be < 1, got {getattr(self, name)}")


# Layout of the packed gain vector.
G_ALPHA, G_KSAT, G_KLIN = 0, 6, 12
G_WIDTH, G_SIGN, G_DERIVED, G_POSITION, G_LITERAL, G_SIN_TILT, G_MIN_COS, G_MIN_U1 = range(18, 26)
G_MODEL = 26  # the nominal vehicle's coefficient vector (quadtrack.dynamics.coefficients)


@njit(error_model="numpy", cache=True, forceinline=True)
def smc_bs_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """SMC-BS (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    width = g[G_WIDTH]
    use_sign = g[G_SIGN] != 0.0
    derived = g[G_DERIVED] != 0.0
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    c = G_MODEL
    m = 1.0 / g[c + dynamics.C_INV_M]
    grav = g[c + dynamics.C_G]
    # Derived law: the q̈_d and −α s terms; the printed law has neither (errata E11).
    keep = 1.0 if derived else 0.0

    # Altitude (eq. 11).
    az, k7, k8 = g[G_ALPHA + 3], g[G_KSAT + 3], g[G_KLIN + 3]
    ez = ref[9] - x[6]
    sz = x[7] - ref[10] - az * ez
    _, c_phi = sincos(x[0])
    _, c_theta = sincos(x[2])
    tilt = max(c_phi * c_theta, g[G_MIN_COS])
    acc_z = (
        grav + g[c + dynamics.C_F4] * x[7] + keep * (ref[11] - az * sz)
        - az * az * ez - k7 * switch(sz, width, use_sign) - k8 * sz
    )  # fmt: skip
    # Rotors cannot pull: the thrust is floored, and u_x, u_y below divide by the same U1.
    u1 = max(m * acc_z / tilt, g[G_MIN_U1] * m * grav)

    # Position (eq. 12): thrust-direction commands u_x, u_y.
    m_over_u1 = m / u1
    ax, k9, k10 = g[G_ALPHA + 4], g[G_KSAT + 4], g[G_KLIN + 4]
    ex = ref[12] - x[8]
    sx = x[9] - ref[13] - ax * ex
    u_x = m_over_u1 * (
        g[c + dynamics.C_F5] * x[9] + keep * (ref[14] - ax * sx)
        - ax * ax * ex - k9 * switch(sx, width, use_sign) - k10 * sx
    )  # fmt: skip
    ay, k11, k12 = g[G_ALPHA + 5], g[G_KSAT + 5], g[G_KLIN + 5]
    ey = ref[15] - x[10]
    sy = x[11] - ref[16] - ay * ey
    u_y = m_over_u1 * (
        g[c + dynamics.C_F6] * x[11] + keep * (ref[17] - ay * sy)
        - ay * ay * ey - k11 * switch(sy, width, use_sign) - k12 * sy
    )  # fmt: skip

    # Desired attitude: from the position loop (coupled model), else the reference.
    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, g[G_SIN_TILT], g[G_MIN_COS]
    )

    # Attitude (eqs. 8-10), first without the gyroscopic term, which needs the rotor speeds.
    a1, a3, a5 = g[c + dynamics.C_A1], g[c + dynamics.C_A3], g[c + dynamics.C_A5]
    ap, k1, k2 = g[G_ALPHA], g[G_KSAT], g[G_KLIN]
    e_phi = phi_d - x[0]
    s_phi = x[1] - dphi_d - ap * e_phi
    v_phi = (
        -a1 * x[3] * x[5] + g[c + dynamics.C_F1] * x[1] + keep * (ddphi_d - ap * s_phi)
        - ap * ap * e_phi - k1 * switch(s_phi, width, use_sign) - k2 * s_phi
    )  # fmt: skip
    at, k3, k4 = g[G_ALPHA + 1], g[G_KSAT + 1], g[G_KLIN + 1]
    e_theta = theta_d - x[2]
    s_theta = x[3] - dtheta_d - at * e_theta
    v_theta = (
        -a3 * x[1] * x[5] + g[c + dynamics.C_F2] * x[3] + keep * (ddtheta_d - at * s_theta)
        - at * at * e_theta - k3 * switch(s_theta, width, use_sign) - k4 * s_theta
    )  # fmt: skip
    aps, k5, k6 = g[G_ALPHA + 2], g[G_KSAT + 2], g[G_KLIN + 2]
    e_psi = ref[6] - x[4]
    s_psi = x[5] - ref[7] - aps * e_psi
    v_psi = (
        -a5 * x[1] * x[3] + g[c + dynamics.C_F3] * x[5] + keep * (ref[8] - aps * s_psi)
        - aps * aps * e_psi - k5 * switch(s_psi, width, use_sign) - k6 * s_psi
    )  # fmt: skip
    # Eq. (10) divides by b2 = l/Iy where b3 belongs (errata E13); the paper law keeps it.
    # Reciprocals of gain constants: hoisted out of the compiled loop, one division per run.
    yaw_gain = 1.0 / g[c + dynamics.C_BZ] if derived else 1.0 / g[c + dynamics.C_BY]
    u4 = yaw_gain * v_psi
    u2, u3 = roll_pitch_inputs(v_phi, v_theta, u1, u4, x[1], x[3], g, c)
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    return (u1, u2, u3, u4, out_x, out_y), ZERO_MEMORY


@dataclass(frozen=True)
class SMCBS:
    """The paper's SMC-BS controller (module docstring).

    Parameters
    ----------
    gains : SMCBSGains
    law : {"derived", "paper"}
        The derived law (default) or eqs. (8)-(12) as printed (eq. 12's sign corrected).
    position_control : bool
        Close the x/y loops (default). Off: roll and pitch track their references and x, y are
        not controlled (the paper's Scenario IV).
    """

    gains: SMCBSGains = SMCBSGains()
    law: str = "derived"
    position_control: bool = True
    name: str = "smc-bs"

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ConfigurationError(
                f"SMCBS.law must be one of {', '.join(LAWS)}, got {self.law!r}"
            )

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k = self.gains
        vector = np.zeros(G_MODEL + dynamics.N_COEFFICIENTS)
        vector[G_ALPHA : G_ALPHA + 6] = [
            k.alpha_phi, k.alpha_theta, k.alpha_psi, k.alpha_z, k.alpha_x, k.alpha_y,
        ]  # fmt: skip
        vector[G_KSAT : G_KSAT + 6] = [k.k1, k.k3, k.k5, k.k7, k.k9, k.k11]
        vector[G_KLIN : G_KLIN + 6] = [k.k2, k.k4, k.k6, k.k8, k.k10, k.k12]
        vector[G_WIDTH] = k.boundary_layer
        vector[G_SIGN] = 1.0 if k.switching == "sign" else 0.0
        vector[G_DERIVED] = 1.0 if self.law == "derived" else 0.0
        vector[G_POSITION] = 1.0 if self.position_control else 0.0
        vector[G_LITERAL] = 1.0 if variant == "paper-literal" else 0.0
        vector[G_SIN_TILT] = math.sin(math.radians(k.max_tilt_deg))
        vector[G_MIN_COS] = k.min_tilt_cos
        vector[G_MIN_U1] = k.min_thrust
        vector[G_MODEL:] = dynamics.coefficients(params, variant)
        return BoundController(
            self.name,
            smc_bs_law,
            vector,
            description={"law": self.law, "position_control": self.position_control},
        )
