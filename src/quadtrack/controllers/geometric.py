"""Geometric tracking control on SE(3) (Lee, Leok and McClamroch, 2010), on quadtrack's
Euler-angle plant and on the rigid body.

Translation (earth frame, z up; per unit mass)::

    A = −k_x e_x − k_v e_v + ẍ_d + g e3 + (drag),     e_x = p − p_d,  e_v = ṗ − ṗ_d,
    b3d = A/|A|,    U1 = m A · (R e3),

with the nominal drag ``(f5 ẋ, f6 ẏ, f4 ż)`` compensated, ``A``'s vertical part floored at
``min_thrust · g`` (rotors cannot pull) and its tilt limited to ``max_tilt_deg`` by shortening
the horizontal part. The desired attitude ``R_d = [b1d, b2d, b3d]`` has
``b2d = b3d × b1c / |b3d × b1c|``, ``b1d = b2d × b3d``, ``b1c = (cos ψ_d, sin ψ_d, 0)``.

Rotation, with ``J`` divided out (gains in 1/s², 1/s, independent of the inertia)::

    e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨,    e_Ω = Ω − Rᵀ R_d Ω_d,
    Ω̇_c = −K_R e_R − K_Ω e_Ω − Ω × (Rᵀ R_d Ω_d) + Rᵀ R_d Ω̇_d,

which is Lee et al.'s moment ``M = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J(...)`` with ``k_R = J K_R``:
``J Ω̇ = M − Ω × JΩ`` gives exactly this ``Ω̇``. ``K_R = diag(kr_att, kr_att, kr_yaw)`` (and
``K_Ω``): the yaw axis has much less authority (U4 through the drag torque ``d``). Lee et al.'s
almost-global result (exponential stability for ``Ψ = ½ tr(I − R_dᵀR) < 2``, i.e. every
attitude error but 180°) is stated for scalar gains; the test from 170° uses equal ones.
``Ω_d``: in the position loop with ``feedforward`` (default), the rates of the reference's
roll, pitch and yaw (``Ω_d = W(η_d) η̇_d``, ``Ω̇_d = W η̈_d + Ẇ η̇_d``; on a path, its nominal
attitude by flatness), the angles of ``R_d`` still being the loop's own. Without it, only the
yaw reference's rate about the earth vertical (``ψ̇_d R_dᵀ e3``, ``Ω̇_d = ψ̈_d R_dᵀ e3``). The
exact rate of ``b3d`` needs the jerk of the position error, i.e. the reference's jerk, which
quadtrack's references do not carry: the attitude loop is taken to be much faster than the
position loop, the assumption the other cascades make.

On either plant. quadtrack's Euler model (``quadtrack.dynamics``) writes the rotational
equations directly in Euler angles, ``φ̈ = a1 θ̇ψ̇ − a2 θ̇Ω_r + bx U2 − f1 φ̇`` etc.; the rigid
body (``quadtrack.kernels.rigid_body``) has the same equations in body rates,
``ṗ = a1 q r − a2 q Ω_r + bx U2 − f1 p`` etc., i.e. ``J Ω̇ = τ − Ω × JΩ − Ω × (0, 0, Jr Ω_r) −
drag``. Both are seen through the 12 measured states. The law

1. builds ``R = Rz(ψ) Ry(θ) Rx(φ)`` from the measured angles (its third column is the model's
   thrust direction) and the body rates ``Ω = W(φ, θ) η̇`` of that ``R``
   (``p = φ̇ − sθ ψ̇``, ``q = cφ θ̇ + sφ cθ ψ̇``, ``r = −sφ θ̇ + cφ cθ ψ̇``), the rates with which
   ``Ṙ = R [Ω]×`` holds exactly, so ``e_R`` and ``e_Ω`` obey the kinematics the geometric
   proof uses (on the rigid body: its attitude and body rates);
2. on the rigid body (gain ``rigid_body`` of :data:`quadtrack.layout.GEOMETRIC` = 1, set by
   :meth:`~quadtrack.controllers.base.BoundController.for_plant`), solves the body equations for
   the torque that gives ``Ω̇_c``: ``M = J Ω̇_c + Ω × JΩ`` (+ the rotors' gyroscopic term and
   the drag), Lee et al.'s moment;
3. on the Euler plant, converts ``Ω̇_c`` to Euler accelerations, ``η̈_c = W⁻¹ (Ω̇_c − Ẇ η̇)``
   (the derivative of ``Ω = W η̇``), with ``cos θ`` floored at ``min_tilt_cos``, and solves the
   plant's Euler equations for the inputs: ``bx U2 = η̈_c,φ − a1 θ̇ψ̇ + f1 φ̇`` (+ the rotors'
   gyroscopic term, as SMC-BS), likewise U3, and ``U4 = (η̈_c,ψ − a5 φ̇θ̇ + f3 ψ̇)/bz``.

With the nominal vehicle the closed loop then has ``Ω̇ = Ω̇_c`` exactly on either plant: the
attitude error evolves as Lee et al.'s rigid body with unit inertia. The model's inertial
coupling terms are cancelled as model terms, like every other law here does.

Without position control (or in the ``paper-literal`` model, whose x, y are driven by
``u_x, u_y`` directly) ``R_d`` is built from the reference's roll, pitch and yaw with
``Ω_d = W(η_d) η̇_d`` and ``Ω̇_d = W η̈_d + Ẇ η̇_d`` exactly, and ``U1 = m A_z/(cφ cθ)``; in the
literal model with position control ``u_x, u_y = m A_x/U1, m A_y/U1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadtrack import layout
from quadtrack.controllers.base import BoundController, check_gains, pack_cascade
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class GeometricGains:
    """Gains of :class:`Geometric`: translational (per unit mass) and rotational (per unit
    inertia).

    At hover each channel is a double integrator closed by a PD: z by ``s² + kv_z s + kx_z``,
    roll and pitch by ``s² + komega_att s + kr_att``, yaw by ``s² + komega_yaw s + kr_yaw``, and
    x, y through the attitude (``θ_d = a_x/g``). The defaults were found by a random search on
    Scenario I (``scripts/tune_defaults.py geometric --samples 150 --seed 1``, the objective of
    the other controllers' defaults), then rounded; the altitude gains are those of the
    second-best sample (the best one's z settled in 3.3 s).
    """

    kx_xy: float = 3.75  # position stiffness, x and y [1/s^2]
    kv_xy: float = 3.4  # position damping, x and y [1/s]
    kx_z: float = 29.0  # altitude stiffness [1/s^2]
    kv_z: float = 13.5  # altitude damping [1/s]
    kr_att: float = 380.0  # attitude stiffness, body x and y axes [1/s^2]
    komega_att: float = 44.0  # attitude damping, body x and y axes [1/s]
    kr_yaw: float = 28.0  # attitude stiffness, body z axis [1/s^2]
    komega_yaw: float = 9.0  # attitude damping, body z axis [1/s]
    max_tilt_deg: float = 60.0  # limit of the tilt of the asked thrust [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ and cos θ in divisions [-]
    min_thrust: float = 0.05  # floor of the thrust command U1, as a fraction of m g [-]

    def __post_init__(self) -> None:
        check_gains(self)


@dataclass(frozen=True)
class Geometric:
    """Geometric SE(3) tracking controller (module docstring).

    Parameters
    ----------
    gains : GeometricGains
    position_control : bool
        Close the x/y loops (default). Off: the attitude tracks the reference's roll, pitch and
        yaw, and x, y are not controlled (the paper's Scenario IV).
    feedforward : bool
        With position control, take ``Ω_d, Ω̇_d`` from the reference's roll, pitch and yaw
        (a path's nominal attitude, :mod:`quadtrack.flatness`) instead of the yaw rate alone
        (default on). For step references the two differ only while tilted.
    """

    gains: GeometricGains = GeometricGains()
    position_control: bool = True
    feedforward: bool = True
    name: str = "geometric"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the nominal vehicle's coefficients."""
        k, at = self.gains, layout.GEOMETRIC
        vector = np.zeros(at["size"])
        vector[at["kx"] : at["kx"] + 2] = [k.kx_xy, k.kx_z]
        vector[at["kv"] : at["kv"] + 2] = [k.kv_xy, k.kv_z]
        vector[at["kr"] : at["kr"] + 2] = [k.kr_att, k.kr_yaw]
        vector[at["komega"] : at["komega"] + 2] = [k.komega_att, k.komega_yaw]
        pack_cascade(vector, at, self, params, variant, tilt=math.tan)  # reads tan of the limit
        from quadtrack.kernels.laws.geometric import geometric_law

        return BoundController(
            self.name,
            geometric_law,
            vector,
            description={
                "position_control": self.position_control,
                "feedforward": self.feedforward,
            },
            plant_slot=at["rigid_body"],
        )
