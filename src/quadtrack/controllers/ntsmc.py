"""Nonsingular terminal sliding-mode control (NTSMC): the nonlinear sliding surface the paper
names as future work.

Per channel ``q`` (roll, pitch, yaw, z, x, y), with the error ``e = q − q_d`` and the channel
model ``q̈ = F + G u + d`` of SMC-BS (``quadtrack.controllers.smc_bs``), the surface is the
nonsingular terminal one (Feng, Yu and Man, 2002)::

    s = e + β |ė|^r sign(ė),        r = p/q ∈ (1, 2)

(``|·|^r sign(·)`` instead of ``ė^(p/q)`` with odd ``p, q``: the same function for odd
``p, q``, defined for any real ``r``). On ``s = 0`` the error obeys
``ė = −(|e|/β)^(1/r) sign(e)`` and reaches 0 in finite time. The law::

    u = (1/G) (−F + q̈_d − |ė|^(2−r) sign(ė) / (β r) − k switch(s) − λ s)

gives ``ṡ = β r |ė|^(r−1) (−k switch(s) − λ s + d)``: the constant-plus-proportional reaching
law ``−k switch(s) − λ s`` (Gao and Hung, 1993), scaled by ``β r |ė|^(r−1) ≥ 0``. Since
``2 − r > 0`` the law contains no negative power: it is finite and continuous at ``ė = 0``
(the terminal surface ``ė + β |e|^(q/p) sign(e)`` needs ``|e|^(q/p − 1) ė``, infinite at
``e = 0``). At ``ė = 0, s ≠ 0`` the vehicle is not stuck: ``ë = −k switch(s) − λ s + d ≠ 0``
for ``k > |d|``. ``switch`` is ``sign`` (``switching = "sign"``; the finite-time bounds of
``docs/derivations/ntsmc.md`` hold for it; :func:`reaching_time_bound`,
:func:`sliding_time_bound` and :func:`convergence_time_bound` evaluate them) or the
boundary-layer ``sat(s/Φ)`` (default: a continuous command; outside the layer the reaching
bound holds until ``|s| = Φ``).

The cascade and the guards are SMC-BS's: U1 from the altitude channel, ``u_x, u_y`` from the
position channels through the tilt inversion (desired angle rates taken as zero, or the
reference's with ``feedforward``), U2-U4 from the
attitude channels with the gyroscopic compensation. On the rigid-body plant the attitude
channels' Euler accelerations ``η̈_c`` are realised exactly through the body rates,
``Ω̇_c = W η̈_c + Ẇ η̇``, and the body-frame torque that gives it
(``docs/derivations/ntsmc.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from quadtrack import layout
from quadtrack.controllers.base import SWITCHING, BoundController, check_gains, pack_cascade
from quadtrack.errors import ParameterError
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class NTSMCGains:
    """Gains of :class:`NTSMC`, per loop: attitude (roll and pitch), yaw, altitude, position.

    With ``U`` the loop's unit (rad or m) and ``r = power``: ``beta`` [s^r U^(1−r)], ``k``
    [U/s²], ``lam`` [1/s²]. The defaults were found by a random search on Scenario I
    (``scripts/tune_defaults.py ntsmc --samples 150 --seed 1``, the objective of the other
    controllers' defaults), then rounded; the best sample's yaw loop settled in 4.1 s, so
    ``beta_yaw`` and ``k_yaw`` are those of a hand trial (yaw 1.7 s, the others unchanged).
    """

    beta_att: float = 0.05  # β of roll and pitch [s^r rad^(1−r)]
    beta_yaw: float = 0.5  # β of yaw [s^r rad^(1−r)]
    beta_z: float = 0.1  # β of z [s^r m^(1−r)]
    beta_xy: float = 0.45  # β of x and y [s^r m^(1−r)]
    k_att: float = 20.0  # roll/pitch switching gain [rad/s^2]
    k_yaw: float = 2.0  # yaw switching gain [rad/s^2]
    k_z: float = 3.5  # z switching gain [m/s^2]
    k_xy: float = 0.6  # x, y switching gain [m/s^2]
    lam_att: float = 110.0  # roll/pitch proportional reaching gain [1/s^2]
    lam_yaw: float = 11.0  # yaw proportional reaching gain [1/s^2]
    lam_z: float = 5.3  # z proportional reaching gain [1/s^2]
    lam_xy: float = 4.9  # x, y proportional reaching gain [1/s^2]
    # r = p/q of the surface, in (1, 2) [-]; searched within it, not by the default factor
    power: float = field(default=1.2, metadata={"tune": (1.05, 1.95)})
    boundary_layer: float = 0.05  # Φ in sat(s/Φ) [same unit as s: rad or m]
    switching: str = "sat"  # "sat" (boundary layer) or "sign" (discontinuous)
    max_tilt_deg: float = 60.0  # limit of the tilt commanded by the position loop [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ and cos φ_d in divisions [-]
    min_thrust: float = 0.05  # floor of the thrust command U1, as a fraction of m g [-]

    def __post_init__(self) -> None:
        check_gains(self, modes={"switching": SWITCHING})
        if not 1.0 < self.power < 2.0:
            raise ParameterError(f"NTSMCGains.power must be in (1, 2), got {self.power}")


def sliding_time_bound(e: float, beta: float, power: float) -> float:
    """Time [s] to reach ``e = 0`` on ``s = 0`` from the error ``e``:
    ``β^(1/r) |e|^(1 − 1/r) / (1 − 1/r)`` (exact, not just a bound, without disturbance)."""
    inv = 1.0 / power
    return float(beta**inv * abs(e) ** (1.0 - inv) / (1.0 - inv))


def _reaching(
    e: float, de: float, beta: float, power: float, k: float, disturbance: float
) -> tuple[float, float]:
    """(bound on the reaching time, bound on |e| when the surface is reached)."""
    kd = k - disturbance
    if kd <= 0.0:
        return math.inf, math.inf
    s = e + beta * abs(de) ** power * math.copysign(1.0, de)
    if s == 0.0:
        return 0.0, abs(e)
    sign_s = math.copysign(1.0, s)
    # Phase A: ė on the side of s (moving away from the surface): |ė| falls at >= k − D, and
    # e moves on by at most ė²/(2 (k − D)).
    away = max(de * sign_s, 0.0)
    t_a = away / kd
    e_b = abs(e) + away**2 / (2.0 * kd) if e * sign_s > 0.0 else away**2 / (2.0 * kd)
    # Phase B: |ė| rises at >= (k − D)(1 − 2^(r−2)) while below ē/2; then e falls at >= ē/2.
    bar = (beta * power * kd) ** (1.0 / (2.0 - power))
    t_rise = (0.5 * bar) / (kd * (1.0 - 2.0 ** (power - 2.0)))
    return t_a + t_rise + 2.0 * e_b / bar, e_b


def reaching_time_bound(
    e: float, de: float, beta: float, power: float, k: float, disturbance: float = 0.0
) -> float:
    """Upper bound [s] on the time to reach ``s = 0`` from ``(e, ė)`` with ``switching="sign"``,
    for ``|d| ≤ disturbance < k`` (``docs/derivations/ntsmc.md``, eq. 8); ``inf`` if
    ``disturbance >= k``.

    Phase A: while ``ė`` still moves away from the surface it decelerates at ``≥ k − D``; phase
    B: ``|ė|`` then grows at ``≥ (k − D)(1 − 2^(r−2))`` until it reaches ``ē/2`` with
    ``ē = (β r (k − D))^(1/(2−r))``, after which ``e`` falls at ``≥ ē/2`` towards the surface.
    """
    return float(_reaching(e, de, beta, power, k, disturbance)[0])


def convergence_time_bound(
    e: float, de: float, beta: float, power: float, k: float, disturbance: float = 0.0
) -> float:
    """Upper bound [s] on the time to ``e = ė = 0`` from ``(e, ė)``: the reaching bound plus the
    sliding time from the largest ``|e|`` the reaching phase can end at (eq. 9)."""
    t_r, e_r = _reaching(e, de, beta, power, k, disturbance)
    return float(t_r + sliding_time_bound(e_r, beta, power)) if math.isfinite(t_r) else math.inf


@dataclass(frozen=True)
class NTSMC:
    """Nonsingular terminal SMC (module docstring).

    Parameters
    ----------
    gains : NTSMCGains
    position_control : bool
        Close the x/y loops (default). Off: roll and pitch track their references and x, y are
        not controlled (the paper's Scenario IV).
    feedforward : bool
        With position control, take the desired roll and pitch rates and accelerations from
        the reference (a path's nominal attitude, :mod:`quadtrack.flatness`; zero for step
        references) instead of zero (default on), as SMC-BS does.
    """

    gains: NTSMCGains = NTSMCGains()
    position_control: bool = True
    feedforward: bool = True
    name: str = "ntsmc"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k, at = self.gains, layout.NTSMC
        vector = np.zeros(at["size"])
        vector[at["beta"] : at["beta"] + 6] = [
            k.beta_att, k.beta_att, k.beta_yaw, k.beta_z, k.beta_xy, k.beta_xy,
        ]  # fmt: skip
        vector[at["k"] : at["k"] + 6] = [k.k_att, k.k_att, k.k_yaw, k.k_z, k.k_xy, k.k_xy]
        vector[at["lam"] : at["lam"] + 6] = [
            k.lam_att, k.lam_att, k.lam_yaw, k.lam_z, k.lam_xy, k.lam_xy,
        ]  # fmt: skip
        vector[at["power"]] = k.power
        vector[at["width"]] = k.boundary_layer
        vector[at["sign"]] = 1.0 if k.switching == "sign" else 0.0
        pack_cascade(vector, at, self, params, variant)
        from quadtrack.kernels.laws.ntsmc import ntsmc_law

        return BoundController(
            self.name,
            ntsmc_law,
            vector,
            description={
                "position_control": self.position_control,
                "feedforward": self.feedforward,
            },
            plant_slot=at["rigid_body"],
        )
