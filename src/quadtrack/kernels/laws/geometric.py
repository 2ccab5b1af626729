"""The geometric SE(3) law (:mod:`quadtrack.controllers.geometric`), compiled.

Rotation matrices are 9-tuples, row-major: ``(R00, R01, R02, R10, ..., R22)``, body to earth.
"""

from __future__ import annotations

import math

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    body_acceleration,
    body_rates,
    drift_cancelled,
    on_plant,
    rotational_inputs,
)
from quadtrack.kernels.trig import sincos
from quadtrack.layout import GEOMETRIC, ZERO_MEMORY

# Offsets in the gain vector (quadtrack.layout.GEOMETRIC), module constants numba folds in.
G_FEEDFORWARD = GEOMETRIC["feedforward"]
G_KOMEGA = GEOMETRIC["komega"]
G_KR = GEOMETRIC["kr"]
G_KV = GEOMETRIC["kv"]
G_KX = GEOMETRIC["kx"]
G_LITERAL = GEOMETRIC["literal"]
G_MIN_COS = GEOMETRIC["min_cos"]
G_MIN_U1 = GEOMETRIC["min_u1"]
G_MODEL = GEOMETRIC["model"]
G_POSITION = GEOMETRIC["position"]
G_RIGID_BODY = GEOMETRIC["rigid_body"]
G_TAN_TILT = GEOMETRIC["tilt"]


@inline
def rotation_zyx(phi, theta, psi):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``R = Rz(ψ) Ry(θ) Rx(φ)``: the body-to-earth rotation of the ZYX Euler angles [rad].

    Its third column is the thrust direction of the model (``quadtrack.kernels.model``).
    """
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    sp, cp = sincos(psi)
    return (
        cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
        sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
        -st, ct * sf, ct * cf,
    )  # fmt: skip


@inline
def euler_accelerations(phi, theta, dphi, dtheta, dpsi, w0, w1, w2, min_cos):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Euler accelerations ``η̈ = W⁻¹ (Ω̇ − Ẇ η̇)`` that realise the body angular
    acceleration ``Ω̇ = (w0, w1, w2)`` [rad/s²]; ``cos θ`` floored at ``min_cos`` (W is singular
    at θ = ±90°)."""
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    # Ẇ η̇, from differentiating body_rates along the motion.
    d0 = -ct * dtheta * dpsi
    d1 = -sf * dphi * dtheta + (cf * ct * dphi - sf * st * dtheta) * dpsi
    d2 = -cf * dphi * dtheta - (sf * ct * dphi + cf * st * dtheta) * dpsi
    a0, a1, a2 = w0 - d0, w1 - d1, w2 - d2
    inv_ct = 1.0 / max(ct, min_cos)
    # W⁻¹ = [[1, sφ tθ, cφ tθ], [0, cφ, −sφ], [0, sφ/cθ, cφ/cθ]].
    return (
        a0 + (sf * a1 + cf * a2) * st * inv_ct,
        cf * a1 - sf * a2,
        (sf * a1 + cf * a2) * inv_ct,
    )


