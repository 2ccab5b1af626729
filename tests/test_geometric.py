"""Geometric SE(3) control: the SO(3) error and its derivative against finite differences, the
Euler conversions, convergence from 170°, the hover linearisation, hand values, runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

import quadtrack as qt
from law_checks import assert_batch_equals_single, assert_compiled_equals_python, command
from quadtrack import dynamics, layout, scenarios
from quadtrack.controllers import Geometric, GeometricGains
from quadtrack.errors import ParameterError
from quadtrack.kernels.laws.geometric import (
    attitude_error,
    body_rates,
    euler_accelerations,
    rotation_zyx,
    so3_acceleration,
)


def hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def flat(r: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in r.ravel())


def psi(r: np.ndarray, rd: np.ndarray) -> float:
    """Lee et al.'s attitude error function ½ tr(I − R_dᵀR)."""
    return float(0.5 * np.trace(np.eye(3) - rd.T @ r))


RNG = np.random.default_rng(11)
ROTATIONS = Rotation.random(20, random_state=12).as_matrix()


def test_rotation_and_body_rates_against_scipy_and_finite_differences() -> None:
    for _ in range(20):
        eta = RNG.uniform([-1.4, -1.4, -3.0], [1.4, 1.4, 3.0])
        deta = RNG.normal(size=3)
        r = np.array(rotation_zyx(*eta)).reshape(3, 3)
        ref = Rotation.from_euler("ZYX", eta[::-1]).as_matrix()
        np.testing.assert_allclose(r, ref, atol=1e-14)
        # Ṙ = R [Ω]×: Ω = vee(Rᵀ Ṙ), Ṙ by central differences along η + t η̇.
        h = 1e-6
        rp = np.array(rotation_zyx(*(eta + h * deta))).reshape(3, 3)
        rm = np.array(rotation_zyx(*(eta - h * deta))).reshape(3, 3)
        omega_fd = vee(r.T @ (rp - rm) / (2 * h))
        omega = body_rates(eta[0], eta[1], *deta)
        np.testing.assert_allclose(omega, omega_fd, atol=1e-8)


def test_euler_accelerations_realise_the_body_acceleration() -> None:
    # η̈ from euler_accelerations makes d/dt W(η) η̇ equal the asked Ω̇ (central differences of
    # body_rates along η + η̇ t + η̈ t²/2, η̇ + η̈ t).
    for _ in range(20):
        eta = RNG.uniform([-1.2, -1.2, -3.0], [1.2, 1.2, 3.0])
        deta, want = RNG.normal(size=3), RNG.normal(size=3) * 10
        dd = np.array(euler_accelerations(eta[0], eta[1], *deta, *want, 0.01))
        h = 1e-6

        def omega(t: float, eta: np.ndarray = eta, deta: np.ndarray = deta,
                  dd: np.ndarray = dd) -> np.ndarray:  # fmt: skip
            e = eta + deta * t + 0.5 * dd * t * t
            return np.array(body_rates(e[0], e[1], *(deta + dd * t)))

        np.testing.assert_allclose((omega(h) - omega(-h)) / (2 * h), want, atol=1e-6)


def test_attitude_error_is_the_gradient_of_psi() -> None:
    # e_R = ½ (R_dᵀR − RᵀR_d)^∨ and, for R → R exp(ε [e_i]×), dΨ/dε = e_R · e_i.
    for k in range(10):
        r, rd = ROTATIONS[k], ROTATIONS[k + 10]
        e_r, e = attitude_error(flat(r), flat(rd))
        np.testing.assert_allclose(e_r, 0.5 * vee(rd.T @ r - r.T @ rd), atol=1e-15)
        np.testing.assert_allclose(np.reshape(e, (3, 3)), rd.T @ r, atol=1e-15)
        h = 1e-6
        grad = [(psi(r @ expm(hat(h * ax)), rd) - psi(r @ expm(hat(-h * ax)), rd)) / (2 * h)
                for ax in np.eye(3)]  # fmt: skip
        np.testing.assert_allclose(e_r, grad, atol=1e-9)


