"""The rigid-body plant, compiled: Newton-Euler with a unit quaternion and lagged rotors.

State, 18 values (:data:`quadtrack.plants.RIGID_BODY_STATE_NAMES`)::

    (x, y, z, vx, vy, vz, qw, qx, qy, qz, p, q, r, Omega1 .. Omega4, psi_c)

position and velocity in the earth frame (z up) [m, m/s]; the attitude as the unit quaternion
``q`` that rotates body vectors into the earth frame (Hamilton convention, ZYX Euler angles
``R = Rz(psi) Ry(theta) Rx(phi)``); body rates ``(p, q, r)`` [rad/s]; the four rotor speeds
[rad/s]; and ``psi_c``, the yaw measured at the end of the last step, which only tells the
measurement which turn the yaw is on (the quaternion knows the yaw modulo 2 pi; within one step
the yaw turns by far less than pi).

Equations, with the vehicle coefficients of :func:`quadtrack.layout.coefficients`::

    m dv/dt = R (0, 0, U1) - m g e3 - diag(K5, K6, K4) l v - H   (earth frame)
    H       = S (k_d (v - (b3 . v) b3) + k_z (b3 . v) b3),   S = sum |Omega_i|
    dq/dt   = q (0, omega) / 2
    I domega/dt = tau - omega x (I omega) - omega x (0, 0, Jr Omega_r) - diag(K1, K2, K3) l omega
    dOmega_i/dt = (Omega_cmd,i - Omega_i) / tau_m

The torques come from the rotors in the paper's "+" layout: ``tau = (l U2, l U3, U4)`` with
``U1 = b sum(Omega_i^2)``, ``U2 = b (Omega4^2 - Omega2^2)``, ``U3 = b (Omega3^2 - Omega1^2)``,
``U4 = d (Omega1^2 - Omega2^2 + Omega3^2 - Omega4^2)``, and ``Omega_r = -Omega1 + Omega2 -
Omega3 + Omega4``. The drag on ``v = (vx, vy, vz)`` is the Euler model's: ``K5`` along x, ``K6``
along y, ``K4`` along z (:class:`quadtrack.params.QuadrotorParams`); ``v`` is the velocity
relative to the air (the wind). The rotational equations are the Euler model's with body rates
in place of Euler-angle rates: the two plants differ exactly by the kinematics the paper's
model omits, and by the rotor drag.

``H`` is the rotors' drag (the H-force, RotorPy's model; the Euler plant has none): each rotor
at speed ``Omega_i`` drags the air-relative velocity by ``k_d |Omega_i|`` in the rotor plane
(``b3`` is the body z axis, ``R e3``) and by ``k_z |Omega_i|`` along ``b3``, summed at the centre
of mass. The speeds are the realised ones: the rotor states with a lag, the (clipped) speeds
the command asks for without. RotorPy drags each hub's own airspeed ``v + omega x r_i`` and
applies the force at the hub; what that adds is left out here: a force ``omega x sum(Omega_i
r_i)`` and a moment ``-sum(Omega_i r_i) x ...``, both 0 while the rotors turn equally fast, and a
damping of the body rates, ``2 k_z Omega l^2`` on roll and pitch and ``4 k_d Omega l^2`` on yaw
[N m s/rad] (``docs/vehicles.md``).

With ``tau_m = 0`` the rotors follow the command instantly: the inputs are realised as on the
Euler plant (:func:`quadtrack.kernels.model.actuate`) and the rotor states are unused. With a
lag the inputs come from the rotor states, with ``b Omega |Omega|`` for ``b Omega^2`` (and so
on), so that a lagged rotor means what an instant one does: with limits, the commanded speeds
are clipped to ``[omega_min, omega_max]`` and the states stay inside; without, any command is
realised, as on the Euler plant, and a rotor asked for a negative square runs backwards
(a negative speed), where an instant one would apply the command as given.

The quaternion leaves the unit sphere by rounding and by the integrator's truncation error; the
engine maps every step's state back (:func:`settle`): the quaternion is divided by its norm (the
nearest unit quaternion), and ``psi_c`` is set to the measured, unwrapped yaw (it is constant
within a step: its derivative is 0).
"""

