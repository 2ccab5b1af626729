"""The nonsingular terminal SMC law (:mod:`quadtrack.controllers.ntsmc`), compiled."""

from __future__ import annotations

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    attitude_reference,
    ntsmc_acceleration,
    rotational_inputs_on_plant,
    thrust_and_direction,
)
from quadtrack.layout import NTSMC, ZERO_MEMORY

# Offsets in the gain vector (quadtrack.layout.NTSMC), module constants numba folds in.
G_BETA = NTSMC["beta"]
G_FEEDFORWARD = NTSMC["feedforward"]
G_K = NTSMC["k"]
G_LAM = NTSMC["lam"]
G_LITERAL = NTSMC["literal"]
G_MIN_COS = NTSMC["min_cos"]
G_MIN_U1 = NTSMC["min_u1"]
G_MODEL = NTSMC["model"]
G_POSITION = NTSMC["position"]
G_POWER = NTSMC["power"]
G_RIGID_BODY = NTSMC["rigid_body"]
G_SIGN = NTSMC["sign"]
G_SIN_TILT = NTSMC["tilt"]
G_WIDTH = NTSMC["width"]


@inline
def ntsmc_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Nonsingular terminal SMC (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    r = g[G_POWER]
    width = g[G_WIDTH]
    use_sign = g[G_SIGN] != 0.0
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    c = G_MODEL
    grav = g[c + layout.C_G]

    # Altitude: z̈ = cφ cθ U1/m − g − f4 ż asked for z̈_d + ë.
    acc_ez, _ = ntsmc_acceleration(
        x[6] - ref[9], x[7] - ref[10], g[G_BETA + 3], r, g[G_K + 3], g[G_LAM + 3], width, use_sign
    )
    acc_z = grav + g[c + layout.C_F4] * x[7] + ref[11] + acc_ez

    # Position: ẍ = u_x U1/m − f5 ẋ, ÿ = u_y U1/m − f6 ẏ likewise.
    acc_ex, _ = ntsmc_acceleration(
        x[8] - ref[12], x[9] - ref[13], g[G_BETA + 4], r, g[G_K + 4], g[G_LAM + 4], width, use_sign
    )
    acc_ey, _ = ntsmc_acceleration(
        x[10] - ref[15], x[11] - ref[16], g[G_BETA + 5], r, g[G_K + 5], g[G_LAM + 5], width,
        use_sign,
    )  # fmt: skip
    u1, u_x, u_y = thrust_and_direction(
        acc_z, g[c + layout.C_F5] * x[9] + ref[14] + acc_ex,
        g[c + layout.C_F6] * x[11] + ref[17] + acc_ey, x[0], x[2], g, c, g[G_MIN_COS],
        g[G_MIN_U1],
    )  # fmt: skip

    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, g[G_FEEDFORWARD] != 0.0,
        g[G_SIN_TILT], g[G_MIN_COS],
    )  # fmt: skip

    # Attitude, first without the gyroscopic term (roll_pitch_inputs adds it).
    a1, a3, a5 = g[c + layout.C_A1], g[c + layout.C_A3], g[c + layout.C_A5]
    acc_ephi, _ = ntsmc_acceleration(
        x[0] - phi_d, x[1] - dphi_d, g[G_BETA], r, g[G_K], g[G_LAM], width, use_sign
    )
    v_phi = -a1 * x[3] * x[5] + g[c + layout.C_F1] * x[1] + ddphi_d + acc_ephi
    acc_etheta, _ = ntsmc_acceleration(
        x[2] - theta_d, x[3] - dtheta_d, g[G_BETA + 1], r, g[G_K + 1], g[G_LAM + 1], width,
        use_sign,
    )  # fmt: skip
    v_theta = -a3 * x[1] * x[5] + g[c + layout.C_F2] * x[3] + ddtheta_d + acc_etheta
    acc_epsi, _ = ntsmc_acceleration(
        x[4] - ref[6], x[5] - ref[7], g[G_BETA + 2], r, g[G_K + 2], g[G_LAM + 2], width, use_sign
    )
    v_psi = -a5 * x[1] * x[3] + g[c + layout.C_F3] * x[5] + ref[8] + acc_epsi
    u2, u3, u4 = rotational_inputs_on_plant(
        g[G_RIGID_BODY], (v_phi, v_theta, v_psi),
        (ddphi_d + acc_ephi, ddtheta_d + acc_etheta, ref[8] + acc_epsi), x, u1, g, c,
    )  # fmt: skip
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    return (u1, u2, u3, u4, out_x, out_y), ZERO_MEMORY