def test_attitude_error_derivative() -> None:
    # Lee et al.: ė_R = ½ (tr(RᵀR_d) I − RᵀR_d) e_Ω, e_Ω = Ω − RᵀR_d Ω_d, along
    # R(t) = R0 exp(t[Ω]×), R_d(t) = R_d0 exp(t[Ω_d]×); against central differences.
    for k in range(10):
        r0, rd0 = ROTATIONS[k], ROTATIONS[19 - k]
        w, wd = RNG.normal(size=3), RNG.normal(size=3)

        def e_r(t: float, r0: np.ndarray = r0, rd0: np.ndarray = rd0, w: np.ndarray = w,
                wd: np.ndarray = wd) -> np.ndarray:  # fmt: skip
            out, _ = attitude_error(flat(r0 @ expm(hat(t * w))), flat(rd0 @ expm(hat(t * wd))))
            return np.array(out)

        h = 1e-6
        fd = (e_r(h) - e_r(-h)) / (2 * h)
        m = r0.T @ rd0
        e_omega = w - m @ wd
        np.testing.assert_allclose(fd, 0.5 * (np.trace(m) * np.eye(3) - m) @ e_omega, atol=1e-8)


def test_converges_from_170_degrees_on_so3() -> None:
    # The attitude closed loop the law imposes (unit inertia): Ṙ = R[Ω]×, Ω̇ = Ω̇_c, with a fixed
    # R_d = I, equal gains on all axes (Lee et al.'s scalar k_R, k_Ω). From rest at 170° about
    # (1, 1, 1)/√3: Ψ(0) = 1 − cos 170° = 1.985 < 2. V = ½|Ω|² + k_R Ψ has V̇ = −k_Ω |e_Ω|² ≤ 0.
    kr, kw = 380.0, 44.0
    axis = np.ones(3) / np.sqrt(3.0)
    r = expm(hat(np.radians(170.0) * axis))
    omega = np.zeros(3)
    zero = (0.0, 0.0, 0.0)
    rd = flat(np.eye(3))
    assert psi(r, np.eye(3)) == pytest.approx(1.0 - np.cos(np.radians(170.0)))
    h = 2e-4
    energy = [0.5 * omega @ omega + kr * psi(r, np.eye(3))]

    def acc(r: np.ndarray, w: np.ndarray) -> np.ndarray:
        out, _, _ = so3_acceleration(flat(r), tuple(w), rd, zero, zero, kr, kr, kw, kw)
        return np.array(out)

    for _ in range(int(2.0 / h)):
        # RK4 on Ω with R advanced on the group (exp of the stage-averaged rate): R stays a
        # rotation, and the error of the scheme is far below the checked decrease.
        a1 = acc(r, omega)
        a2 = acc(r @ expm(hat(0.5 * h * omega)), omega + 0.5 * h * a1)
        a3 = acc(r @ expm(hat(0.5 * h * (omega + 0.5 * h * a1))), omega + 0.5 * h * a2)
        a4 = acc(r @ expm(hat(h * (omega + 0.5 * h * a2))), omega + h * a3)
        new_omega = omega + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        r = r @ expm(hat(0.5 * h * (omega + new_omega)))
        omega = new_omega
        energy.append(0.5 * omega @ omega + kr * psi(r, np.eye(3)))
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])
    assert psi(r, np.eye(3)) < 1e-10 and np.linalg.norm(omega) < 1e-4


def test_converges_from_170_degrees_on_the_euler_plant() -> None:
    # The full controller on quadtrack's plant: tilted 0.4 rad in roll and pitch, asked to hover
    # level with yaw 178°: a 173.6° rotation away. Equal gains on the three axes (Lee et al.'s
    # scalar gains).
    gains = GeometricGains(kr_yaw=GeometricGains().kr_att, komega_yaw=GeometricGains().komega_att)
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.4, -0.4)
    target = np.radians(178.0)
    r0 = np.array(rotation_zyx(0.4, -0.4, 0.0)).reshape(3, 3)
    rd0 = np.array(rotation_zyx(0.0, 0.0, target)).reshape(3, 3)
    angle = np.degrees(np.arccos((np.trace(rd0.T @ r0) - 1) / 2))
    assert angle > 170.0
    ref = qt.Reference.constant(psi=target)
    # 10 s: the position loop (which tilts R_d while x, y drift back) has to settle too.
    r = qt.simulate(Geometric(gains), initial_state=x0, reference=ref, duration=10.0,
                    record_every=10)  # fmt: skip
    assert r.statuses() == [qt.Status.COMPLETED]
    final = np.array(rotation_zyx(*r.state[-1, [0, 2, 4]])).reshape(3, 3)
    assert psi(final, rd0) < 1e-10
    np.testing.assert_allclose(r.state[-1, [6, 8, 10]], 0.0, atol=1e-4)


@pytest.fixture
def paper() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("paper")


