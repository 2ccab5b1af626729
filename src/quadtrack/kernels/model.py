"""The quadrotor model of :mod:`quadtrack.dynamics`, compiled: mixer, rotors, state derivative.

The vehicle arrives as the coefficient tuple of :func:`quadtrack.layout.coefficients`. The
model variant is a compile-time choice: each variant is a function of its own
(:data:`DERIVATIVES`). Whether the rotors are limited is the vehicle's ``C_LIMITED`` flag, read
at run time: one branch per lane and step (if-converted to a select where LLVM vectorises the
lanes), where a compile-time choice doubled the loops a command compiles.
"""

from __future__ import annotations

import math

from quadtrack.kernels import entry, inline
from quadtrack.kernels.trig import sincos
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
    C_INV_B,
    C_INV_D,
    C_INV_M,
    C_LIMITED,
    C_WMAX,
    C_WMIN,
)


@inline
def rotor_squares(u, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Squared rotor speeds ``(W1 .. W4)`` [rad²/s²] a command asks for, before any limit.

    The mixer ``U1 = b sum(W)``, ``U2 = b (W4 - W2)``, ``U3 = b (W3 - W1)``,
    ``U4 = d (W1 - W2 + W3 - W4)`` inverted; ``u`` is ``(U1, U2, U3, U4, ...)`` [N, N, N, N m]
    and ``c`` the vehicle coefficients.
    """
    u1 = u[0] * c[C_INV_B]
    u4 = u[3] * c[C_INV_D]
    front_rear = 0.5 * (u1 + u4)  # W1 + W3
    left_right = 0.5 * (u1 - u4)  # W2 + W4
    return (
        0.5 * (front_rear - u[2] * c[C_INV_B]),
        0.5 * (left_right - u[1] * c[C_INV_B]),
        0.5 * (front_rear + u[2] * c[C_INV_B]),
        0.5 * (left_right + u[1] * c[C_INV_B]),
    )


@inline
def rotor_limit_exceeded(u, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Whether a command needs a squared rotor speed outside ``[c[C_WMIN], c[C_WMAX]]``.

    Without rotor limits the range is ``[0, inf)``: a negative square is a rotor that would have
    to pull. A relative tolerance of 1e-9 of the total keeps rounding in the mixer from flagging
    a command that sits exactly on a limit.
    """
    w1, w2, w3, w4 = rotor_squares(u, c)
    tol = 1e-9 * (abs(w1) + abs(w2) + abs(w3) + abs(w4))
    low = min(min(w1, w2), min(w3, w4)) < c[C_WMIN] - tol
    high = max(max(w1, w2), max(w3, w4)) > c[C_WMAX] + tol
    return low or high


@inline
def actuate(u, c):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Realise a command through the four rotors.

    Parameters
    ----------
    u : tuple of float, length >= 4
        Commanded ``(U1, U2, U3, U4, ...)`` [N, N, N, N m].
    c : tuple of float
        Vehicle coefficients; ``c[C_LIMITED]`` says whether the rotors are limited to
        ``[omega_min, omega_max]``.

    Returns
    -------
    tuple of 8 float
        Applied ``(U1, U2, U3, U4)`` and rotor speeds ``(Omega1 .. Omega4)`` [rad/s]. The mixer
        is inverted (:func:`rotor_squares`) and the squares clipped to the rotors' range
        (``[0, inf)`` without limits) for the speeds. With limits the applied inputs are
        recomputed from the clipped squares; without, the command is applied as given.
    """
    w1, w2, w3, w4 = rotor_squares(u, c)
    lo = c[C_WMIN]
    hi = c[C_WMAX]
    w1 = min(max(w1, lo), hi)
    w2 = min(max(w2, lo), hi)
    w3 = min(max(w3, lo), hi)
    w4 = min(max(w4, lo), hi)
    if c[C_LIMITED] != 0.0:
        b = c[C_B]
        d = c[C_D]
        applied = (b * (w1 + w2 + w3 + w4), b * (w4 - w2), b * (w3 - w1), d * (w1 - w2 + w3 - w4))
    else:
        applied = (u[0], u[1], u[2], u[3])
    # math.sqrt lowers to the llvm.sqrt intrinsic (vectorisable); np.sqrt to a libm call.
    return (*applied, math.sqrt(w1), math.sqrt(w2), math.sqrt(w3), math.sqrt(w4))


@inline
def derivative(x, u, c, air, literal):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Time derivative of the state (eq. 3 corrected), without external disturbance.

    Parameters
    ----------
    x : tuple of 12 float
        State in eq. (5) order.
    u : tuple of 6 float
        Command ``(U1, U2, U3, U4, u_x, u_y)``; ``u_x, u_y`` are read only by the literal model.
    c : tuple of float
        Vehicle coefficients.
    air : tuple of 3 float
        The air's velocity (the wind) ``(x, y, z)`` in the earth frame [m/s]: the translational
        drag acts on the velocity relative to it.
    literal : bool
        Compile-time constant: the paper-literal variant.

    Returns
    -------
    tuple of 12 float
        ``dX/dt``.
    tuple of 8 float
        What :func:`actuate` realised: applied inputs and rotor speeds.
    """
    a = actuate(u, c)
    u1, u2, u3, u4 = a[0], a[1], a[2], a[3]
    omega_r = -a[4] + a[5] - a[6] + a[7]
    dphi, dtheta, dpsi = x[1], x[3], x[5]
    s_phi, c_phi = sincos(x[0])
    s_theta, c_theta = sincos(x[2])
    s_psi, c_psi = sincos(x[4])
    # Gyroscopic torque -omega x (0, 0, Jr Omega_r): -Jr q Omega_r on roll, +Jr p Omega_r on pitch.
    ddphi = c[C_A1] * dtheta * dpsi - c[C_A2] * dtheta * omega_r + c[C_BX] * u2 - c[C_F1] * dphi
    ddtheta = c[C_A3] * dphi * dpsi + c[C_A4] * dphi * omega_r + c[C_BY] * u3 - c[C_F2] * dtheta
    ddpsi = c[C_A5] * dphi * dtheta + c[C_BZ] * u4 - c[C_F3] * dpsi
    thrust = u1 * c[C_INV_M]
    if literal:
        dir_x = u[4]
        dir_y = u[5]
    else:
        dir_x = c_phi * s_theta * c_psi + s_phi * s_psi
        dir_y = c_phi * s_theta * s_psi - s_phi * c_psi
    ddz = c_phi * c_theta * thrust - c[C_G] - c[C_F4] * (x[7] - air[2])
    ddx = dir_x * thrust - c[C_F5] * (x[9] - air[0])
    ddy = dir_y * thrust - c[C_F6] * (x[11] - air[1])
    return (x[1], ddphi, x[3], ddtheta, x[5], ddpsi, x[7], ddz, x[9], ddx, x[11], ddy), a


# The two Euler plants: the variant fixed at compile time.
@inline
def coupled(x, u, c, air):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`derivative` of the coupled model."""
    return derivative(x, u, c, air, False)


@inline
def literal(x, u, c, air):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`derivative` of the paper-literal model."""
    return derivative(x, u, c, air, True)


DERIVATIVES = {"coupled": coupled, "paper-literal": literal}


@inline
def vehicle_tuple(a):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The first 27 entries of ``a`` (one vehicle's coefficients) as a tuple."""
    return (
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11],
        a[12], a[13], a[14], a[15], a[16], a[17], a[18], a[19], a[20], a[21], a[22], a[23],
        a[24], a[25], a[26],
    )  # fmt: skip


@entry
def derivative_rows(plant, states, commands, coef, disturbance, air, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``out[n] = plant(states[n], commands[n], air[n]) + disturbance[n]`` on the acceleration
    rows."""
    c = vehicle_tuple(coef)
    for n in range(states.shape[0]):
        s = states[n]
        v = commands[n]
        x = (s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11])
        wind = (air[n, 0], air[n, 1], air[n, 2])
        d, _ = plant(x, (v[0], v[1], v[2], v[3], v[4], v[5]), c, wind)
        for i in range(12):
            out[n, i] = d[i]
        for k in range(6):
            out[n, 2 * k + 1] += disturbance[n, k]


@entry
def actuate_rows(commands, coef, out):  # type: ignore[no-untyped-def]  # pragma: no cover
    """``out[n] = actuate(commands[n])``: applied inputs and rotor speeds."""
    c = vehicle_tuple(coef)
    for n in range(commands.shape[0]):
        v = commands[n]
        a = actuate((v[0], v[1], v[2], v[3]), c)
        for i in range(8):
            out[n, i] = a[i]
