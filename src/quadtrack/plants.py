"""What the engine can simulate: the paper's Euler-angle plant, or a full rigid body.

``"euler"`` is the paper's model (:mod:`quadtrack.dynamics`): its state is the 12 values of
eq. (5), the rotational equations written in Euler angles with Euler-angle rates standing in
for body rates, and the rotors follow their command instantly. ``"rigid-body"`` is Newton-Euler
with a unit quaternion, body rates, the rotors' gyroscopic torque and first-order motor lag
(:mod:`quadtrack.kernels.rigid_body`); controllers see it through a measurement of the same 12
states (ZYX Euler angles and their rates), so every controller runs on either plant unchanged.

This module is the plants' Python side: names, state layouts, and the plant state that starts
from an eq. (5) initial state. It imports no numba.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quadtrack.dynamics import N_STATES
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams

PLANTS: tuple[str, ...] = ("euler", "rigid-body")
RIGID_BODY_STATE_NAMES = (
    "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
    "omega1", "omega2", "omega3", "omega4", "psi_c",
)  # fmt: skip
# The RK4, RK2 and Euler schemes damp the motor lag's decay -1/tau_m only for dt < this many
# tau_m: the real-axis ends -x of their stability regions, where |R(-x)| = 1 (Euler's and RK2's
# R(-2) = -1 and 1, RK4's root of x^3/24 - x^2/6 + x/2 = 1). At the end itself the lag neither
# decays nor grows (Euler: 1 - dt/tau_m = -1, an undamped oscillation), so the bound is strict.
LAG_STABILITY = {"rk4": 2.785293563405282, "rk2": 2.0, "euler": 2.0}


def check_plant(plant: str, variant: str) -> None:
    """Refuse an unknown plant, or a model variant the plant does not have."""
    if plant not in PLANTS:
        raise ConfigurationError(f"unknown plant {plant!r}; allowed: {', '.join(PLANTS)}")
    if plant == "rigid-body" and variant != "coupled":
        raise ConfigurationError(
            f"variant {variant!r} is a variant of the euler plant; the rigid-body plant takes "
            "variant 'coupled'"
        )


def check_motors(plant: str, vehicles: Sequence[QuadrotorParams], dt: float, scheme: str) -> None:
    """Refuse motor lag on the Euler plant, and a lag too fast for the integration step: the
    scheme must damp the lag, ``dt < LAG_STABILITY[scheme] tau_m`` strictly, for the fastest
    vehicle of the batch."""
    fastest = min(p.tau_m for p in vehicles)
    slowest = max(p.tau_m for p in vehicles)
    if slowest == 0.0:
        return
    if plant == "euler":
        raise ConfigurationError(
            f"tau_m = {slowest:g} s needs plant 'rigid-body': the euler plant is the paper's "
            "model, with instant rotors (tau_m = 0)"
        )
    if fastest == 0.0:
        raise ConfigurationError(
            "tau_m: either every vehicle of a batch has a motor lag or none has"
        )
    if not dt < LAG_STABILITY[scheme] * fastest:
        raise ParameterError(
            f"tau_m = {fastest:g} s is too short for dt = {dt:g} s: {scheme} is stable on "
            f"the motor lag only for dt < {LAG_STABILITY[scheme]:.4g} tau_m; lower dt, or set "
            "tau_m = 0 for instant rotors"
        )


def own_state_width(plant: str) -> int:
    """Values of the plant's own state that ``SimResult.plant_state`` records: none for the
    Euler plant, whose state is the measured one (``SimResult.state``)."""
    return 0 if plant == "euler" else len(RIGID_BODY_STATE_NAMES)


def quaternion(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(qw, qx, qy, qz)`` of ZYX Euler angles [rad], body to earth,
    ``q = q_z(psi) q_y(theta) q_x(phi)``; shape ``(..., 4)``."""
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cp, sp = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        ],
        axis=-1,
    )


