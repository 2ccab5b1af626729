"""The cascaded PID law (:mod:`quadtrack.controllers.pid`), compiled."""

from __future__ import annotations

from quadtrack.kernels import inline
from quadtrack.kernels.trig import sincos


@inline
def _pid(e, rate_ref, rate_filtered, integral, kp, ki, kd, limit):  # type: ignore[no-untyped-def]  # pragma: no cover
    """PID action and the clamped integrator rate."""
    action = ki * integral
    saturated_up = action >= limit and e > 0.0
    saturated_down = action <= -limit and e < 0.0
    rate = 0.0 if (saturated_up or saturated_down) else e
    clamped = min(max(action, -limit), limit)
    return kp * e + clamped + kd * (rate_ref - rate_filtered), rate


@inline
def pid_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Cascaded PID (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    n = g[15]
    m, grav, ix_l, iy_l, iz = g[18], g[19], g[20], g[21], g[22]
    position = g[23] != 0.0
    sin_tilt = g[16]
    # Position loop.
    a_x, r_x = _pid(ref[12] - x[8], ref[13], memory[10], memory[4], g[9], g[10], g[11], g[14])
    a_y, r_y = _pid(ref[15] - x[10], ref[16], memory[11], memory[5], g[9], g[10], g[11], g[14])
    a_x += ref[14]
    a_y += ref[17]
    s_psi, c_psi = sincos(x[4])
    phi_c = min(max((a_x * s_psi - a_y * c_psi) / grav, -sin_tilt), sin_tilt)
    theta_c = min(max((a_x * c_psi + a_y * s_psi) / grav, -sin_tilt), sin_tilt)
    phi_d = phi_c if position else ref[0]
    theta_d = theta_c if position else ref[3]
    # With a position loop, a path's nominal roll and pitch rates and accelerations are fed
    # forward (quadtrack.flatness); without one, the reference's rates as always.
    fed = position and g[24] != 0.0
    dphi_d = ref[1] if fed or not position else 0.0
    dtheta_d = ref[4] if fed or not position else 0.0
    ddphi_d = ref[2] if fed else 0.0
    ddtheta_d = ref[5] if fed else 0.0
    # Altitude.
    a_z, r_z = _pid(ref[9] - x[6], ref[10], memory[9], memory[3], g[6], g[7], g[8], g[13])
    _, c_phi = sincos(x[0])
    _, c_theta = sincos(x[2])
    u1 = max(m * (grav + a_z + ref[11]) / max(c_phi * c_theta, g[17]), 0.0)  # rotors cannot pull
    # Attitude.
    a_phi, r_phi = _pid(phi_d - x[0], dphi_d, memory[6], memory[0], g[0], g[1], g[2], g[12])
    a_theta, r_theta = _pid(theta_d - x[2], dtheta_d, memory[7], memory[1], g[0], g[1], g[2], g[12])
    a_psi, r_psi = _pid(ref[6] - x[4], ref[7], memory[8], memory[2], g[3], g[4], g[5], g[12])
    rates = (
        r_phi, r_theta, r_psi, r_z, r_x, r_y,
        n * (x[1] - memory[6]), n * (x[3] - memory[7]), n * (x[5] - memory[8]),
        n * (x[7] - memory[9]), n * (x[9] - memory[10]), n * (x[11] - memory[11]),
    )  # fmt: skip
    return (u1, ix_l * (a_phi + ddphi_d), iy_l * (a_theta + ddtheta_d), iz * a_psi, 0.0, 0.0), rates
