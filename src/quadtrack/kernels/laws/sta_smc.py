"""The super-twisting SMC law (:mod:`quadtrack.controllers.sta_smc`), compiled."""

from __future__ import annotations

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    attitude_reference,
    body_acceleration,
    body_rates,
    drift_cancelled,
    on_plant,
    rotational_inputs,
    super_twisting,
)
from quadtrack.kernels.trig import sincos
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
def sta_smc_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Super-twisting SMC (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    c = G_MODEL
    m = 1.0 / g[c + layout.C_INV_M]
    grav = g[c + layout.C_G]

    # Altitude: ṡ = −k1 |s|^½ sign(s) + v asked of z̈ = cφ cθ U1/m − g − f4 ż.
    az = g[G_ALPHA + 3]
    ez = ref[9] - x[6]
    sz = x[7] - ref[10] - az * ez
    wz, vz_rate = super_twisting(sz, memory[3], g[G_K1 + 3], g[G_K2 + 3])
    _, c_phi = sincos(x[0])
    _, c_theta = sincos(x[2])
    tilt = max(c_phi * c_theta, g[G_MIN_COS])
    acc_z = grav + g[c + layout.C_F4] * x[7] + ref[11] - az * sz - az * az * ez + wz
    # Rotors cannot pull: the thrust is floored, and u_x, u_y below divide by the same U1.
    u1 = max(m * acc_z / tilt, g[G_MIN_U1] * m * grav)

    # Position: thrust-direction commands u_x, u_y.
    m_over_u1 = m / u1
    ax = g[G_ALPHA + 4]
    ex = ref[12] - x[8]
    sx = x[9] - ref[13] - ax * ex
    wx, vx_rate = super_twisting(sx, memory[4], g[G_K1 + 4], g[G_K2 + 4])
    u_x = m_over_u1 * (g[c + layout.C_F5] * x[9] + ref[14] - ax * sx - ax * ax * ex + wx)
    ay = g[G_ALPHA + 5]
    ey = ref[15] - x[10]
    sy = x[11] - ref[16] - ay * ey
    wy, vy_rate = super_twisting(sy, memory[5], g[G_K1 + 5], g[G_K2 + 5])
    u_y = m_over_u1 * (g[c + layout.C_F6] * x[11] + ref[17] - ay * sy - ay * ay * ey + wy)

    # Anti-wind-up (docs/derivations/sta-smc.md): the x, y integrals run only within a band
    # about their sliding surface. Far from it (a long move) the reaching phase lasts seconds,
    # in which v would integrate k2 sign(s) into a bias that the vehicle overshoots to unwind.
    band = g[G_BAND_XY]
    vx_rate *= 1.0 if abs(sx) <= band else 0.0
    vy_rate *= 1.0 if abs(sy) <= band else 0.0

    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x,
        u_y,
        x[4],
        ref,
        position and not literal,
        g[G_FEEDFORWARD] != 0.0,
        g[G_SIN_TILT],
        g[G_MIN_COS],
    )

    # Attitude, first without the gyroscopic term (roll_pitch_inputs adds it).
    a1, a3, a5 = g[c + layout.C_A1], g[c + layout.C_A3], g[c + layout.C_A5]
    ap = g[G_ALPHA]
    e_phi = phi_d - x[0]
    s_phi = x[1] - dphi_d - ap * e_phi
    w_phi, vphi_rate = super_twisting(s_phi, memory[0], g[G_K1], g[G_K2])
    v_phi = (
        -a1 * x[3] * x[5] + g[c + layout.C_F1] * x[1] + ddphi_d - ap * s_phi
        - ap * ap * e_phi + w_phi
    )  # fmt: skip
    at = g[G_ALPHA + 1]
    e_theta = theta_d - x[2]
    s_theta = x[3] - dtheta_d - at * e_theta
    w_theta, vtheta_rate = super_twisting(s_theta, memory[1], g[G_K1 + 1], g[G_K2 + 1])
    v_theta = (
        -a3 * x[1] * x[5] + g[c + layout.C_F2] * x[3] + ddtheta_d - at * s_theta
        - at * at * e_theta + w_theta
    )  # fmt: skip
    aps = g[G_ALPHA + 2]
    e_psi = ref[6] - x[4]
    s_psi = x[5] - ref[7] - aps * e_psi
    w_psi, vpsi_rate = super_twisting(s_psi, memory[2], g[G_K1 + 2], g[G_K2 + 2])
    v_psi = (
        -a5 * x[1] * x[3] + g[c + layout.C_F3] * x[5] + ref[8] - aps * s_psi
        - aps * aps * e_psi + w_psi
    )  # fmt: skip
    # On the rigid body, whose equations are in body rates, the Euler accelerations asked for,
    # η̈_c = v − (the Euler model's terms), are realised exactly by Ω̇ = W η̈_c + Ẇ η̇.
    rigid = g[G_RIGID_BODY]
    omega = body_rates(x[0], x[2], x[1], x[3], x[5])
    acc = body_acceleration(
        x[0], x[2], x[1], x[3], x[5],
        ddphi_d - ap * s_phi - ap * ap * e_phi + w_phi,
        ddtheta_d - at * s_theta - at * at * e_theta + w_theta,
        ref[8] - aps * s_psi - aps * aps * e_psi + w_psi,
    )  # fmt: skip
    body = drift_cancelled(acc[0], acc[1], acc[2], omega[0], omega[1], omega[2], g, c)
    u2, u3, u4 = rotational_inputs(
        on_plant(rigid, body[0], v_phi), on_plant(rigid, body[1], v_theta),
        on_plant(rigid, body[2], v_psi), on_plant(rigid, omega[0], x[1]),
        on_plant(rigid, omega[1], x[3]), u1, g, c,
    )  # fmt: skip
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    rates = (
        vphi_rate, vtheta_rate, vpsi_rate, vz_rate, vx_rate, vy_rate,
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    )  # fmt: skip
    return (u1, u2, u3, u4, out_x, out_y), rates
