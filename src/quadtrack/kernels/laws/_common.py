"""Compiled helpers shared by the control laws (switching functions, tilt inversion, rotors,
Euler-angle kinematics and the rotational inputs on either plant)."""

from __future__ import annotations

import math

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.trig import asin, sincos


@inline
def switch(s, width, use_sign):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``sign(s)`` if ``use_sign`` else ``sat(s / width)`` (the boundary-layer saturation)."""
    # Multiply by the reciprocal: it is loop-invariant, so the compiled loop divides once.
    ratio = s * (1.0 / width)
    sat = min(max(ratio, -1.0), 1.0)
    sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    return sgn if use_sign else sat


@inline
def tilt_from_direction(u_x, u_y, psi, sin_max_tilt, min_cos):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Roll and pitch that point the thrust along ``(u_x, u_y)`` at yaw ``psi``.

    From ``u_x = cφ sθ cψ + sφ sψ`` and ``u_y = cφ sθ sψ − sφ cψ``:
    ``φ_d = asin(u_x sψ − u_y cψ)``, ``θ_d = asin((u_x cψ + u_y sψ) / cφ_d)``. Both arguments are
    clipped to ``±sin(max tilt)`` and ``cos φ_d`` is floored at ``min_cos``, so the result is
    always finite.
    """
    s_psi, c_psi = sincos(psi)
    a = min(max(u_x * s_psi - u_y * c_psi, -sin_max_tilt), sin_max_tilt)
    phi_d = asin(a)
    cos_phi_d = max(math.sqrt(1.0 - a * a), min_cos)
    b = min(max((u_x * c_psi + u_y * s_psi) / cos_phi_d, -sin_max_tilt), sin_max_tilt)
    return phi_d, asin(b)


