"""The super-twisting SMC law (:mod:`quadtrack.controllers.sta_smc`), compiled."""

from __future__ import annotations

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    attitude_reference,
    rotational_inputs_on_plant,
    super_twisting,
    thrust_and_direction,
)
from quadtrack.layout import STA_SMC

# Offsets in the gain vector (quadtrack.layout.STA_SMC), module constants numba folds in.
G_ALPHA = STA_SMC["alpha"]
G_BAND_XY = STA_SMC["band_xy"]
G_FEEDFORWARD = STA_SMC["feedforward"]
G_K1 = STA_SMC["k1"]
G_K2 = STA_SMC["k2"]
G_LITERAL = STA_SMC["literal"]
G_MIN_COS = STA_SMC["min_cos"]
G_MIN_U1 = STA_SMC["min_u1"]
G_MODEL = STA_SMC["model"]
G_POSITION = STA_SMC["position"]
G_RIGID_BODY = STA_SMC["rigid_body"]
G_SIN_TILT = STA_SMC["tilt"]


@inline
def _channel(value, rate, target, target_rate, alpha, v, k1, k2):  # type: ignore[no-untyped-def]  # pragma: no cover
    """One channel's error ``e = target − value``, surface ``s = rate − target_rate − α e``,
    and its super-twisting term and integral rate (:func:`super_twisting`)."""
    e = target - value
    s = rate - target_rate - alpha * e
    w, v_rate = super_twisting(s, v, k1, k2)
    return e, s, w, v_rate


@inline
def sta_smc_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Super-twisting SMC (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    c = G_MODEL
    grav = g[c + layout.C_G]

    # Altitude: ṡ = −k1 |s|^½ sign(s) + v asked of z̈ = cφ cθ U1/m − g − f4 ż.
    az = g[G_ALPHA + 3]
    ez, sz, wz, vz_rate = _channel(
        x[6], x[7], ref[9], ref[10], az, memory[3], g[G_K1 + 3], g[G_K2 + 3]
    )
    acc_z = grav + g[c + layout.C_F4] * x[7] + ref[11] - az * sz - az * az * ez + wz
    # Position: the same asked of ẍ = u_x U1/m − f5 ẋ, ÿ = u_y U1/m − f6 ẏ.
    ax = g[G_ALPHA + 4]
    ex, sx, wx, vx_rate = _channel(
        x[8], x[9], ref[12], ref[13], ax, memory[4], g[G_K1 + 4], g[G_K2 + 4]
    )
    ay = g[G_ALPHA + 5]
    ey, sy, wy, vy_rate = _channel(
        x[10], x[11], ref[15], ref[16], ay, memory[5], g[G_K1 + 5], g[G_K2 + 5]
    )
    u1, u_x, u_y = thrust_and_direction(
        acc_z,
        g[c + layout.C_F5] * x[9] + ref[14] - ax * sx - ax * ax * ex + wx,
        g[c + layout.C_F6] * x[11] + ref[17] - ay * sy - ay * ay * ey + wy,
        x[0], x[2], g, c, g[G_MIN_COS], g[G_MIN_U1],
    )  # fmt: skip

    # Anti-wind-up (docs/derivations/sta-smc.md): the x, y integrals run only within a band
    # about their sliding surface. Far from it (a long move) the reaching phase lasts seconds,
    # in which v would integrate k2 sign(s) into a bias that the vehicle overshoots to unwind.
    band = g[G_BAND_XY]
    vx_rate *= 1.0 if abs(sx) <= band else 0.0
    vy_rate *= 1.0 if abs(sy) <= band else 0.0

    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, g[G_FEEDFORWARD] != 0.0,
        g[G_SIN_TILT], g[G_MIN_COS],
    )  # fmt: skip

    # Attitude: the Euler angles' accelerations asked for, and what the inputs must give of
    # them on the Euler plant (its drift cancelled; roll_pitch_inputs adds the gyroscopic term).
    a1, a3, a5 = g[c + layout.C_A1], g[c + layout.C_A3], g[c + layout.C_A5]
    ap = g[G_ALPHA]
    e_phi, s_phi, w_phi, vphi_rate = _channel(
        x[0], x[1], phi_d, dphi_d, ap, memory[0], g[G_K1], g[G_K2]
    )
    acc_phi = ddphi_d - ap * s_phi - ap * ap * e_phi + w_phi
    at = g[G_ALPHA + 1]
    e_theta, s_theta, w_theta, vtheta_rate = _channel(
        x[2], x[3], theta_d, dtheta_d, at, memory[1], g[G_K1 + 1], g[G_K2 + 1]
    )
    acc_theta = ddtheta_d - at * s_theta - at * at * e_theta + w_theta
    aps = g[G_ALPHA + 2]
    e_psi, s_psi, w_psi, vpsi_rate = _channel(
        x[4], x[5], ref[6], ref[7], aps, memory[2], g[G_K1 + 2], g[G_K2 + 2]
    )
    acc_psi = ref[8] - aps * s_psi - aps * aps * e_psi + w_psi
    v = (
        -a1 * x[3] * x[5] + g[c + layout.C_F1] * x[1] + ddphi_d - ap * s_phi
        - ap * ap * e_phi + w_phi,
        -a3 * x[1] * x[5] + g[c + layout.C_F2] * x[3] + ddtheta_d - at * s_theta
        - at * at * e_theta + w_theta,
        -a5 * x[1] * x[3] + g[c + layout.C_F3] * x[5] + ref[8] - aps * s_psi
        - aps * aps * e_psi + w_psi,
    )  # fmt: skip
    u2, u3, u4 = rotational_inputs_on_plant(
        g[G_RIGID_BODY], v, (acc_phi, acc_theta, acc_psi), x, u1, g, c
    )
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    rates = (
        vphi_rate, vtheta_rate, vpsi_rate, vz_rate, vx_rate, vy_rate,
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    )  # fmt: skip
    return (u1, u2, u3, u4, out_x, out_y), rates