from __future__ import annotations

import math

import numpy as np

from quadtrack.codes import EULER_COS_FLOOR, EULER_SINGULAR
from quadtrack.kernels import entry, inline
from quadtrack.kernels.model import actuate, rotor_squares, vehicle_tuple
from quadtrack.kernels.trig import atan2
from quadtrack.layout import (
    C_A1,
    C_A2,
    C_A3,
    C_A4,
    C_A5,
    C_B,
    C_BX,
    C_BY,
    C_BZ,
    C_D,
    C_F1,
    C_F2,
    C_F3,
    C_F4,
    C_F5,
    C_F6,
    C_G,
    C_INV_M,
    C_INV_TAU,
    C_KD,
    C_KZ,
    C_LAG,
    C_LIMITED,
)

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@inline
def _third_row_and_cos_theta(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``(R32, R33, cos theta)`` of the attitude in ``y``: ``R32 = cos theta sin phi``,
    ``R33 = cos theta cos phi``."""
    qw, qx, qy, qz = y[6], y[7], y[8], y[9]
    r32 = 2.0 * (qy * qz + qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    return r32, r33, math.sqrt(r32 * r32 + r33 * r33)


@inline
def _signed_root(x):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``sign(x) sqrt(|x|)``: the rotor speed of a signed square."""
    r = math.sqrt(abs(x))
    return -r if x < 0.0 else r


@inline
def rotor_drag(v, b3, spin, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The rotors' drag (the H-force) per unit mass [m/s²], earth frame.

    ``-(k_d/m) S (v - (b3 . v) b3) - (k_z/m) S (b3 . v) b3`` with ``S`` the rotors' summed
    speed ``spin`` [rad/s], ``v`` the velocity relative to the air [m/s] and ``b3`` the body z
    axis in the earth frame: ``k_d`` drags the velocity's part in the rotor plane, ``k_z`` the
    part along the rotor axis (module docstring).
    """
    along = b3[0] * v[0] + b3[1] * v[1] + b3[2] * v[2]
    kd = c[C_KD] * spin
    kz = c[C_KZ] * spin
    return (
        kd * (v[0] - along * b3[0]) + kz * along * b3[0],
        kd * (v[1] - along * b3[1]) + kz * along * b3[1],
        kd * (v[2] - along * b3[2]) + kz * along * b3[2],
    )


@inline
def derivative(y, u, c, air):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Time derivative of the rigid-body state (module docstring), without disturbance.

    Parameters
    ----------
    y : tuple of 18 float
        State.
    u : tuple of 6 float
        Command ``(U1, U2, U3, U4, ...)`` [N, N, N, N m].
    c : tuple of float
        Vehicle coefficients (``c[C_LIMITED]``: rotor speeds clipped to
        ``[omega_min, omega_max]``).
    air : tuple of 3 float
        The air's velocity (the wind) in the earth frame [m/s]: the drag acts on the velocity
        relative to it.

    Returns
    -------
    tuple of 18 float
        ``dy/dt``.
    tuple of 8 float
        What the rotors realise: applied ``(U1, U2, U3, U4)`` and rotor speeds [rad/s].
    """
    cmd = actuate(u, c)
    # The lagged rotors' commanded speeds: with limits, the clipped ones `actuate` realises;
    # without, signed, so that unlimited rotors realise any command.
    if c[C_LIMITED] != 0.0:
        g1, g2, g3, g4 = cmd[4], cmd[5], cmd[6], cmd[7]
    else:
        q1, q2, q3, q4 = rotor_squares(u, c)
        g1, g2, g3, g4 = _signed_root(q1), _signed_root(q2), _signed_root(q3), _signed_root(q4)
    lag = c[C_LAG]
    instant = 1.0 - lag  # exact 0/1 weights: instant rotors or the rotor states
    w1, w2, w3, w4 = y[13], y[14], y[15], y[16]
    s1, s2, s3, s4 = w1 * abs(w1), w2 * abs(w2), w3 * abs(w3), w4 * abs(w4)
    b = c[C_B]
    u1 = lag * b * (s1 + s2 + s3 + s4) + instant * cmd[0]
    u2 = lag * b * (s4 - s2) + instant * cmd[1]
    u3 = lag * b * (s3 - s1) + instant * cmd[2]
    u4 = lag * c[C_D] * (s1 - s2 + s3 - s4) + instant * cmd[3]
    o1 = lag * w1 + instant * cmd[4]
    o2 = lag * w2 + instant * cmd[5]
    o3 = lag * w3 + instant * cmd[6]
    o4 = lag * w4 + instant * cmd[7]
    omega_r = -o1 + o2 - o3 + o4
    inv_tau = c[C_INV_TAU]  # 0 for instant rotors: the rotor states stay where they are

    qw, qx, qy, qz = y[6], y[7], y[8], y[9]
    p, q, r = y[10], y[11], y[12]
    thrust = u1 * c[C_INV_M]
    r13 = 2.0 * (qx * qz + qw * qy)
    r23 = 2.0 * (qy * qz - qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    v_air = (y[3] - air[0], y[4] - air[1], y[5] - air[2])
    spin = abs(o1) + abs(o2) + abs(o3) + abs(o4)  # a backwards rotor drags as a forward one
    h = rotor_drag(v_air, (r13, r23, r33), spin, c)
    # The Euler model's rotational equations with body rates; gyroscopic torque
    # -omega x (0, 0, Jr Omega_r) = (-Jr q Omega_r, Jr p Omega_r, 0).
    dp = c[C_A1] * q * r - c[C_A2] * q * omega_r + c[C_BX] * u2 - c[C_F1] * p
    dq = c[C_A3] * p * r + c[C_A4] * p * omega_r + c[C_BY] * u3 - c[C_F2] * q
    dr = c[C_A5] * p * q + c[C_BZ] * u4 - c[C_F3] * r
    f = (
        y[3], y[4], y[5],
        r13 * thrust - c[C_F5] * v_air[0] - h[0],
        r23 * thrust - c[C_F6] * v_air[1] - h[1],
        r33 * thrust - c[C_G] - c[C_F4] * v_air[2] - h[2],
        -0.5 * (qx * p + qy * q + qz * r),
        0.5 * (qw * p + qy * r - qz * q),
        0.5 * (qw * q + qz * p - qx * r),
        0.5 * (qw * r + qx * q - qy * p),
        dp, dq, dr,
        (g1 - w1) * inv_tau, (g2 - w2) * inv_tau,
        (g3 - w3) * inv_tau, (g4 - w4) * inv_tau,
        0.0,
    )  # fmt: skip
    return f, (u1, u2, u3, u4, o1, o2, o3, o4)


@inline
def disturb(f, d):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Add disturbance accelerations ``d = (phi, theta, psi, z, x, y)`` [rad/s², m/s²]: the
    angular ones to the body rates' derivatives, the linear ones to the earth-frame
    velocity's."""
    return (
        f[0], f[1], f[2], f[3] + d[4], f[4] + d[5], f[5] + d[3],
        f[6], f[7], f[8], f[9], f[10] + d[0], f[11] + d[1], f[12] + d[2],
        f[13], f[14], f[15], f[16], f[17],
    )  # fmt: skip


@inline
def measure(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The 12 states a controller sees, in eq. (5) order: ZYX Euler angles and their rates,
    position and velocity.

    ``theta`` is in [-pi/2, pi/2]; ``psi`` is on the turn ``psi_c`` tells. The Euler-angle
    rates ``dphi = p + (q sin phi + r cos phi) tan theta``, ``dtheta = q cos phi - r sin phi``,
    ``dpsi = (q sin phi + r cos phi) / cos theta`` are singular at ``theta = ±pi/2``; there
    ``cos theta`` is floored at :data:`~quadtrack.codes.EULER_COS_FLOOR` (and
    :func:`events` reports it), so the measurement stays finite.
    """
    qw, qx, qy, qz = y[6], y[7], y[8], y[9]
    p, q, r = y[10], y[11], y[12]
    r32, r33, c_theta = _third_row_and_cos_theta(y)
    r31 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qy * qy + qz * qz)
    inv_c = 1.0 / max(c_theta, EULER_COS_FLOOR)
    phi = atan2(r32, r33)
    theta = atan2(-r31, c_theta)  # = asin(-R31), and well conditioned near ±90 deg too
    wrapped = atan2(r21, r11)
    psi = wrapped + _TWO_PI * np.floor((y[17] - wrapped) * _INV_TWO_PI + 0.5)
    s_phi = r32 * inv_c
    c_phi = r33 * inv_c
    turn = q * s_phi + r * c_phi
    return (
        phi, p + turn * (-r31) * inv_c,
        theta, q * c_phi - r * s_phi,
        psi, turn * inv_c,
        y[2], y[5], y[0], y[3], y[1], y[4],
    )  # fmt: skip


@inline
def settle(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The state after a step mapped back onto its manifold, and what it measures: the
    quaternion normalised, and ``psi_c`` set to the yaw it measures (which that does not
    change)."""
    qw, qx, qy, qz = y[6], y[7], y[8], y[9]
    k = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    x = (
        y[0], y[1], y[2], y[3], y[4], y[5], qw * k, qx * k, qy * k, qz * k,
        y[10], y[11], y[12], y[13], y[14], y[15], y[16], y[17],
    )  # fmt: skip
    ym = measure(x)
    return (*x[:17], ym[4]), ym


@inline
def rest(y, ym, height):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The state ``y`` (``z`` at 2, ``vz`` at 5) and its measurement ``ym`` (eq. 5 order:
    ``z`` at 6, ``dz`` at 7) on the ground at ``height`` where they are below it."""
    below = y[2] < height
    z = height if below else y[2]
    vz = max(y[5], 0.0) if below else y[5]
    x = (
        y[0], y[1], z, y[3], y[4], vz, y[6], y[7], y[8],
        y[9], y[10], y[11], y[12], y[13], y[14], y[15], y[16], y[17],
    )  # fmt: skip
    m = (ym[0], ym[1], ym[2], ym[3], ym[4], ym[5], z, vz, ym[8], ym[9], ym[10], ym[11])
    return x, m


@inline
def events(y):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:data:`~quadtrack.codes.EULER_SINGULAR` where the Euler-angle rates are singular
    (``cos theta`` below the floor), else 0."""
    return EULER_SINGULAR if _third_row_and_cos_theta(y)[2] < EULER_COS_FLOOR else 0


@entry
def derivative_rows(plant, states, commands, coef, air, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``out[n] = plant(states[n], commands[n], air[n])``: the rigid body's derivative, row by
    row."""
    c = vehicle_tuple(coef)
    for n in range(states.shape[0]):
        s = states[n]
        v = commands[n]
        y = (
            s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8],
            s[9], s[10], s[11], s[12], s[13], s[14], s[15], s[16], s[17],
        )  # fmt: skip
        f, _ = plant(y, (v[0], v[1], v[2], v[3], 0.0, 0.0), c, (air[n, 0], air[n, 1], air[n, 2]))
        for i in range(18):
            out[n, i] = f[i]


@entry
def measure_rows(states, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``out[n] = measure(states[n])``."""
    for n in range(states.shape[0]):
        s = states[n]
        y = (
            s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8],
            s[9], s[10], s[11], s[12], s[13], s[14], s[15], s[16], s[17],
        )  # fmt: skip
        m = measure(y)
        for i in range(12):
            out[n, i] = m[i]
