"""The four controllers: hand-computed laws, Lyapunov property, chattering, LQR, robustness."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

import quadtrack as qt
from quadtrack import dynamics
from quadtrack.controllers import (
    LQR,
    PID,
    SMCBS,
    Backstepping,
    BoundController,
    LQRGains,
    SMCBSGains,
    make,
)
from quadtrack.controllers.lqr import lqr_gain
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.metrics import chattering_index

ZERO_REF = (0.0,) * 18
NAMES = ("smc-bs", "lqr", "backstepping", "pid")


@pytest.fixture
def paper() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("paper")


def command(
    controller: object, params: qt.QuadrotorParams, x: np.ndarray, variant: str = "coupled"
):  # type: ignore[no-untyped-def]
    bound: BoundController = controller.bind(params, variant)  # type: ignore[attr-defined]
    memory = tuple(bound.initial_memory(x))
    return bound.law(0.0, tuple(x), ZERO_REF, tuple(bound.gains), memory)


def rolled(phi: float = 0.1) -> np.ndarray:
    x = np.zeros(12)
    x[0] = phi
    return x


def test_smc_bs_by_hand(paper: qt.QuadrotorParams) -> None:
    # phi = 0.1 rad, everything else 0, attitude mode, default gains (alpha1 = 10, k1 = 1, k2 = 20,
    # Phi = 1). e = -0.1, s = 0 - 0 - 10 * (-0.1) = 1, sat(s) = 1.
    # derived: v = -alpha s - alpha^2 e - k1 sat - k2 s = -10 + 10 - 1 - 20 = -21,
    #          U2 = v Ix / l = -21 * 0.0075 / 0.23 = -0.6847826 N.
    # paper:   v = -alpha^2 e - k1 sat - k2 s = 10 - 1 - 20 = -11, U2 = -0.3586957 N.
    # U1 = m g / (cos 0.1 cos 0) = 0.23 * 9.8 / 0.9950042 = 2.2653172 N (z on target, at rest).
    (u, _) = command(SMCBS(position_control=False), paper, rolled())
    assert u[1] == pytest.approx(-0.6847826, abs=1e-7)
    assert u[0] == pytest.approx(2.2653172, abs=1e-7)
    assert u[2] == pytest.approx(0.0, abs=1e-15) and u[3] == pytest.approx(0.0, abs=1e-15)
    (u, _) = command(SMCBS(law="paper", position_control=False), paper, rolled())
    assert u[1] == pytest.approx(-0.3586957, abs=1e-7)


def test_smc_bs_yaw_uses_the_right_input_gain(paper: qt.QuadrotorParams) -> None:
    # psi = 0.1: e = -0.1, s = 4 * 0.1 = 0.4 (alpha3 = 4), sat = 0.4; derived
    # v = -4*0.4 - 16*(-0.1) - 1*0.4 - 12*0.4 = -1.6 + 1.6 - 0.4 - 4.8 = -5.2, U4 = Iz v = -0.0676.
    # paper: v = 1.6 - 0.4 - 4.8 = -3.6, times 1/b2 = Iy/l = 0.0326087: U4 = -0.1173913.
    x = np.zeros(12)
    x[4] = 0.1
    (u, _) = command(SMCBS(position_control=False), paper, x)
    assert u[3] == pytest.approx(-0.0676, abs=1e-9)
    (u, _) = command(SMCBS(law="paper", position_control=False), paper, x)
    assert u[3] == pytest.approx(-0.1173913, abs=1e-7)


def test_smc_bs_position_loop_by_hand(paper: qt.QuadrotorParams) -> None:
    # x = 1 m, all else 0, paper-literal model: e = -1, s = 0 + 2.5 = 2.5, sat = 1; U1 = m g.
    # u_x = (m/U1) (-2.5*2.5 - 6.25*(-1) - 0.3*1 - 5*2.5) = (1/9.8)(-12.8) = -1.3061224.
    x = np.zeros(12)
    x[8] = 1.0
    (u, _) = command(SMCBS(), paper, x, "paper-literal")
    assert u[4] == pytest.approx(-1.3061224, abs=1e-7)
    assert u[5] == 0.0 and u[1] == pytest.approx(0.0, abs=1e-15)
    # Coupled model: the same u_x becomes a pitch command, theta_d = asin(-1.3061) clipped at
    # -60 deg: e_theta = -1.0471976, s = 10 * 1.0471976 = 10.47, sat = 1,
    # v = -104.71976 + 104.71976 - 1 - 209.43951 = -210.43951, U3 = v Iy / l = -6.8621579.
    (u, _) = command(SMCBS(), paper, x)
    assert u[2] == pytest.approx(-6.8621579, abs=1e-6)


def test_backstepping_by_hand(paper: qt.QuadrotorParams) -> None:
    # phi = 0.1: z1 = -0.1, z2 = 0 - 12*(-0.1) = 1.2; z1 - a1 (z2 + a1 z1) - a2 z2
    # = -0.1 - 12 * 0 - 12 * 1.2 = -14.5; U2 = -14.5 * 0.0075 / 0.23 = -0.4728261 N.
    (u, _) = command(Backstepping(position_control=False), paper, rolled())
    assert u[1] == pytest.approx(-0.4728261, abs=1e-7)
    assert u[0] == pytest.approx(2.2653172, abs=1e-7)


def test_pid_by_hand(paper: qt.QuadrotorParams) -> None:
    # phi = 0.1, empty integrators, filtered rates 0: a = 160 * (-0.1) = -16 rad/s^2,
    # U2 = -16 * 0.0075 / 0.23 = -0.5217391 N; integrator rate = e = -0.1; filter rate 0.
    (u, rate) = command(PID(position_control=False), paper, rolled())
    assert u[1] == pytest.approx(-0.5217391, abs=1e-7)
    assert rate[0] == pytest.approx(-0.1) and rate[6] == 0.0
    # Clamped integrator: at the limit (ki * I = 25 * 0.02 = 0.5) it stops growing that way.
    bound = PID(position_control=False).bind(paper, "coupled")
    memory = np.zeros(12)
    memory[0] = -0.02
    (u2, rate2) = bound.law(0.0, tuple(rolled()), ZERO_REF, tuple(bound.gains), tuple(memory))
    assert rate2[0] == 0.0 and u2[1] == pytest.approx((-16 - 0.5) * 0.0075 / 0.23)


def test_lqr_law_by_hand(paper: qt.QuadrotorParams) -> None:
    k, _, _ = lqr_gain(paper, LQRGains())
    x = np.random.default_rng(0).normal(size=12) * 0.1
    (u, _) = command(LQR(), paper, x)
    np.testing.assert_allclose(u[:4], dynamics.hover_inputs(paper) - k @ x, rtol=1e-12, atol=1e-14)


def test_lqr_gain_matches_independently_typed_matrices(paper: qt.QuadrotorParams) -> None:
    p = paper
    a = np.zeros((12, 12))
    b = np.zeros((12, 4))
    for i in range(6):
        a[2 * i, 2 * i + 1] = 1.0
    drag = [p.K1 * p.l / p.Ix, p.K2 * p.l / p.Iy, p.K3 * p.l / p.Iz, p.K4 * p.l / p.m,
            p.K5 * p.l / p.m, p.K6 * p.l / p.m]  # fmt: skip
    for i in range(6):
        a[2 * i + 1, 2 * i + 1] = -drag[i]
    a[9, 2] = p.g  # ddx = g theta
    a[11, 0] = -p.g  # ddy = -g phi
    b[1, 1], b[3, 2], b[5, 3], b[7, 0] = p.l / p.Ix, p.l / p.Iy, 1 / p.Iz, 1 / p.m
    gains = LQRGains()
    k_ref, _, _ = control.lqr(a, b, np.diag(gains.q), np.diag(gains.r))
    k, _, eigenvalues = lqr_gain(p, gains)
    np.testing.assert_allclose(k, k_ref, rtol=1e-8, atol=1e-10)
    assert np.all(eigenvalues.real < 0)
    assert np.all(np.linalg.eigvals(a - b @ k).real < 0)


def test_lqr_solution_is_reused_and_never_shared(paper: qt.QuadrotorParams) -> None:
    # Binding again (every simulate call does) reuses the Riccati solution, but the caller gets
    # its own arrays: changing one must not change the next design's gain.
    k1, _, _ = lqr_gain(paper, LQRGains())
    expected = k1.copy()
    k1[:] = 0.0
    k2, _, _ = lqr_gain(paper, LQRGains())
    np.testing.assert_array_equal(k2, expected)
    heavier = dataclasses.replace(paper, m=2.0 * paper.m)
    k3, _, _ = lqr_gain(heavier, LQRGains())
    assert not np.allclose(k3, expected)  # a different vehicle is solved, not looked up


def test_lqr_scalar_closed_form() -> None:
    # dx/dt = u, J = int(q x^2 + r u^2): S = sqrt(q r), K = sqrt(q / r), pole -sqrt(q / r).
    q, r = 3.0, 0.5
    k, s, e = control.lqr([[0.0]], [[1.0]], [[q]], [[r]])
    assert float(s[0, 0]) == pytest.approx(math.sqrt(q * r))
    assert float(k[0, 0]) == pytest.approx(math.sqrt(q / r))
    assert complex(e[0]).real == pytest.approx(-math.sqrt(q / r))


def _channel_s(r: qt.SimResult, index: int, channel: int, alpha: float) -> np.ndarray:
    e = r.reference[:, channel, 0] - r.state[:, index]
    return r.state[:, index + 1] - r.reference[:, channel, 1] - alpha * e


@pytest.mark.parametrize(
    ("index", "channel", "alpha_name", "variant"),
    [
        (0, 0, "alpha_phi", "coupled"),
        (2, 1, "alpha_theta", "coupled"),
        (4, 2, "alpha_psi", "coupled"),
        (6, 3, "alpha_z", "coupled"),
        (8, 4, "alpha_x", "paper-literal"),
        (10, 5, "alpha_y", "paper-literal"),
    ],
)
def test_smc_bs_lyapunov_decrease_and_reaching(paper: qt.QuadrotorParams, index: int, channel: int,
                                                alpha_name: str, variant: str) -> None:  # fmt: skip
    gains = SMCBSGains()
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = (-1.0, 0.8, -1.0)
    x0[[1, 3]] = (2.0, -3.0)  # rates, so that |s| starts beyond the boundary layer
    x0[[6, 8, 10]] = (1.0, -1.0, 1.0)
    position = variant == "paper-literal"
    r = qt.simulate(SMCBS(gains, position_control=position), params=paper, initial_state=x0,
                    duration=4.0, variant=variant)  # fmt: skip
    s = _channel_s(r, index, channel, getattr(gains, alpha_name))
    s_dot = np.gradient(s, r.t)
    outside = np.abs(s) > gains.boundary_layer
    assert outside[0], "the test must start outside the boundary layer"
    v_dot = (s * s_dot)[outside]
    assert np.all(v_dot <= 1e-6 * np.abs(s[outside]))
    # Finite-time reaching: inside the layer before 1 s and for good afterwards.
    first_inside = int(np.argmax(~outside))
    assert r.t[first_inside] < 1.0 and not outside[first_inside:].any()


def test_sign_chatters_much_more_than_sat(paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2]] = (0.5, -0.5)
    runs = {}
    for switching in ("sat", "sign"):
        ctrl = SMCBS(SMCBSGains(switching=switching, k1=2.0, k3=2.0), position_control=False)
        r = qt.simulate(ctrl, params=paper, initial_state=x0, duration=3.0, control_period=2e-3)
        late = r.t > 1.5
        runs[switching] = chattering_index(r.t[late], r.inputs[late, 1:3])
    assert min(runs["sign"]) > 50 * max(runs["sat"])


@pytest.mark.parametrize("name", NAMES)
def test_scenario_one_comes_to_hover_and_tracks_yaw(name: str, paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = -1.0
    x0[[6, 8, 10]] = 1.0
    ref = qt.Reference(segments={"psi": [qt.Segment(8.0, 0.5)]})
    r = qt.simulate(make(name), params=paper, initial_state=x0, reference=ref, duration=14.0,
                    record_every=10)  # fmt: skip
    assert r.statuses() == [qt.Status.COMPLETED]
    at_7s = r.state[r.t.searchsorted(7.5)]
    np.testing.assert_allclose(at_7s[[0, 2, 4, 6, 8, 10]], 0.0, atol=0.03)
    assert r.state[-1, 4] == pytest.approx(0.5, abs=0.02)


@pytest.mark.parametrize("name", NAMES)
def test_near_ninety_degrees_ends_as_left_envelope(name: str) -> None:
    # 83 deg, still rolling at 10 rad/s, rotors limited to 250 rad/s: at most 60 rad/s^2 of
    # roll deceleration, which needs 0.83 rad to stop; 0.12 rad are left before 90 deg.
    limited = qt.QuadrotorParams.preset("paper", omega_min=0.0, omega_max=250.0)
    x0 = np.zeros(12)
    x0[0], x0[1] = 1.45, 10.0
    r = qt.simulate(make(name), params=limited, initial_state=x0, duration=2.0)
    assert r.statuses() == [qt.Status.LEFT_ENVELOPE]
    assert np.all(np.isfinite(r.state)) and np.all(np.isfinite(r.inputs))


@pytest.mark.parametrize("name", NAMES)
def test_compiled_and_python_paths_agree(name: str, paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6, 8]] = (0.3, -0.2, 0.5, 0.5, -0.5)
    fast_ctrl = make(name)
    bound = fast_ctrl.bind(paper, "coupled")

    class Uncompiled:
        def __init__(self) -> None:
            self.name = f"{name}-python"

        def bind(self, params: qt.QuadrotorParams, variant: str) -> BoundController:
            return BoundController(self.name, bound.law.py_func, bound.gains,
                                   bound.memory_size, bound.initial_memory)  # fmt: skip

    fast = qt.simulate(fast_ctrl, params=paper, initial_state=x0, duration=0.2)
    slow = qt.simulate(Uncompiled(), params=paper, initial_state=x0, duration=0.2)
    np.testing.assert_allclose(fast.state, slow.state, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fast.inputs, slow.inputs, rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", NAMES)
def test_batches_run_every_controller(name: str, paper: qt.QuadrotorParams) -> None:
    x0 = np.zeros((100, 12))
    x0[:, 0] = np.linspace(-0.5, 0.5, 100)
    batch = qt.simulate(make(name), params=paper, initial_state=x0, duration=1.0, record_every=100)
    single = qt.simulate(
        make(name), params=paper, initial_state=x0[42], duration=1.0, record_every=100
    )
    np.testing.assert_allclose(batch.state[42], single.state, rtol=0, atol=1e-12)


def test_gains_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"SMCBSGains\.k2 must be > 0"):
        SMCBSGains(k2=-1.0)
    with pytest.raises(ConfigurationError, match="switching must be one of sat, sign"):
        SMCBSGains(switching="tanh")
    with pytest.raises(ConfigurationError, match="law must be one of derived, paper"):
        SMCBS(law="printed")
    with pytest.raises(ConfigurationError, match=r"LQRGains\.q must have 12 entries"):
        LQRGains(q=(1.0,) * 11)
    with pytest.raises(ConfigurationError, match="unknown controller 'mpd'; allowed: smc-bs"):
        make("mpd")
    with pytest.raises(ConfigurationError, match="unknown smc-bs gain 'k13'"):
        make("smc-bs", {"k13": 1.0})
