"""Cascaded PID: position → attitude, with anti-windup and filtered derivatives (paper's ref. 2).

Outer loop (x, y): PID on the position error gives desired accelerations ``a_x, a_y``, turned
into desired roll and pitch with the small-angle relation of a hovering quadrotor,
``θ_d = (a_x cψ + a_y sψ)/g``, ``φ_d = (a_x sψ − a_y cψ)/g`` (clipped to ``max_tilt_deg``).
Altitude: ``U1 = m (g + PID_z)/(cos φ cos θ)`` (gravity feed-forward and tilt compensation, the
usual practice; the divisor floored at ``min_tilt_cos``). Attitude: ``U2 = (Ix/l) PID_φ``,
``U3 = (Iy/l) PID_θ``, ``U4 = Iz PID_ψ``.

Each PID is ``kp e + ki ∫e + kd (q̇_d − q̇_f)``: the derivative acts on the measured rate,
passed through a first-order filter ``q̇_f' = N (q̇ − q̇_f)`` (so noise on the rate is attenuated
above N rad/s and a reference step gives no derivative kick). Anti-windup by clamping: an
integrator stops integrating in the direction that would push ``|ki ∫e|`` beyond ``i_limit``.

Memory (integrated by the engine): ``∫e`` of (φ, θ, ψ, z, x, y), then the filtered rates of the
same channels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from quadtrack.controllers.base import BoundController, check_gains
from quadtrack.params import QuadrotorParams


@dataclass(frozen=True)
class PIDGains:
    """Gains of :class:`PID` per loop: attitude (shared by roll and pitch), yaw, z, position.

    Units: ``kp`` [1/s^2], ``ki`` [1/s^3], ``kd`` [1/s] on angular or linear accelerations;
    ``i_limit`` is the largest integral action [rad/s^2 or m/s^2].
    """

    kp_att: float = 160.0
    ki_att: float = 25.0
    kd_att: float = 23.0
    kp_yaw: float = 12.0
    # Off by default (no steady yaw torque acts, and it only added 7 % overshoot); the search
    # may switch it on, uniform from 0.
    ki_yaw: float = field(default=0.0, metadata={"tune": (0.0, 4.0)})
    kd_yaw: float = 7.0
    kp_z: float = 18.0
    ki_z: float = 5.0
    kd_z: float = 8.5
    kp_xy: float = 5.5
    ki_xy: float = 0.05
    kd_xy: float = 4.0
    i_limit_att: float = 0.5
    i_limit_z: float = 0.2
    i_limit_xy: float = 0.1
    derivative_filter: float = 50.0  # N, bandwidth of the rate filter [rad/s]
    max_tilt_deg: float = 40.0  # limit of the tilt commanded by the position loop [deg]
    min_tilt_cos: float = 0.1  # floor of cos φ cos θ in the thrust division [-]

    def __post_init__(self) -> None:
        check_gains(self, zero_allowed=lambda name: name.startswith("ki"))


def _initial_memory(state: np.ndarray) -> np.ndarray:
    """Integrators empty; rate filters start at the measured rates (no start-up transient)."""
    return np.concatenate([np.zeros(6), state[[1, 3, 5, 7, 9, 11]]])


@dataclass(frozen=True)
class PID:
    """Cascaded PID controller (module docstring)."""

    gains: PIDGains = PIDGains()
    position_control: bool = True
    feedforward: bool = True  # roll/pitch rate and acceleration from the reference (SMCBS)
    name: str = "pid"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains with the vehicle's mass and inertias."""
        k = self.gains
        vector = np.array(
            [
                k.kp_att, k.ki_att, k.kd_att, k.kp_yaw, k.ki_yaw, k.kd_yaw,
                k.kp_z, k.ki_z, k.kd_z, k.kp_xy, k.ki_xy, k.kd_xy,
                k.i_limit_att, k.i_limit_z, k.i_limit_xy, k.derivative_filter,
                math.sin(math.radians(k.max_tilt_deg)), k.min_tilt_cos,
                params.m, params.g, params.Ix / params.l, params.Iy / params.l, params.Iz,
                1.0 if self.position_control else 0.0,
                1.0 if self.feedforward else 0.0,
            ]
        )  # fmt: skip
        from quadtrack.kernels.laws.pid import pid_law

        return BoundController(
            self.name, pid_law, vector, memory_size=12, initial_memory=_initial_memory
        )