@inline
def attitude_reference(u_x, u_y, psi, ref, from_position, feedforward, sin_max_tilt, min_cos):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Desired roll and pitch with their rates and accelerations.

    From the position loop (:func:`tilt_from_direction`) when ``from_position``, else the
    reference's roll and pitch channels. With a position loop the rates and accelerations are
    the reference's (the nominal attitude of a path, :mod:`quadtrack.flatness`) when
    ``feedforward``, else zero (the paper's assumption: the attitude loop is much faster).
    The angles themselves always come from the position loop, which closes the loop on the
    position error; only their derivatives are fed forward.
    """
    phi_c, theta_c = tilt_from_direction(u_x, u_y, psi, sin_max_tilt, min_cos)
    if from_position:
        if feedforward:
            return phi_c, ref[1], ref[2], theta_c, ref[4], ref[5]
        return phi_c, 0.0, 0.0, theta_c, 0.0, 0.0
    return ref[0], ref[1], ref[2], ref[3], ref[4], ref[5]


@inline
def thrust_and_direction(acc_z, acc_x, acc_y, phi, theta, g, c, min_cos, min_u1):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The cascade laws' common step from the translational accelerations they ask for to U1
    and the thrust direction.

    ``acc_z`` is what ``cφ cθ U1/m`` must give (gravity and drag included), ``acc_x``,
    ``acc_y`` what ``u_x U1/m``, ``u_y U1/m`` must give [m/s²]; ``g[c:]`` is the nominal
    vehicle. ``cφ cθ`` is floored at ``min_cos`` (the tilt at which U1 would blow up), and
    U1 at ``min_u1 m g``: rotors cannot pull, and ``u_x``, ``u_y`` divide by the same U1.
    Returns ``(U1 [N], u_x, u_y)``.
    """
    m = 1.0 / g[c + layout.C_INV_M]
    _, c_phi = sincos(phi)
    _, c_theta = sincos(theta)
    tilt = max(c_phi * c_theta, min_cos)
    u1 = max(m * acc_z / tilt, min_u1 * m * g[c + layout.C_G])
    m_over_u1 = m / u1
    return u1, m_over_u1 * acc_x, m_over_u1 * acc_y


@inline
def residual_rotor_speed(u1, u2, u3, u4, inv_b, inv_d):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``Ω_r = −Ω1 + Ω2 − Ω3 + Ω4`` [rad/s] of a command, through the nominal mixer."""
    front_rear = 0.5 * (u1 * inv_b + u4 * inv_d)
    left_right = 0.5 * (u1 * inv_b - u4 * inv_d)
    w1 = max(0.5 * (front_rear - u3 * inv_b), 0.0)
    w3 = max(0.5 * (front_rear + u3 * inv_b), 0.0)
    w2 = max(0.5 * (left_right - u2 * inv_b), 0.0)
    w4 = max(0.5 * (left_right + u2 * inv_b), 0.0)
    return -math.sqrt(w1) + math.sqrt(w2) - math.sqrt(w3) + math.sqrt(w4)


@inline
def roll_pitch_inputs(v_phi, v_theta, u1, u4, dphi, dtheta, g, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """U2, U3 from the desired roll and pitch accelerations, with gyroscopic compensation.

    ``v_phi``, ``v_theta`` are the accelerations the laws want from the inputs, before the
    rotors' gyroscopic torque; ``g[c:]`` is the nominal vehicle's coefficient vector.
    ``Omega_r`` is taken from the command without the compensation (one refinement; the term
    is small: Jr/Ix * rate * Omega_r), then ``(Jr/Ix) dtheta Omega_r`` and
    ``-(Jr/Iy) dphi Omega_r`` are cancelled.
    """
    # Reciprocals of gain constants: loop-invariant, so the compiled loop divides once.
    inv_bx = 1.0 / g[c + layout.C_BX]
    inv_by = 1.0 / g[c + layout.C_BY]
    omega_r = residual_rotor_speed(
        u1, v_phi * inv_bx, v_theta * inv_by, u4, g[c + layout.C_INV_B], g[c + layout.C_INV_D]
    )
    u2 = (v_phi + g[c + layout.C_A2] * dtheta * omega_r) * inv_bx
    u3 = (v_theta - g[c + layout.C_A4] * dphi * omega_r) * inv_by
    return u2, u3


@inline
def body_rates(phi, theta, dphi, dtheta, dpsi):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``Ω = W(φ, θ) η̇`` [rad/s]: the body rates of ``R(φ, θ, ψ)`` moving at Euler rates ``η̇``,
    the ones with ``Ṙ = R [Ω]×`` exactly."""
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    return dphi - st * dpsi, cf * dtheta + sf * ct * dpsi, -sf * dtheta + cf * ct * dpsi


@inline
def body_acceleration(phi, theta, dphi, dtheta, dpsi, ddphi, ddtheta, ddpsi):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``Ω̇ = W(φ, θ) η̈ + Ẇ η̇`` [rad/s²]: the body angular acceleration of Euler angles moving
    at rates ``η̇`` with accelerations ``η̈`` (the time derivative of :func:`body_rates`)."""
    sf, cf = sincos(phi)
    st, ct = sincos(theta)
    return (
        ddphi - st * ddpsi - ct * dtheta * dpsi,
        cf * ddtheta + sf * ct * ddpsi - sf * dphi * dtheta
        + (cf * ct * dphi - sf * st * dtheta) * dpsi,
        -sf * ddtheta + cf * ct * ddpsi - cf * dphi * dtheta
        - (sf * ct * dphi + cf * st * dtheta) * dpsi,
    )  # fmt: skip


@inline
def drift_cancelled(acc0, acc1, acc2, w0, w1, w2, g, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The accelerations the inputs must give, ``bx U2``, ``by U3``, ``bz U4`` before the
    gyroscopic term, for the angular accelerations ``acc`` at the angular rates ``w``.

    The nominal rotational equations ``ẇ0 = a1 w1 w2 − a2 w1 Ω_r + bx U2 − f1 w0``,
    ``ẇ1 = a3 w0 w2 + a4 w0 Ω_r + by U3 − f2 w1``, ``ẇ2 = a5 w0 w1 + bz U4 − f3 w2`` with their
    drift moved to the other side. They are the Euler plant's with ``w = η̇``, ``acc = η̈``, and
    the rigid body's with body rates, ``w = Ω``, ``acc = Ω̇``: there they are
    ``J Ω̇ = τ − Ω × JΩ − Ω × (0, 0, Jr Ω_r) − drag`` divided by ``J``, so that the inputs
    (:func:`rotational_inputs`) are the torque ``τ = J Ω̇ + Ω × JΩ + Ω × (0, 0, Jr Ω_r) + drag``.
    """
    return (
        acc0 - g[c + layout.C_A1] * w1 * w2 + g[c + layout.C_F1] * w0,
        acc1 - g[c + layout.C_A3] * w0 * w2 + g[c + layout.C_F2] * w1,
        acc2 - g[c + layout.C_A5] * w0 * w1 + g[c + layout.C_F3] * w2,
    )


@inline
def rotational_inputs(v0, v1, v2, w0, w1, u1, g, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """U2, U3, U4 from the accelerations ``v`` of :func:`drift_cancelled` at the rates ``w``,
    the rotors' gyroscopic term added by :func:`roll_pitch_inputs`."""
    # Reciprocal of a gain constant: hoisted out of the compiled loop.
    u4 = v2 * (1.0 / g[c + layout.C_BZ])
    u2, u3 = roll_pitch_inputs(v0, v1, u1, u4, w0, w1, g, c)
    return u2, u3, u4


@inline
def on_plant(rigid, on_rigid_body, on_euler):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``on_rigid_body`` where ``rigid`` is 1.0, ``on_euler`` where it is 0.0: the law's plant
    flag. Weights of exactly 0 and 1 round nothing, so either value comes through unchanged;
    a branch instead would split the law into blocks, within which alone LLVM fuses
    multiply-adds (``fastmath`` contract), and the Euler plant's results would move in their
    last bits. Both values must be finite (``0 · inf`` is NaN)."""
    return rigid * on_rigid_body + (1.0 - rigid) * on_euler


@inline
def rotational_inputs_on_plant(rigid, v, acc, x, u1, g, c):  # type: ignore[no-untyped-def]  # pragma: no cover
    """U2, U3, U4 on either plant from the Euler angles' accelerations a law asks for.

    ``v`` are the accelerations the inputs must give on the Euler plant (the law's
    ``η̈_c`` with the Euler model's terms cancelled), ``acc`` the ``η̈_c`` themselves. On the
    rigid body, whose equations are in body rates, ``η̈_c`` is realised exactly by
    ``Ω̇ = W η̈_c + Ẇ η̇`` (:func:`body_acceleration`) with the body-rate drift cancelled;
    ``rigid`` (exactly 0 or 1) picks the plant (:func:`on_plant`).
    """
    omega = body_rates(x[0], x[2], x[1], x[3], x[5])
    body_acc = body_acceleration(x[0], x[2], x[1], x[3], x[5], acc[0], acc[1], acc[2])
    body = drift_cancelled(
        body_acc[0], body_acc[1], body_acc[2], omega[0], omega[1], omega[2], g, c
    )
    return rotational_inputs(
        on_plant(rigid, body[0], v[0]), on_plant(rigid, body[1], v[1]),
        on_plant(rigid, body[2], v[2]), on_plant(rigid, omega[0], x[1]),
        on_plant(rigid, omega[1], x[3]), u1, g, c,
    )  # fmt: skip


@inline
def super_twisting(s, v, k1, k2):  # type: ignore[no-untyped-def]  # pragma: no cover
    """One channel of the super-twisting algorithm: ``w = −k1 |s|^½ sign(s) + v``, ``v̇ = −k2 sign(s)``.

    Returns ``(w, v̇)``: the continuous part of the reaching law and the rate of its integral
    state ``v`` (controller memory). ``w`` is continuous in ``s`` (``|s|^½`` vanishes at 0);
    only ``v̇`` is discontinuous, and the engine integrates it, so the command has no jumps.
    Gain conditions: ``docs/derivations/sta-smc.md``.
    """
    sgn = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    return -k1 * math.sqrt(abs(s)) * sgn + v, -k2 * sgn


@inline
def ntsmc_acceleration(e, de, beta, power, k, lam, width, use_sign):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Error acceleration ``ë`` the nonsingular terminal sliding mode asks for, and ``s``.

    ``s = e + β |ė|^r sign(ė)`` with ``r = p/q`` in (1, 2), and
    ``ë = −|ė|^(2−r) sign(ė) / (β r) − k switch(s) − λ s``, which makes
    ``ṡ = β r |ė|^(r−1) (−k switch(s) − λ s)``. ``2 − r > 0``: the law is finite (and
    continuous) at ``ė = 0``, unlike the terminal surface ``ė + β |e|^(q/p) sign(e)`` whose
    law contains ``|e|^(q/p − 1) ė``. Derivation: ``docs/derivations/ntsmc.md``.
    """
    mag = abs(de)
    sgn = 1.0 if de > 0.0 else (-1.0 if de < 0.0 else 0.0)
    s = e + beta * mag**power * sgn
    acc = (
        -(mag ** (2.0 - power)) * sgn * (1.0 / (beta * power))
        - k * switch(s, width, use_sign)
        - lam * s
    )
    return acc, s
