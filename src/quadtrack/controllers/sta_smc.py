"""Super-twisting sliding-mode control (STA-SMC): the second-order sliding mode the paper names
as future work, on the sliding variables of SMC-BS.

Per channel ``q`` (roll, pitch, yaw, z, x, y) the tracking error and sliding variable are those
of SMC-BS (``quadtrack.controllers.smc_bs``, the paper's eq. 7)::

    z_q = q_d − q,        s_q = q̇ − q̇_d − α_q z_q.

Where SMC-BS asks for ``ṡ = −k_sat sat(s/Φ) − k_lin s``, this law asks for the super-twisting
reaching law (Levant, 1993)::

    ṡ = −k1 |s|^½ sign(s) + v,        v̇ = −k2 sign(s),

so the channel input is ``u = (1/G) (−F + q̈_d − α s − α² z − k1 |s|^½ sign(s) + v)`` (the same
model terms ``F, G`` as SMC-BS's derived law). ``v`` is controller memory (slots 0-5: φ, θ, ψ,
z, x, y); it starts at 0. The command is continuous in time — the discontinuous ``sign`` acts
only on ``v̇``, which the engine integrates — and, with an additive disturbance ``d`` whose
derivative is bounded by ``L``, ``s`` and ``ṡ`` reach 0 in finite time when
``k2 > L + 2 L²/k1²`` (derived in ``docs/derivations/sta-smc.md`` with the quadratic Lyapunov
function of Moreno and Osorio; :func:`gains_suffice` and :func:`convergence_time_bound` evaluate
the condition and the time bound). A constant disturbance (a mass error's gravity offset, a
steady wind) is absorbed by ``v``: no steady error remains, unlike SMC-BS's boundary layer.

The cascade is SMC-BS's: U1 from the altitude channel, ``u_x, u_y`` from the position channels
turned into desired roll and pitch by the tilt inversion (their rates taken as zero, or
the reference's with ``feedforward``), U2-U4
from the attitude channels with the gyroscopic compensation. Divisions are guarded as in
SMC-BS (``min_tilt_cos``, ``min_thrust``).

Anti-wind-up: the x and y integrals ``v`` run only while ``|s| <= integral_band_xy``. On a long
move the reaching phase lasts seconds at large ``|s|``, and ``v`` would integrate ``−k2 sign(s)``
into a bias the vehicle then overshoots to unwind (a 20 m step: 1.65 % against 0.009 % for
1 m); clipping the command plays only a small part in it (``docs/derivations/sta-smc.md``).

On the rigid-body plant the attitude channels' Euler accelerations ``η̈_c`` are realised exactly
through the body rates, ``Ω̇_c = W η̈_c + Ẇ η̇``, and the body-frame torque that gives it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from quadtrack import layout
from quadtrack.controllers.base import BoundController, check_gains, pack_cascade
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class STASMCGains:
    """Gains of :class:`STASMC`, per loop: attitude (roll and pitch), yaw, altitude, position.

    Units, with ``S`` the unit of the loop's sliding variable (rad/s for the angles, m/s for
    z, x, y): ``alpha`` [1/s], ``k1`` [S^½/s], ``k2`` [S/s²]. The defaults were found by a
    random search on Scenario I (``scripts/tune_defaults.py sta-smc``, the objective of the
    other controllers' defaults: largest ratio of the 2 % settling time to the paper's Table 2
    SMC-BS value, overshoot in x, y or z penalised; 150 samples, seed 1), then rounded. Each
    pair has ``k1² > k2``, which is the condition ``k2 > L + 2 L²/k1²`` for ``L = k2/2``: each
    loop tolerates a disturbance whose derivative is up to half its ``k2``.
    """

    alpha_att: float = 10.0  # α of roll and pitch [1/s]
    alpha_yaw: float = 5.0  # α of yaw [1/s]
    alpha_z: float = 5.5  # α of z [1/s]
    alpha_xy: float = 2.8  # α of x and y [1/s]
    k1_att: float = 21.0  # roll/pitch |s|^½ gain [(rad/s)^½/s]
    k2_att: float = 60.0  # roll/pitch integral gain [rad/s^3]
    k1_yaw: float = 5.6  # yaw |s|^½ gain [(rad/s)^½/s]
    k2_yaw: float = 22.0  # yaw integral gain [rad/s^3]
    k1_z: float = 7.0  # z |s|^½ gain [(m/s)^½/s]
    k2_z: float = 16.0  # z integral gain [m/s^3]
    k1_xy: float = 2.0  # x, y |s|^½ gain [(m/s)^½/s]
    k2_xy: float = 0.5  # x, y integral gain [m/s^3]
    max_tilt_deg: float = 60.0  # limit of the tilt commanded by the position loop [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ and cos φ_d in divisions [-]
    min_thrust: float = 0.05  # floor of the thrust command U1, as a fraction of m g [-]
    # |s| of x, y within which their integrals v run (anti-wind-up) [m/s]; above Scenario I's
    # largest |s| (2.97 m/s), so it acts on longer moves only
    integral_band_xy: float = field(default=4.0, metadata={"tune": False})

    def __post_init__(self) -> None:
        check_gains(self)


MEMORY = 6  # v of φ, θ, ψ, z, x, y


def gains_suffice(k1: float, k2: float, bound: float) -> bool:
    """Whether ``(k1, k2)`` satisfy ``k2 > L + 2 L²/k1²`` for the disturbance-derivative bound L.

    The sufficient condition of ``docs/derivations/sta-smc.md`` (a quadratic Lyapunov function,
    S-procedure over ``|ḋ| ≤ L``) for finite-time convergence of ``s`` and ``ṡ``.
    """
    return k1 > 0.0 and k2 > bound + 2.0 * bound**2 / k1**2


def convergence_time_bound(k1: float, k2: float, bound: float, s0: float, xi0: float) -> float:
    """Upper bound [s] on the time for ``s`` and ``ṡ`` to reach 0 from ``s(0) = s0``,
    ``ṡ(0)``'s integral part ``ξ(0) = v(0) + d(0) = xi0``, for ``|ḋ| ≤ bound``.

    ``T ≤ 2 √(λ_max(P) V(0)) / λ_min(S_c)`` with ``V = ζᵀ P ζ``, ``ζ = (|s|^½ sign(s), ξ)``,
    minimised over the S-procedure multiplier ``c`` (``docs/derivations/sta-smc.md``, eq. 9).
    ``inf`` if the gains do not satisfy :func:`gains_suffice`.
    """
    if not gains_suffice(k1, k2, bound):
        return math.inf
    p = 0.5 * np.array([[4.0 * k2 + k1**2, -k1], [-k1, 2.0]])
    zeta = np.array([math.copysign(math.sqrt(abs(s0)), s0), xi0])
    v0 = float(zeta @ p @ zeta)
    lam_p = float(np.linalg.eigvalsh(p)[-1])
    best = math.inf
    # c > 2 (the (2,2) entry of S_c); search it on a log grid (the bound is smooth in c).
    for c in 2.0 + np.geomspace(1e-3, 1e4, 4000):
        off = -(k1**2) * (c - 1.0) / (2.0 * c)
        s = np.array(
            [
                [k1 * k2 + k1**3 * (2.0 * c - 1.0) / (4.0 * c) - c * bound**2 / k1, off],
                [off, k1 * (c - 2.0) / (2.0 * c)],
            ]
        )
        lam_s = float(np.linalg.eigvalsh(s)[0])
        if lam_s > 0.0:
            best = min(best, 2.0 * math.sqrt(lam_p * v0) / lam_s)
    return best


@dataclass(frozen=True)
class STASMC:
    """Super-twisting SMC (module docstring).

    Parameters
    ----------
    gains : STASMCGains
    position_control : bool
        Close the x/y loops (default). Off: roll and pitch track their references and x, y are
        not controlled (the paper's Scenario IV).
    feedforward : bool
        With position control, take the desired roll and pitch rates and accelerations from
        the reference (a path's nominal attitude, :mod:`quadtrack.flatness`; zero for step
        references) instead of zero (default on), as SMC-BS does.
    """

    gains: STASMCGains = STASMCGains()
    position_control: bool = True
    feedforward: bool = True
    name: str = "sta-smc"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k, at = self.gains, layout.STA_SMC
        vector = np.zeros(at["size"])
        vector[at["alpha"] : at["alpha"] + 6] = [
            k.alpha_att, k.alpha_att, k.alpha_yaw, k.alpha_z, k.alpha_xy, k.alpha_xy,
        ]  # fmt: skip
        vector[at["k1"] : at["k1"] + 6] = [k.k1_att, k.k1_att, k.k1_yaw, k.k1_z, k.k1_xy, k.k1_xy]
        vector[at["k2"] : at["k2"] + 6] = [k.k2_att, k.k2_att, k.k2_yaw, k.k2_z, k.k2_xy, k.k2_xy]
        vector[at["band_xy"]] = k.integral_band_xy
        pack_cascade(vector, at, self, params, variant)
        from quadtrack.kernels.laws.sta_smc import sta_smc_law

        return BoundController(
            self.name,
            sta_smc_law,
            vector,
            memory_size=MEMORY,
            description={
                "position_control": self.position_control,
                "feedforward": self.feedforward,
            },
            plant_slot=at["rigid_body"],
        )