@inline
def attitude_error(r, rd):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨`` and ``E = R_dᵀ R`` (9-tuple), for 9-tuples ``r, rd``."""
    e00 = rd[0] * r[0] + rd[3] * r[3] + rd[6] * r[6]
    e01 = rd[0] * r[1] + rd[3] * r[4] + rd[6] * r[7]
    e02 = rd[0] * r[2] + rd[3] * r[5] + rd[6] * r[8]
    e10 = rd[1] * r[0] + rd[4] * r[3] + rd[7] * r[6]
    e11 = rd[1] * r[1] + rd[4] * r[4] + rd[7] * r[7]
    e12 = rd[1] * r[2] + rd[4] * r[5] + rd[7] * r[8]
    e20 = rd[2] * r[0] + rd[5] * r[3] + rd[8] * r[6]
    e21 = rd[2] * r[1] + rd[5] * r[4] + rd[8] * r[7]
    e22 = rd[2] * r[2] + rd[5] * r[5] + rd[8] * r[8]
    # vee of the skew part: (E − Eᵀ)/2 = [e]× with e = (E21 − E12, E02 − E20, E10 − E01)/2.
    e_r = (0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01))
    return e_r, (e00, e01, e02, e10, e11, e12, e20, e21, e22)


@inline
def so3_acceleration(r, omega, rd, omega_d, domega_d, kr, kr_z, kw, kw_z):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Body angular acceleration [rad/s²] of the SO(3) tracking law (Lee, Leok, McClamroch
    2010, their moment divided by the inertia)::

        Ω̇_c = −K_R e_R − K_Ω e_Ω − Ω × (Rᵀ R_d Ω_d) + Rᵀ R_d Ω̇_d,   e_Ω = Ω − Rᵀ R_d Ω_d,

    ``K_R = diag(kr, kr, kr_z)``, ``K_Ω = diag(kw, kw, kw_z)``. Returns ``(Ω̇_c, e_R, e_Ω)``.
    """
    e_r, e = attitude_error(r, rd)
    # Rᵀ R_d = Eᵀ: the desired rates in the body frame.
    o0 = e[0] * omega_d[0] + e[3] * omega_d[1] + e[6] * omega_d[2]
    o1 = e[1] * omega_d[0] + e[4] * omega_d[1] + e[7] * omega_d[2]
    o2 = e[2] * omega_d[0] + e[5] * omega_d[1] + e[8] * omega_d[2]
    f0 = e[0] * domega_d[0] + e[3] * domega_d[1] + e[6] * domega_d[2]
    f1 = e[1] * domega_d[0] + e[4] * domega_d[1] + e[7] * domega_d[2]
    f2 = e[2] * domega_d[0] + e[5] * domega_d[1] + e[8] * domega_d[2]
    ew = (omega[0] - o0, omega[1] - o1, omega[2] - o2)
    acc = (
        -kr * e_r[0] - kw * ew[0] - (omega[1] * o2 - omega[2] * o1) + f0,
        -kr * e_r[1] - kw * ew[1] - (omega[2] * o0 - omega[0] * o2) + f1,
        -kr_z * e_r[2] - kw_z * ew[2] - (omega[0] * o1 - omega[1] * o0) + f2,
    )
    return acc, e_r, ew