def test_hover_gains_give_the_textbook_linearisation(paper: qt.QuadrotorParams) -> None:
    # At hover, per unit mass and inertia: U1 = m(g − kx_z z − (kv_z − f4) ż); roll and pitch
    # are PDs on the angle error with the desired tilt θ_d = a_x/g, φ_d = −a_y/g of the PD
    # position loop; yaw a PD. Numerical Jacobian of the compiled law against these entries.
    k = GeometricGains()
    c = layout.coefficients(paper)
    g, m = paper.g, paper.m
    bx, by, bz = c[layout.C_BX], c[layout.C_BY], c[layout.C_BZ]
    f = [c[layout.C_F1 + i] for i in range(6)]  # f1..f6
    expected = np.zeros((4, 12))
    expected[0, 6], expected[0, 7] = -m * k.kx_z, -m * (k.kv_z - f[3])
    expected[1, 0], expected[1, 1] = -k.kr_att / bx, -(k.komega_att - f[0]) / bx
    expected[1, 10] = k.kr_att * k.kx_xy / (g * bx)
    expected[1, 11] = k.kr_att * (k.kv_xy - f[5]) / (g * bx)
    expected[2, 2], expected[2, 3] = -k.kr_att / by, -(k.komega_att - f[1]) / by
    expected[2, 8] = -k.kr_att * k.kx_xy / (g * by)
    expected[2, 9] = -k.kr_att * (k.kv_xy - f[4]) / (g * by)
    expected[3, 4], expected[3, 5] = -k.kr_yaw / bz, -(k.komega_yaw - f[2]) / bz
    h = 1e-6
    jac = np.zeros((4, 12))
    for i in range(12):
        xp, xm = np.zeros(12), np.zeros(12)
        xp[i], xm[i] = h, -h
        up, _ = command(Geometric(), paper, xp)
        um, _ = command(Geometric(), paper, xm)
        jac[:, i] = (np.array(up[:4]) - np.array(um[:4])) / (2 * h)
    scale = np.abs(expected).max(axis=1, keepdims=True)
    np.testing.assert_allclose(jac / scale, expected / scale, atol=1e-6)
    # The closed loop's poles: those of s² + kv s + kx (z), s² + kΩ s + kR (yaw), and for each of
    # x-pitch and y-roll (s² + kΩ s + kR)(s² + f s) + kR (kx + (kv − f) s) (the cascade).
    a, b = dynamics.linearize(np.zeros(12), dynamics.hover_inputs(paper), paper)

    def ordered(z: np.ndarray) -> np.ndarray:
        # Repeated poles (x and y) differ in the last digits: order by rounded parts.
        return z[np.lexsort((np.round(z.imag, 6), np.round(z.real, 6)))]

    poles = ordered(np.linalg.eigvals(a + b @ jac))
    att = np.poly1d([1.0, k.komega_att, k.kr_att])
    polys = [
        np.poly1d([1.0, k.kv_z, k.kx_z]),
        np.poly1d([1.0, k.komega_yaw, k.kr_yaw]),
        att * np.poly1d([1.0, f[4], 0.0]) + k.kr_att * np.poly1d([k.kv_xy - f[4], k.kx_xy]),
        att * np.poly1d([1.0, f[5], 0.0]) + k.kr_att * np.poly1d([k.kv_xy - f[5], k.kx_xy]),
    ]
    textbook = ordered(np.concatenate([p.roots for p in polys]))
    np.testing.assert_allclose(poles, textbook, rtol=1e-6)
    assert np.all(poles.real < 0)


def test_closed_loop_realises_the_commanded_body_acceleration() -> None:
    # On the Euler plant, with the nominal vehicle, Ω = W(η) η̇ must accelerate at the Ω̇_c the
    # SO(3) law asks for. Attitude mode, a moving attitude reference, random states. Rotor
    # inertia made negligible: the gyroscopic compensation uses a one-step estimate of Ω_r.
    params = qt.QuadrotorParams.preset("paper", Jr=1e-12)
    ctrl = Geometric(position_control=False)
    bound = ctrl.bind(params, "coupled")
    k = GeometricGains()
    for _ in range(20):
        x = np.zeros(12)
        x[[0, 2, 4]] = RNG.uniform(-0.8, 0.8, 3)
        x[[1, 3, 5]] = RNG.normal(size=3)
        ref = np.zeros(18)
        ref[[0, 3, 6]] = RNG.uniform(-0.5, 0.5, 3)
        ref[[1, 4, 7]] = RNG.normal(size=3)
        ref[[2, 5, 8]] = RNG.normal(size=3)
        u, _ = bound.law(0.0, tuple(x), tuple(ref), tuple(bound.gains), (0.0,) * 12)
        xdot = dynamics.derivatives(x, np.array(u[:4]), params)
        eta, deta, dd = x[[0, 2, 4]], x[[1, 3, 5]], xdot[[1, 3, 5]]
        h = 1e-6

        def omega(t: float, eta: np.ndarray = eta, deta: np.ndarray = deta,
                  dd: np.ndarray = dd) -> np.ndarray:  # fmt: skip
            e = eta + deta * t + 0.5 * dd * t * t
            return np.array(body_rates(e[0], e[1], *(deta + dd * t)))

        rd = rotation_zyx(ref[0], ref[3], ref[6])
        wd = body_rates(ref[0], ref[3], ref[1], ref[4], ref[7])
        # Ω̇_d = d/dt W(η_d) η̇_d by central differences along the reference's motion.
        eta_d, deta_d, dd_d = ref[[0, 3, 6]], ref[[1, 4, 7]], ref[[2, 5, 8]]
        wdp = body_rates(*(eta_d + deta_d * h + 0.5 * dd_d * h * h)[:2], *(deta_d + dd_d * h))
        wdm = body_rates(*(eta_d - deta_d * h + 0.5 * dd_d * h * h)[:2], *(deta_d - dd_d * h))
        dwd = tuple((np.array(wdp) - np.array(wdm)) / (2 * h))
        want, _, _ = so3_acceleration(flat(np.reshape(rotation_zyx(*eta), (3, 3))),
                                      tuple(omega(0.0)), rd, wd, dwd, k.kr_att, k.kr_yaw,
                                      k.komega_att, k.komega_yaw)  # fmt: skip
        np.testing.assert_allclose((omega(h) - omega(-h)) / (2 * h), want, rtol=1e-6, atol=1e-5)


