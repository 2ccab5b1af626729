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

Integral action (``integral_z``, ``integral_xy`` > 0; off by default, the paper's law). Inside
the boundary layer the law is linear, and a constant disturbance ``d`` (a mass error's gravity
offset) is balanced at ``s = d/(k_sat/Φ + k_lin) ≠ 0``, i.e. at a steady error
``z = −s/α``: SMC-BS alone leaves z about 3 cm off under a 10 % mass error. The option makes the
position and altitude surfaces integral ones, with Seshagiri and Khalil's conditional integrator
(2005)::

    s = s0 + k0 σ,     σ̇ = −k0 σ + Φ sat(s/Φ),     s0 = q̇ − q̇_d − α z (the plain surface),

and adds ``−k0 σ̇`` to the channel's acceleration, so ``ṡ`` keeps the reaching law
``−k_sat switch(s) − k_lin s`` (``docs/derivations/smc-bs.md``, "Integral action"). Inside the
layer ``σ̇ = s0``: σ integrates the plain surface, and at any equilibrium ``s0 = 0``, i.e.
``z = 0`` whatever the constant ``d`` (while ``|d| < k_sat + k_lin Φ`` keeps ``s`` in the layer).
Outside the layer ``σ̇ = −k0 σ ± Φ`` keeps ``|σ| ≤ Φ/k0``: the integrator cannot wind up during
large transients, which a plain integral surface ``s0 + k0 ∫z`` would (it changes the transient
of every step, and overshoots). Inside the layer the channel's poles are ``α``,
``k_sat/Φ + k_lin`` and ``k0``: the integral adds one real pole and leaves the other two.
Chosen for z, x and y only: there the model's errors (mass, drag, wind) act as constant
accelerations; the attitude channels have no steady load in hover.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadtrack import layout
from quadtrack.controllers.base import SWITCHING, BoundController, check_gains, pack_cascade
from quadtrack.errors import ConfigurationError
from quadtrack.params import QuadrotorParams

LAWS = ("derived", "paper")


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
    # k0 of the z channel's and of the x and y channels' integral surfaces [1/s]; 0: off. The
    # search may switch them on (uniform from 0: twice the values the integral tests fly).
    integral_z: float = field(default=0.0, metadata={"tune": (0.0, 4.0)})
    integral_xy: float = field(default=0.0, metadata={"tune": (0.0, 2.0)})

    def __post_init__(self) -> None:
        check_gains(self, zero_allowed=lambda name: name.startswith("integral"),
                    modes={"switching": SWITCHING})  # fmt: skip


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
    feedforward : bool
        With position control, take the desired roll and pitch rates and accelerations from
        the reference (a path's nominal attitude, :mod:`quadtrack.flatness`; zero for step
        references) instead of zero (default on; off is the paper's law).
    """

    gains: SMCBSGains = SMCBSGains()
    law: str = "derived"
    position_control: bool = True
    feedforward: bool = True
    name: str = "smc-bs"

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ConfigurationError(
                f"SMCBS.law must be one of {', '.join(LAWS)}, got {self.law!r}"
            )

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k, at = self.gains, layout.SMC_BS
        vector = np.zeros(at["size"])
        vector[at["alpha"] : at["alpha"] + 6] = [
            k.alpha_phi, k.alpha_theta, k.alpha_psi, k.alpha_z, k.alpha_x, k.alpha_y,
        ]  # fmt: skip
        vector[at["ksat"] : at["ksat"] + 6] = [k.k1, k.k3, k.k5, k.k7, k.k9, k.k11]
        vector[at["klin"] : at["klin"] + 6] = [k.k2, k.k4, k.k6, k.k8, k.k10, k.k12]
        vector[at["width"]] = k.boundary_layer
        vector[at["sign"]] = 1.0 if k.switching == "sign" else 0.0
        vector[at["derived"]] = 1.0 if self.law == "derived" else 0.0
        vector[at["integral"] : at["integral"] + 2] = [k.integral_z, k.integral_xy]
        pack_cascade(vector, at, self, params, variant)
        from quadtrack.kernels.laws.smc_bs import smc_bs_law

        # The integral states σ_z, σ_x, σ_y (memory slots 0-2) exist only with integral action.
        integral = k.integral_z > 0.0 or k.integral_xy > 0.0
        return BoundController(
            self.name,
            smc_bs_law,
            vector,
            memory_size=3 if integral else 0,
            description={
                "law": self.law,
                "position_control": self.position_control,
                "feedforward": self.feedforward,
            },
        )