@inline
def desired_rotation(b3x, b3y, b3z, psi_d):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``R_d = [b1d, b2d, b3d]`` from the desired thrust axis ``b3d`` (unit) and the yaw
    reference: ``b2d = b3d × b1c / |b3d × b1c|``, ``b1d = b2d × b3d``, ``b1c = (cψ_d, sψ_d, 0)``.
    The norm is floored (``b3d`` is kept within the tilt limit, far from ``b1c``)."""
    s, c = sincos(psi_d)
    # b3d × b1c with b1c = (c, s, 0).
    n0, n1, n2 = -b3z * s, b3z * c, b3x * s - b3y * c
    inv = 1.0 / max(math.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-9)
    b20, b21, b22 = n0 * inv, n1 * inv, n2 * inv
    b10 = b21 * b3z - b22 * b3y
    b11 = b22 * b3x - b20 * b3z
    b12 = b20 * b3y - b21 * b3x
    return (b10, b20, b3x, b11, b21, b3y, b12, b22, b3z)


@inline
def geometric_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Geometric SE(3) tracking control (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    feedforward = g[G_FEEDFORWARD] != 0.0
    min_cos = g[G_MIN_COS]
    c = G_MODEL
    m = 1.0 / g[c + layout.C_INV_M]
    grav = g[c + layout.C_G]
    phi, dphi, theta, dtheta, psi, dpsi = x[0], x[1], x[2], x[3], x[4], x[5]
    r = rotation_zyx(phi, theta, psi)
    omega = body_rates(phi, theta, dphi, dtheta, dpsi)

    # Translational: the acceleration asked of the thrust, per unit mass, with gravity and the
    # nominal drag compensated (the plant's −f ż, −f ẋ, −f ẏ).
    kx, kx_z, kv, kv_z = g[G_KX], g[G_KX + 1], g[G_KV], g[G_KV + 1]
    a_x = -kx * (x[8] - ref[12]) - kv * (x[9] - ref[13]) + ref[14] + g[c + layout.C_F5] * x[9]
    a_y = -kx * (x[10] - ref[15]) - kv * (x[11] - ref[16]) + ref[17] + g[c + layout.C_F6] * x[11]
    a_z = (
        -kx_z * (x[6] - ref[9]) - kv_z * (x[7] - ref[10]) + ref[11] + g[c + layout.C_F4] * x[7]
        + grav
    )  # fmt: skip
    # Rotors cannot pull: the vertical part is floored; the tilt of the asked thrust is limited
    # by shortening its horizontal part (the vertical part, which holds the vehicle up, kept).
    a_z = max(a_z, g[G_MIN_U1] * grav)
    horizontal = math.sqrt(a_x * a_x + a_y * a_y)
    shrink = min(1.0, g[G_TAN_TILT] * a_z / max(horizontal, 1e-12))
    a_x *= shrink
    a_y *= shrink
    tilted = position and not literal
    if tilted:
        # Lee et al.: thrust along b3d = A/|A|, magnitude A·(R e3) (projected on the body axis).
        inv_norm = 1.0 / math.sqrt(a_x * a_x + a_y * a_y + a_z * a_z)
        rd = desired_rotation(a_x * inv_norm, a_y * inv_norm, a_z * inv_norm, ref[6])
        thrust = a_x * r[2] + a_y * r[5] + a_z * r[8]
    else:
        # Attitude reference from the reference's angles.
        rd = rotation_zyx(ref[0], ref[3], ref[6])
        # The vertical acceleration exactly, as the other laws' altitude channels.
        thrust = a_z / max(r[8], min_cos)
    if tilted and not feedforward:
        # Desired rates: the yaw reference's, about the earth's vertical (R_dᵀ e3 in the desired
        # frame); the tilt rate of b3d needs the reference's jerk and is neglected.
        ez_d = (rd[6], rd[7], rd[8])
        omega_d = (ref[7] * ez_d[0], ref[7] * ez_d[1], ref[7] * ez_d[2])
        domega_d = (ref[8] * ez_d[0], ref[8] * ez_d[1], ref[8] * ez_d[2])
    else:
        # The rates of the reference's attitude exactly: Ω_d = W η̇_d, Ω̇_d = W η̈_d + Ẇ η̇_d
        # (without a position loop: the attitude it tracks; with one and feed-forward: a path's
        # nominal attitude, whose angles the position loop replaces by its own).
        omega_d = body_rates(ref[0], ref[3], ref[1], ref[4], ref[7])
        domega_d = body_acceleration(ref[0], ref[3], ref[1], ref[4], ref[7], ref[2], ref[5], ref[8])
    u1 = max(m * thrust, g[G_MIN_U1] * m * grav)

    acc, _, _ = so3_acceleration(
        r, omega, rd, omega_d, domega_d, g[G_KR], g[G_KR + 1], g[G_KOMEGA], g[G_KOMEGA + 1]
    )
    # The plant's rotational equations solved for the inputs: on the rigid body, in body rates,
    # for Ω̇_c itself (the torque J Ω̇_c + Ω × JΩ + gyroscopic and drag terms); on the Euler
    # plant, whose equations are written in Euler angles, for the Euler accelerations that
    # realise Ω̇_c.
    rigid = g[G_RIGID_BODY]
    euler = euler_accelerations(phi, theta, dphi, dtheta, dpsi, acc[0], acc[1], acc[2], min_cos)
    w0 = on_plant(rigid, omega[0], dphi)
    w1 = on_plant(rigid, omega[1], dtheta)
    w2 = on_plant(rigid, omega[2], dpsi)
    v = drift_cancelled(
        on_plant(rigid, acc[0], euler[0]), on_plant(rigid, acc[1], euler[1]),
        on_plant(rigid, acc[2], euler[2]), w0, w1, w2, g, c,
    )  # fmt: skip
    u2, u3, u4 = rotational_inputs(v[0], v[1], v[2], w0, w1, u1, g, c)
    # Paper-literal model: the position loop sends the thrust direction itself.
    send = position and literal
    m_over_u1 = m / u1
    out_x = m_over_u1 * a_x if send else 0.0
    out_y = m_over_u1 * a_y if send else 0.0
    return (u1, u2, u3, u4, out_x, out_y), ZERO_MEMORY
