"""The quadrotor model of the paper (eq. 3), with its typos corrected (``docs/paper-errata.md``).

State, in the paper's eq. (5) order, in the earth frame with z up::

    X = [phi, dphi, theta, dtheta, psi, dpsi, z, dz, x, dx, y, dy]   (rad, rad/s, m, m/s)

Inputs ``U = [U1, U2, U3, U4]``: total thrust U1 [N], the roll and pitch "inputs" U2, U3 [N]
(torques divided by the arm length ``l``) and the yaw torque U4 [N m]. In the ``paper-literal``
variant two more inputs ``u_x, u_y`` [-] replace the attitude-dependent thrust directions of
the x and y equations (the eq. 6 reading in which the controller supplies them directly).

The compiled model (:mod:`quadtrack.kernels.model`) takes the vehicle as a flat tuple of
derived coefficients (:func:`coefficients`) so that one compiled function serves the single-run
and batched engines, and the hot loop multiplies instead of dividing. This module imports
numba only when one of its functions evaluates the model.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from quadtrack.errors import ConfigurationError
from quadtrack.layout import (
    C_A1,
    C_A2,
    C_A3,
    C_A4,
    C_A5,
    C_BX,
    C_BY,
    C_BZ,
    C_F1,
    C_F2,
    C_F3,
    C_F4,
    C_F5,
    C_F6,
    coefficients,
)
from quadtrack.params import QuadrotorParams

Variant = Literal["coupled", "paper-literal"]
VARIANTS: tuple[str, ...] = ("coupled", "paper-literal")

STATE_NAMES = ("phi", "dphi", "theta", "dtheta", "psi", "dpsi", "z", "dz", "x", "dx", "y", "dy")
N_STATES = 12
N_INPUTS = 4
N_COMMANDS = 6  # U1..U4 plus u_x, u_y of the paper-literal variant


def check_variant(variant: str) -> None:
    """Refuse a model variant name that is not one of :data:`VARIANTS`."""
    if variant not in VARIANTS:
        raise ConfigurationError(
            f"unknown model variant {variant!r}; allowed: {', '.join(VARIANTS)}"
        )


def _as_rows(name: str, array: object, width: int | tuple[int, ...]) -> np.ndarray:
    values = np.asarray(array, dtype=float)
    widths = (width,) if isinstance(width, int) else width
    if values.ndim == 0 or values.shape[-1] not in widths:
        allowed = " or ".join(str(w) for w in widths)
        raise ConfigurationError(
            f"{name} must have shape (..., {allowed}), got shape {values.shape}"
        )
    return values


def _commands(inputs: np.ndarray, variant: str) -> np.ndarray:
    """Pad (..., 4) inputs to the 6-wide command; the literal variant needs all six."""
    if variant == "paper-literal" and inputs.shape[-1] != N_COMMANDS:
        raise ConfigurationError(
            "inputs must have shape (..., 6) = (U1, U2, U3, U4, u_x, u_y) for the "
            f"paper-literal variant, got shape {inputs.shape}"
        )
    if inputs.shape[-1] == N_COMMANDS:
        return inputs
    pad = np.zeros((*inputs.shape[:-1], N_COMMANDS - N_INPUTS))
    return np.concatenate([inputs, pad], axis=-1)


def derivatives(
    state: object,
    inputs: object,
    params: QuadrotorParams,
    disturbance: object | None = None,
    *,
    variant: str = "coupled",
    wind: object | None = None,
) -> np.ndarray:
    """Evaluate the model's state derivative ``dX/dt = f(X, U)``.

    Parameters
    ----------
    state : array_like, shape (12,) or (..., 12)
        State in eq. (5) order [rad, rad/s, m, m/s].
    inputs : array_like, shape (4,) or (..., 4); (..., 6) for ``paper-literal``
        ``(U1, U2, U3, U4[, u_x, u_y])`` [N, N, N, N m, -, -]. ``Omega_r`` is computed inside
        from these through the mixer.
    params : QuadrotorParams
        The vehicle.
    disturbance : array_like, shape (6,) or (..., 6), optional
        Additive accelerations on the (phi, theta, psi, z, x, y) channels
        [rad/s^2, rad/s^2, rad/s^2, m/s^2, m/s^2, m/s^2].
    variant : {"coupled", "paper-literal"}
        Model variant.
    wind : array_like, shape (3,) or (..., 3), optional
        The air's velocity ``(x, y, z)`` in the earth frame [m/s]: the translational drag acts
        on the velocity relative to it. Default: still air.

    Returns
    -------
    ndarray, shape broadcast(state, inputs, disturbance, wind)[:-1] + (12,)
    """
    check_variant(variant)
    x = _as_rows("state", state, N_STATES)
    u = _commands(_as_rows("inputs", inputs, (N_INPUTS, N_COMMANDS)), variant)
    dist = np.zeros(6) if disturbance is None else _as_rows("disturbance", disturbance, 6)
    air = np.zeros(3) if wind is None else _as_rows("wind", wind, 3)
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1], dist.shape[:-1], air.shape[:-1])
    xs = np.ascontiguousarray(np.broadcast_to(x, (*lead, N_STATES)).reshape(-1, N_STATES))
    us = np.ascontiguousarray(np.broadcast_to(u, (*lead, N_COMMANDS)).reshape(-1, N_COMMANDS))
    ds = np.ascontiguousarray(np.broadcast_to(dist, (*lead, 6)).reshape(-1, 6))
    ws = np.ascontiguousarray(np.broadcast_to(air, (*lead, 3)).reshape(-1, 3))
    out = np.empty_like(xs)
    from quadtrack.kernels import model

    plant = model.DERIVATIVES[variant]
    model.derivative_rows(plant, xs, us, coefficients(params), ds, ws, out)
    return out.reshape((*lead, N_STATES))


def mix(inputs: object, params: QuadrotorParams) -> np.ndarray:
    """Rotor speeds that realise ``inputs`` (inverse of the mixer).

    Parameters
    ----------
    inputs : array_like, shape (4,) or (..., 4)
        ``(U1, U2, U3, U4)`` [N, N, N, N m].
    params : QuadrotorParams
        The vehicle; with rotor limits set, the speeds are clipped to them.

    Returns
    -------
    ndarray, shape (..., 4)
        ``(Omega1, Omega2, Omega3, Omega4)`` [rad/s]. A negative squared speed (an infeasible
        command) gives 0.
    """
    u = _as_rows("inputs", inputs, N_INPUTS)
    rows = np.ascontiguousarray(u.reshape(-1, N_INPUTS))
    out = np.empty((rows.shape[0], 8))
    from quadtrack.kernels import model

    model.actuate_rows(rows, coefficients(params), out)
    return out[:, 4:].reshape(u.shape)


def unmix(rotor_speeds: object, params: QuadrotorParams) -> np.ndarray:
    """Inputs produced by given rotor speeds (the mixer, eq. 4 corrected).

    Parameters
    ----------
    rotor_speeds : array_like, shape (4,) or (..., 4)
        ``(Omega1 .. Omega4)`` [rad/s].
    params : QuadrotorParams
        The vehicle (``b``, ``d``).

    Returns
    -------
    ndarray, shape (..., 4)
        ``(U1, U2, U3, U4)`` [N, N, N, N m].
    """
    w = _as_rows("rotor_speeds", rotor_speeds, 4) ** 2
    w1, w2, w3, w4 = w[..., 0], w[..., 1], w[..., 2], w[..., 3]
    return np.stack(
        [
            params.b * (w1 + w2 + w3 + w4),
            params.b * (w4 - w2),
            params.b * (w3 - w1),
            params.d * (w1 - w2 + w3 - w4),
        ],
        axis=-1,
    )


def hover_inputs(params: QuadrotorParams, variant: str = "coupled") -> np.ndarray:
    """Inputs that hold the vehicle still: ``U1 = m g``, all others 0 (length 4, or 6 literal)."""
    check_variant(variant)
    n = N_COMMANDS if variant == "paper-literal" else N_INPUTS
    u = np.zeros(n)
    u[0] = params.m * params.g
    return u


def _rotor_speed_sum(commands: np.ndarray, params: QuadrotorParams) -> tuple[float, np.ndarray]:
    """The signed rotor-speed sum ``Omega_r`` the gyroscopic terms read, and its gradient.

    The rotor squares are ``W = M^-1 U`` (the mixer inverted) and
    ``Omega_r = sum(sign_i sqrt(W_i))`` with signs ``(-, +, -, +)``.

    Parameters
    ----------
    commands : ndarray, shape (>= 4,)
        Operating inputs; ``U1..U4`` [N, N, N, N m] are read.
    params : QuadrotorParams
        The vehicle (``b``, ``d``).

    Returns
    -------
    omega_r : float
        ``Omega_r`` [rad/s].
    domega_du : ndarray, shape (4,)
        ``dOmega_r/dU``; a rotor whose squared speed is not positive contributes nothing.
    """
    inv_b, inv_d = 1.0 / params.b, 1.0 / params.d
    dw_du = 0.5 * np.array(
        [
            [0.5 * inv_b, 0.0, -inv_b, 0.5 * inv_d],
            [0.5 * inv_b, -inv_b, 0.0, -0.5 * inv_d],
            [0.5 * inv_b, 0.0, inv_b, 0.5 * inv_d],
            [0.5 * inv_b, inv_b, 0.0, -0.5 * inv_d],
        ]
    )
    w = dw_du @ commands[:4]
    signs = np.array([-1.0, 1.0, -1.0, 1.0])
    positive = w > 0.0
    omega_r = float(np.sum(signs * np.sqrt(np.where(positive, w, 0.0))))
    half_inv_sqrt = np.where(positive, 0.5 / np.sqrt(np.where(positive, w, 1.0)), 0.0)
    return omega_r, (signs * half_inv_sqrt) @ dw_du


def _rotation_rows(
    a: np.ndarray,
    b: np.ndarray,
    x: np.ndarray,
    c: np.ndarray,
    omega_r: float,
    domega_du: np.ndarray,
) -> None:
    """Fill the rows of the angular accelerations (1, 3, 5) of ``A`` and ``B`` in place.

    Parameters
    ----------
    a, b : ndarray, shape (12, 12) and (12, n_commands)
        The Jacobians being built.
    x : ndarray, shape (12,)
        Operating state.
    c : tuple of float
        The vehicle's coefficients (:func:`quadtrack.layout.coefficients`).
    omega_r : float
        Signed rotor-speed sum [rad/s] (:func:`_rotor_speed_sum`).
    domega_du : ndarray, shape (4,)
        Its gradient in ``U1..U4``.
    """
    p_rate, q_rate, r_rate = x[1], x[3], x[5]
    # Roll: a1 q r - a2 q Omega_r + bx U2 - f1 p.
    a[1, 1] = -c[C_F1]
    a[1, 3] = c[C_A1] * r_rate - c[C_A2] * omega_r
    a[1, 5] = c[C_A1] * q_rate
    b[1, :4] = -c[C_A2] * q_rate * domega_du
    b[1, 1] += c[C_BX]
    # Pitch: a3 p r + a4 p Omega_r + by U3 - f2 q.
    a[3, 1] = c[C_A3] * r_rate + c[C_A4] * omega_r
    a[3, 3] = -c[C_F2]
    a[3, 5] = c[C_A3] * p_rate
    b[3, :4] = c[C_A4] * p_rate * domega_du
    b[3, 2] += c[C_BY]
    # Yaw: a5 p q + U4/Iz - f3 r.
    a[5, 1] = c[C_A5] * q_rate
    a[5, 3] = c[C_A5] * p_rate
    a[5, 5] = -c[C_F3]
    b[5, 3] = c[C_BZ]


def _translation_rows(
    a: np.ndarray,
    b: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    params: QuadrotorParams,
    c: np.ndarray,
    variant: str,
) -> None:
    """Fill the rows of the linear accelerations (7, 9, 11) of ``A`` and ``B`` in place.

    Parameters
    ----------
    a, b : ndarray, shape (12, 12) and (12, n_commands)
        The Jacobians being built.
    x : ndarray, shape (12,)
        Operating state.
    u : ndarray, shape (6,)
        Operating commands (:func:`_commands`: ``u_x, u_y`` read in ``paper-literal`` only).
    params : QuadrotorParams
        The vehicle (``m``).
    c : tuple of float
        The vehicle's coefficients (:func:`quadtrack.layout.coefficients`).
    variant : {"coupled", "paper-literal"}
    """
    phi, theta, psi = x[0], x[2], x[4]
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    m = params.m
    thrust = u[0] / m
    # Altitude.
    a[7, 0] = -sf * ct * thrust
    a[7, 2] = -cf * st * thrust
    a[7, 7] = -c[C_F4]
    b[7, 0] = cf * ct / m
    a[9, 9] = -c[C_F5]
    a[11, 11] = -c[C_F6]
    if variant == "paper-literal":
        b[9, 0] = u[4] / m
        b[9, 4] = thrust
        b[11, 0] = u[5] / m
        b[11, 5] = thrust
    else:
        dir_x = cf * st * cp + sf * sp
        dir_y = cf * st * sp - sf * cp
        a[9, 0] = (-sf * st * cp + cf * sp) * thrust
        a[9, 2] = cf * ct * cp * thrust
        a[9, 4] = (-cf * st * sp + sf * cp) * thrust
        b[9, 0] = dir_x / m
        a[11, 0] = (-sf * st * sp - cf * cp) * thrust
        a[11, 2] = cf * ct * sp * thrust
        a[11, 4] = (cf * st * cp + sf * sp) * thrust
        b[11, 0] = dir_y / m


def linearize(
    state: object, inputs: object, params: QuadrotorParams, *, variant: str = "coupled"
) -> tuple[np.ndarray, np.ndarray]:
    """Analytic Jacobians of :func:`derivatives` about an operating point.

    Parameters
    ----------
    state : array_like, shape (12,)
        Operating state.
    inputs : array_like, shape (4,); (6,) for ``paper-literal``
        Operating inputs.
    params : QuadrotorParams
        The vehicle. Rotor limits are ignored: the point is assumed inside them.
    variant : {"coupled", "paper-literal"}

    Returns
    -------
    A : ndarray, shape (12, 12)
        ``df/dX``.
    B : ndarray, shape (12, 4); (12, 6) for ``paper-literal``
        ``df/dU``. Where a rotor's squared speed is not positive, its contribution to
        ``Omega_r`` is treated as locally constant.
    """
    check_variant(variant)
    x = _as_rows("state", state, N_STATES)
    if x.ndim != 1:
        raise ConfigurationError(f"state must have shape (12,), got shape {x.shape}")
    u = _as_rows("inputs", inputs, (N_INPUTS, N_COMMANDS))
    if u.ndim != 1:
        raise ConfigurationError(f"inputs must be 1-dimensional, got shape {u.shape}")
    u = _commands(u, variant)
    c = coefficients(params)
    omega_r, domega_du = _rotor_speed_sum(u, params)
    a = np.zeros((N_STATES, N_STATES))
    b = np.zeros((N_STATES, N_COMMANDS if variant == "paper-literal" else N_INPUTS))
    for i in (0, 2, 4, 6, 8, 10):
        a[i, i + 1] = 1.0
    _rotation_rows(a, b, x, c, omega_r, domega_du)
    _translation_rows(a, b, x, u, params, c, variant)
    return a, b
