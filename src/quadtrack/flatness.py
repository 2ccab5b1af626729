"""Differential flatness of quadtrack's model: the state and inputs that fly a given path.

The coupled model (:mod:`quadtrack.dynamics`) is flat in ``(x, y, z, ψ)``. Its translational
equations, ``p̈ = (U1/m) b3(φ, θ, ψ) − g e3 − D ṗ`` with the thrust direction
``b3 = (cφ sθ cψ + sφ sψ, cφ sθ sψ − sφ cψ, cφ cθ)`` and the linear drag ``D = diag(f5, f6, f4)``
(``f = K l / m``, eq. 3), give

    a = p̈ + D ṗ + g e3,   U1 = m |a|,   b3 = a / |a|,
    φ = asin(b3x sψ − b3y cψ),   θ = atan2(b3x cψ + b3y sψ, b3z),

(the tilt inversion of the position loops, exact here; ``a_z > 0``, thrust pointing up, is
required, else the pitch would pass 90°), and the attitude equations solved for
the inputs,

    U2 = (φ̈ − a1 θ̇ψ̇ + a2 θ̇ Ω_r + f1 φ̇) / bx,   U3 = (θ̈ − a3 φ̇ψ̇ − a4 φ̇ Ω_r + f2 θ̇) / by,
    U4 = (ψ̈ − a5 φ̇θ̇ + f3 ψ̇) / bz,

with ``Ω_r`` the residual rotor speed of the same inputs (a fixed point, solved by iteration:
the gyroscopic term is small, so it contracts fast). Drag is included throughout. The
derivatives of φ and θ come from :class:`quadtrack.jets.Jet` (exact chain rule): they need the
path's jerk and snap. Valid while ``a_z > 0`` (the thrust points up, so ``|a| > 0`` too) and
``|φ| < 90°``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadtrack import jets, layout
from quadtrack.errors import ParameterError
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class Nominal:
    """The state and inputs of the model on a path, at given times.

    Attributes
    ----------
    state : ndarray, shape (n, 12)
        Eq. (5) order ``(φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ)`` [rad, rad/s, m, m/s].
    attitude : ndarray, shape (n, 2, 3)
        Roll and pitch, each ``(value, rate, acceleration)`` [rad, rad/s, rad/s²].
    inputs : ndarray, shape (n, 4)
        ``(U1, U2, U3, U4)`` [N, N, N, N m].
    """

    state: np.ndarray
    attitude: np.ndarray
    inputs: np.ndarray


def _drag_and_gravity(params: QuadrotorParams) -> tuple[np.ndarray, float]:
    c = layout.coefficients(params)
    return np.array([c[layout.C_F5], c[layout.C_F6], c[layout.C_F4]]), float(c[layout.C_G])


def vertical_need(position: np.ndarray, params: QuadrotorParams) -> tuple[np.ndarray, float]:
    """``z̈ + f4 ż`` [m/s²], the vertical acceleration the thrust works against, and ``g``.

    The thrust points up where ``z̈ + f4 ż > −g`` (``a_z > 0`` in the module docstring).

    Parameters
    ----------
    position : ndarray, shape (n, 5, 3)
        As for :func:`attitude`.
    params : QuadrotorParams
        The vehicle (its vertical drag ``f4`` and gravity).

    Returns
    -------
    need : ndarray, shape (n,)
    g : float
        [m/s²].
    """
    drag, g = _drag_and_gravity(params)
    return position[:, 2, 2] + drag[2] * position[:, 1, 2], g


def attitude(position: np.ndarray, yaw: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """Nominal roll and pitch with their rates and accelerations.

    Parameters
    ----------
    position : ndarray, shape (n, 5, 3)
        ``p, ṗ, p̈, p⃛, p⁗`` of ``(x, y, z)`` in the earth frame (z up) [m, m/s, ... m/s⁴].
    yaw : ndarray, shape (n, 3)
        ``ψ, ψ̇, ψ̈`` [rad, rad/s, rad/s²].
    params : QuadrotorParams
        The vehicle whose drag and gravity the nominal attitude compensates.

    Returns
    -------
    ndarray, shape (n, 2, 3)
        ``[:, 0]`` roll, ``[:, 1]`` pitch, each ``(value, rate, acceleration)``.

    Raises
    ------
    ParameterError
        Where the path needs zero thrust (free fall, ``|a| = 0``), thrust pointing down
        (``a_z <= 0``: a pitch beyond 90°) or a roll of 90°.
    """
    drag, g = _drag_and_gravity(params)
    lift = np.array([0.0, 0.0, g])
    # a = p̈ + D ṗ + g e3, and its two derivatives.
    a = position[:, 2] + drag * position[:, 1] + lift
    da = position[:, 3] + drag * position[:, 2]
    dda = position[:, 4] + drag * position[:, 3]
    if np.any(np.linalg.norm(a, axis=1) <= 1e-9 * g):
        raise ParameterError("the path needs zero thrust (free fall) at some time; slow it down")
    if np.any(a[:, 2] <= 0.0):
        k = int(np.argmin(a[:, 2]))
        raise ParameterError(
            f"the path needs downward thrust at sample {k} (vertical acceleration plus drag "
            f"{a[k, 2] - g:.3g} m/s^2 <= -g = {-g:.3g} m/s^2); slow it down"
        )
    ax, ay, az = (jets.Jet(a[:, i], da[:, i], dda[:, i]) for i in range(3))
    norm = jets.sqrt(ax * ax + ay * ay + az * az)
    bx, by, bz = ax / norm, ay / norm, az / norm
    psi = jets.Jet(yaw[:, 0], yaw[:, 1], yaw[:, 2])
    s_psi, c_psi = jets.sin(psi), jets.cos(psi)
    sin_phi = bx * s_psi - by * c_psi
    if np.any(np.abs(sin_phi.value) >= 1.0):
        raise ParameterError("the path needs a roll of 90 degrees at some time; slow it down")
    phi = jets.asin(sin_phi)
    theta = jets.atan2(bx * c_psi + by * s_psi, bz)
    return np.stack([phi.stack(), theta.stack()], axis=1)


def _residual_rotor_speed(u: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """``Ω_r = −Ω1 + Ω2 − Ω3 + Ω4`` [rad/s] of inputs ``u`` (n, 4), rotors unlimited."""
    u1, u2, u3, u4 = u[:, 0] / params.b, u[:, 1] / params.b, u[:, 2] / params.b, u[:, 3] / params.d
    front_rear, left_right = 0.5 * (u1 + u4), 0.5 * (u1 - u4)
    squares = np.stack([front_rear - u3, left_right - u2, front_rear + u3, left_right + u2]) / 2
    w = np.sqrt(np.maximum(squares, 0.0))
    return np.asarray(-w[0] + w[1] - w[2] + w[3])


def nominal(position: np.ndarray, yaw: np.ndarray, params: QuadrotorParams) -> Nominal:
    """The model's state and inputs on a path (module docstring).

    Parameters
    ----------
    position, yaw, params
        As for :func:`attitude`.

    Returns
    -------
    Nominal
    """
    att = attitude(position, yaw, params)
    c = layout.coefficients(params)
    drag, g = _drag_and_gravity(params)
    a = position[:, 2] + drag * position[:, 1] + np.array([0.0, 0.0, g])
    (phi, dphi, ddphi), (theta, dtheta, ddtheta) = att[:, 0].T, att[:, 1].T
    psi, dpsi, ddpsi = yaw.T
    u = np.zeros((position.shape[0], 4))
    u[:, 0] = params.m * np.linalg.norm(a, axis=1)
    u[:, 3] = (ddpsi - c[layout.C_A5] * dphi * dtheta + c[layout.C_F3] * dpsi) / c[layout.C_BZ]
    roll_rest = ddphi - c[layout.C_A1] * dtheta * dpsi + c[layout.C_F1] * dphi
    pitch_rest = ddtheta - c[layout.C_A3] * dphi * dpsi + c[layout.C_F2] * dtheta
    omega_r = np.zeros(position.shape[0])
    for _ in range(50):
        u[:, 1] = (roll_rest + c[layout.C_A2] * dtheta * omega_r) / c[layout.C_BX]
        u[:, 2] = (pitch_rest - c[layout.C_A4] * dphi * omega_r) / c[layout.C_BY]
        updated = _residual_rotor_speed(u, params)
        change = np.abs(updated - omega_r)
        omega_r = updated
        if np.all(change <= 1e-12 * (1.0 + np.abs(updated))):
            break
    else:
        # Ω_r's slope 1/(2Ω_i) is unbounded as a rotor stops: near there the gyroscopic term
        # has no unique fixed point, and the path asks for a rotor speed of about zero.
        k = int(np.argmax(change))
        raise ParameterError(
            f"the path needs a rotor to (nearly) stop at sample {k}, where its inputs are not "
            "unique; slow it down or turn less sharply"
        )
    u[:, 1] = (roll_rest + c[layout.C_A2] * dtheta * omega_r) / c[layout.C_BX]
    u[:, 2] = (pitch_rest - c[layout.C_A4] * dphi * omega_r) / c[layout.C_BY]
    state = np.stack(
        [phi, dphi, theta, dtheta, psi, dpsi, position[:, 0, 2], position[:, 1, 2],
         position[:, 0, 0], position[:, 1, 0], position[:, 0, 1], position[:, 1, 1]],
        axis=1,
    )  # fmt: skip
    return Nominal(state=state, attitude=att, inputs=u)