def body_rates(x: np.ndarray) -> np.ndarray:
    """Body rates ``(p, q, r)`` [rad/s] of eq. (5) states ``x`` (their Euler angles and Euler
    rates), ``omega = W(phi, theta) d(phi, theta, psi)/dt``; shape ``(..., 3)``."""
    phi, dphi, theta, dtheta, dpsi = x[..., 0], x[..., 1], x[..., 2], x[..., 3], x[..., 5]
    return np.stack(
        [
            dphi - np.sin(theta) * dpsi,
            np.cos(phi) * dtheta + np.sin(phi) * np.cos(theta) * dpsi,
            -np.sin(phi) * dtheta + np.cos(phi) * np.cos(theta) * dpsi,
        ],
        axis=-1,
    )


def initial_state(plant: str, x0: np.ndarray, vehicles: Sequence[QuadrotorParams]) -> np.ndarray:
    """The plant state each run starts from, ``(n_runs, width(plant))``.

    Parameters
    ----------
    plant : {"euler", "rigid-body"}
    x0 : ndarray, shape (n_runs, 12)
        Initial states in eq. (5) order.
    vehicles : sequence of QuadrotorParams
        Each run's vehicle. The rigid body's rotors start at their hover speed
        ``sqrt(m g / 4 b)``: a vehicle at rest starts in trim.

    Returns
    -------
    ndarray
    """
    if plant == "euler":
        return x0
    if np.any(np.abs(x0[:, 2]) >= np.pi / 2):
        raise ParameterError(
            "initial_state: theta must be within (-90, 90) deg on the rigid-body plant"
        )
    hover = np.array([p.hover_rotor_speed for p in vehicles])
    return np.column_stack(
        [
            x0[:, [8, 10, 6, 9, 11, 7]],  # x, y, z, vx, vy, vz
            quaternion(x0[:, 0], x0[:, 2], x0[:, 4]),
            body_rates(x0),
            np.repeat(hover[:, None], 4, axis=1),
            x0[:, 4],
        ]
    )


def _rows(name: str, array: object, width: int) -> np.ndarray:
    rows = np.atleast_2d(np.asarray(array, dtype=float))
    if rows.ndim != 2 or rows.shape[1] != width:
        raise ConfigurationError(
            f"{name} must have shape ({width},) or (n, {width}), got {rows.shape}"
        )
    return np.ascontiguousarray(rows)


def rigid_body_derivative(
    states: object, inputs: object, params: QuadrotorParams, wind: object = None
) -> np.ndarray:
    """Time derivative of rigid-body states under inputs ``(U1, U2, U3, U4)``, the compiled
    plant's own (:mod:`quadtrack.kernels.rigid_body`), row by row.

    Parameters
    ----------
    states : array_like, shape (18,) or (n, 18)
        Rigid-body states (:data:`RIGID_BODY_STATE_NAMES`).
    inputs : array_like, shape (4,) or (n, 4)
        Commanded inputs [N, N, N, N m].
    params : QuadrotorParams
    wind : array_like, shape (3,) or (n, 3), optional
        The air's velocity in the earth frame [m/s] (default: still air).

    Returns
    -------
    ndarray, shape (n, 18)
    """
    from quadtrack.kernels import rigid_body
    from quadtrack.layout import coefficients

    xs = _rows("states", states, len(RIGID_BODY_STATE_NAMES))
    us = _rows("inputs", inputs, 4)
    if us.shape[0] == 1 and xs.shape[0] > 1:
        us = np.repeat(us, xs.shape[0], axis=0)
    if us.shape[0] != xs.shape[0]:
        raise ConfigurationError(f"inputs has {us.shape[0]} rows for {xs.shape[0]} states")
    air = np.zeros((1, 3)) if wind is None else _rows("wind", wind, 3)
    air = np.ascontiguousarray(np.broadcast_to(air, (xs.shape[0], 3)))
    out = np.empty_like(xs)
    rigid_body.derivative_rows(rigid_body.derivative, xs, us, coefficients(params), air, out)
    return out


def measure(states: object) -> np.ndarray:
    """The 12 states of eq. (5) a controller sees of rigid-body states, ``(n, 12)``: ZYX
    Euler angles and their rates, position and velocity (the compiled measurement)."""
    from quadtrack.kernels import rigid_body

    xs = _rows("states", states, len(RIGID_BODY_STATE_NAMES))
    out = np.empty((xs.shape[0], N_STATES))
    rigid_body.measure_rows(xs, out)
    return out