def test_geometric_by_hand(paper: qt.QuadrotorParams) -> None:
    # Attitude mode, φ = 0.1, at rest: R = Rx(0.1), R_d = I, e_R = (sin 0.1, 0, 0)
    # = (0.0998334, 0, 0); Ω̇_c = −380 e_R; at θ = 0, η̇ = 0, W⁻¹ keeps the x axis: φ̈ = −37.936698,
    # U2 = φ̈ Ix/l = −37.936698 · 0.0326087 = −1.2370662 N. U1 = m g / cos 0.1 = 2.2653172 N.
    x = np.zeros(12)
    x[0] = 0.1
    u, rate = command(Geometric(position_control=False), paper, x)
    assert u[1] == pytest.approx(-1.2370662, abs=1e-7)
    assert u[0] == pytest.approx(2.2653172, abs=1e-7)
    assert u[2] == pytest.approx(0.0, abs=1e-15) and u[3] == pytest.approx(0.0, abs=1e-15)
    assert rate == (0.0,) * 12
    # Position mode, x = 1 m, level, at rest: A = (−3.75, 0, 9.8), b3d = A/10.492974
    # = (−0.3573820, 0, 0.9339583); R_d = Ry(θ_d) with sin θ_d = −0.3573820; R = I:
    # e_R = (0, −sin θ_d, 0) = (0, 0.3573820, 0); θ̈ = −380 · 0.3573820 = −135.80516,
    # U3 = −135.80516 · 0.0326087 = −4.4284292 N; U1 = m A·e3 = 0.23 · 9.8 = 2.254 N.
    x = np.zeros(12)
    x[8] = 1.0
    u, _ = command(Geometric(), paper, x)
    assert u[2] == pytest.approx(-4.4284292, abs=1e-7)
    assert u[0] == pytest.approx(2.254, abs=1e-12)
    assert u[1] == pytest.approx(0.0, abs=1e-12) and u[3] == pytest.approx(0.0, abs=1e-12)


def test_gains_validated() -> None:
    with pytest.raises(ParameterError, match=r"GeometricGains\.kr_att must be > 0"):
        GeometricGains(kr_att=0.0)
    with pytest.raises(ParameterError, match="max_tilt_deg must be < 90"):
        GeometricGains(max_tilt_deg=95.0)
    assert dataclasses.replace(GeometricGains(), kx_z=5.0).kx_z == 5.0


def test_compiled_equals_python_and_batch_equals_single(paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6, 8]] = (0.3, -0.2, 0.5, 0.5, -0.5)
    assert_compiled_equals_python(Geometric(), paper, x0)
    assert_compiled_equals_python(Geometric(), paper, x0, variant="paper-literal")
    assert_compiled_equals_python(Geometric(position_control=False), paper, x0)
    assert_batch_equals_single(Geometric(), paper)


def test_default_gains_complete_scenarios_one_to_three() -> None:
    for name in ("I", "II", "III"):
        r = scenarios.load(name).run("geometric")
        assert r.statuses() == [qt.Status.COMPLETED], name
        final = r.reference[-1, [4, 5, 3, 2], 0]
        np.testing.assert_allclose(r.state[-1, [8, 10, 6, 4]], final, atol=2e-3, err_msg=name)
