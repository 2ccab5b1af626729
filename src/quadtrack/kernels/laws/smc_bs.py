"""The SMC-BS law (:mod:`quadtrack.controllers.smc_bs`), compiled."""

from __future__ import annotations

from quadtrack import layout
from quadtrack.kernels import inline
from quadtrack.kernels.laws._common import (
    attitude_reference,
    roll_pitch_inputs,
    switch,
    thrust_and_direction,
)
from quadtrack.layout import SMC_BS

# Offsets in the gain vector (quadtrack.layout.SMC_BS), module constants numba folds in.
G_ALPHA = SMC_BS["alpha"]
G_DERIVED = SMC_BS["derived"]
G_FEEDFORWARD = SMC_BS["feedforward"]
G_INTEGRAL = SMC_BS["integral"]
G_KLIN = SMC_BS["klin"]
G_KSAT = SMC_BS["ksat"]
G_LITERAL = SMC_BS["literal"]
G_MIN_COS = SMC_BS["min_cos"]
G_MIN_U1 = SMC_BS["min_u1"]
G_MODEL = SMC_BS["model"]
G_POSITION = SMC_BS["position"]
G_SIGN = SMC_BS["sign"]
G_SIN_TILT = SMC_BS["tilt"]
G_WIDTH = SMC_BS["width"]


@inline
def integral_surface(s0, sigma, k0, width):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Conditional-integrator surface (Seshagiri and Khalil, 2005): ``s = s0 + k0 σ`` with
    ``σ̇ = −k0 σ + Φ sat(s/Φ)``. Returns ``(s, σ̇, k0 σ̇)``; the law subtracts ``k0 σ̇`` from the
    channel's acceleration so that ``ṡ`` keeps its reaching law. The integrator always uses
    ``sat`` (with ``switching = "sign"`` too): it must integrate ``s0`` inside the layer."""
    s = s0 + k0 * sigma
    rate = -k0 * sigma + width * min(max(s * (1.0 / width), -1.0), 1.0)
    return s, rate, k0 * rate


@inline
def smc_bs_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]  # pragma: no cover
    """SMC-BS (signature of :mod:`quadtrack.controllers.base`)."""
    g = gains
    width = g[G_WIDTH]
    use_sign = g[G_SIGN] != 0.0
    derived = g[G_DERIVED] != 0.0
    position = g[G_POSITION] != 0.0
    literal = g[G_LITERAL] != 0.0
    feedforward = g[G_FEEDFORWARD] != 0.0
    c = G_MODEL
    grav = g[c + layout.C_G]
    # Derived law: the q̈_d and −α s terms; the printed law has neither (errata E11).
    derived_terms = 1.0 if derived else 0.0

    # Altitude (eq. 11). With integral action (k0 > 0) the surface is s0 + k0 σ, σ̇ the
    # conditional integrator's; with k0 = 0 it is the plain surface and σ plays no part.
    az, k7, k8 = g[G_ALPHA + 3], g[G_KSAT + 3], g[G_KLIN + 3]
    ez = ref[9] - x[6]
    sz0 = x[7] - ref[10] - az * ez
    sz, dsigma_z, int_z = integral_surface(sz0, memory[0], g[G_INTEGRAL], width)
    acc_z = (
        grav + g[c + layout.C_F4] * x[7] + derived_terms * (ref[11] - az * sz0)
        - az * az * ez - int_z - k7 * switch(sz, width, use_sign) - k8 * sz
    )  # fmt: skip
    # Position (eq. 12): thrust-direction commands u_x, u_y.
    ax, k9, k10 = g[G_ALPHA + 4], g[G_KSAT + 4], g[G_KLIN + 4]
    ex = ref[12] - x[8]
    sx0 = x[9] - ref[13] - ax * ex
    sx, dsigma_x, int_x = integral_surface(sx0, memory[1], g[G_INTEGRAL + 1], width)
    ay, k11, k12 = g[G_ALPHA + 5], g[G_KSAT + 5], g[G_KLIN + 5]
    ey = ref[15] - x[10]
    sy0 = x[11] - ref[16] - ay * ey
    sy, dsigma_y, int_y = integral_surface(sy0, memory[2], g[G_INTEGRAL + 1], width)
    u1, u_x, u_y = thrust_and_direction(
        acc_z,
        g[c + layout.C_F5] * x[9] + derived_terms * (ref[14] - ax * sx0)
        - ax * ax * ex - int_x - k9 * switch(sx, width, use_sign) - k10 * sx,
        g[c + layout.C_F6] * x[11] + derived_terms * (ref[17] - ay * sy0)
        - ay * ay * ey - int_y - k11 * switch(sy, width, use_sign) - k12 * sy,
        x[0], x[2], g, c, g[G_MIN_COS], g[G_MIN_U1],
    )  # fmt: skip

    # Desired attitude: from the position loop (coupled model), else the reference.
    phi_d, dphi_d, ddphi_d, theta_d, dtheta_d, ddtheta_d = attitude_reference(
        u_x, u_y, x[4], ref, position and not literal, feedforward, g[G_SIN_TILT], g[G_MIN_COS]
    )

    # Attitude (eqs. 8-10), first without the gyroscopic term, which needs the rotor speeds.
    a1, a3, a5 = g[c + layout.C_A1], g[c + layout.C_A3], g[c + layout.C_A5]
    ap, k1, k2 = g[G_ALPHA], g[G_KSAT], g[G_KLIN]
    e_phi = phi_d - x[0]
    s_phi = x[1] - dphi_d - ap * e_phi
    v_phi = (
        -a1 * x[3] * x[5] + g[c + layout.C_F1] * x[1] + derived_terms * (ddphi_d - ap * s_phi)
        - ap * ap * e_phi - k1 * switch(s_phi, width, use_sign) - k2 * s_phi
    )  # fmt: skip
    at, k3, k4 = g[G_ALPHA + 1], g[G_KSAT + 1], g[G_KLIN + 1]
    e_theta = theta_d - x[2]
    s_theta = x[3] - dtheta_d - at * e_theta
    v_theta = (
        -a3 * x[1] * x[5] + g[c + layout.C_F2] * x[3] + derived_terms * (ddtheta_d - at * s_theta)
        - at * at * e_theta - k3 * switch(s_theta, width, use_sign) - k4 * s_theta
    )  # fmt: skip
    aps, k5, k6 = g[G_ALPHA + 2], g[G_KSAT + 2], g[G_KLIN + 2]
    e_psi = ref[6] - x[4]
    s_psi = x[5] - ref[7] - aps * e_psi
    v_psi = (
        -a5 * x[1] * x[3] + g[c + layout.C_F3] * x[5] + derived_terms * (ref[8] - aps * s_psi)
        - aps * aps * e_psi - k5 * switch(s_psi, width, use_sign) - k6 * s_psi
    )  # fmt: skip
    # Eq. (10) divides by b2 = l/Iy where b3 belongs (errata E13); the paper law keeps it.
    # Reciprocals of gain constants: hoisted out of the compiled loop, one division per run.
    yaw_gain = 1.0 / g[c + layout.C_BZ] if derived else 1.0 / g[c + layout.C_BY]
    u4 = yaw_gain * v_psi
    u2, u3 = roll_pitch_inputs(v_phi, v_theta, u1, u4, x[1], x[3], g, c)
    out_x = u_x if position else 0.0
    out_y = u_y if position else 0.0
    rates = (dsigma_z, dsigma_x, dsigma_y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return (u1, u2, u3, u4, out_x, out_y), rates
