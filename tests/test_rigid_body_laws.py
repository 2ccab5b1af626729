"""The control laws on the rigid-body plant: every registered controller flies hover, Scenario I
and the helix on it, and the laws that solve the rotational equations for their inputs realise
there exactly what they command.

The references are independent of the laws' code: the commanded accelerations are written out
here from each law's formula (the geometric law's with SciPy's rotations and finite differences
of the reference attitude), and what the plant realises is its own derivative
(:func:`quadtrack.plants.rigid_body_derivative`): the body angular acceleration directly, and
the Euler-angle accelerations as a central difference of its measurement along that derivative.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import quadtrack as qt
from quadtrack import controllers, plants, scenarios
from quadtrack.controllers import NTSMC, STASMC, Geometric, GeometricGains, NTSMCGains, STASMCGains
from quadtrack.metrics import tracking_metrics
from quadtrack.scenarios import on_plant

# The laws compensate the rotors' gyroscopic torque with Ω_r estimated from the command before
# that compensation (kernels.laws._common.roll_pitch_inputs), on either plant; with the paper's
# Jr that estimate misses the realised acceleration by up to 1.7 % at these states (0.5 % for
# geometric). A negligible rotor inertia leaves the equations the laws solve exact, which is
# what is checked here.
PARAMS = qt.QuadrotorParams.preset("paper", Jr=1e-12)
RNG = np.random.default_rng(20)
N_STATES = 20


def random_state(rng: np.random.Generator) -> np.ndarray:
    """A rigid-body state: ZYX angles within ±0.6 rad, body rates ~ N(0, 1) rad/s, moving."""
    angles = rng.uniform(-0.6, 0.6, 3)  # phi, theta, psi
    q = Rotation.from_euler("ZYX", angles[::-1]).as_quat()  # scalar last
    hover = PARAMS.hover_rotor_speed
    return np.concatenate(
        [rng.normal(size=6), [q[3], q[0], q[1], q[2]], rng.normal(size=3), [hover] * 4,
         [angles[2]]]
    )  # fmt: skip


def random_reference(rng: np.random.Generator) -> np.ndarray:
    """Attitude channels (value, rate, acceleration) random, z, x, y at rest."""
    ref = np.zeros(18)
    ref[[0, 3, 6]] = rng.uniform(-0.5, 0.5, 3)
    ref[[1, 4, 7]] = rng.normal(size=3)
    ref[[2, 5, 8]] = rng.normal(size=3)
    ref[9] = 1.0
    return ref


def fly(controller: Any, state: np.ndarray, ref: np.ndarray, memory: np.ndarray) -> np.ndarray:
    """The plant's derivative under the command the law gives at ``state`` (on the rigid body)."""
    bound = controller.bind(PARAMS, "coupled").for_plant("rigid-body")
    measured = plants.measure(state)[0]
    u, _ = bound.law(0.0, tuple(measured), tuple(ref), tuple(bound.gains), tuple(memory))
    return plants.rigid_body_derivative(state, np.array(u[:4]), PARAMS)[0]


def realised_euler_accelerations(state: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``d/dt`` of the measured Euler rates along the plant's motion, by central difference."""
    h = 1e-6
    rates = plants.measure(np.stack([state + h * f, state - h * f]))[:, [1, 3, 5]]
    return (rates[0] - rates[1]) / (2 * h)


def vee(m: np.ndarray) -> np.ndarray:
    """The vector of the skew part of ``m``: ``[w]× = (m − mᵀ)/2``."""
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def geometric_command(state: np.ndarray, ref: np.ndarray, k: GeometricGains) -> np.ndarray:
    """Lee et al.'s Ω̇_c in attitude mode, from the rotation and body rates of the plant state
    and the reference attitude's rotation, differentiated numerically."""
    r = Rotation.from_quat(state[[7, 8, 9, 6]]).as_matrix()
    omega = state[10:13]

    def rd(t: float) -> np.ndarray:
        eta = ref[[0, 3, 6]] + ref[[1, 4, 7]] * t + 0.5 * ref[[2, 5, 8]] * t * t
        return Rotation.from_euler("ZYX", eta[::-1]).as_matrix()

    h = 1e-4
    r_d = rd(0.0)
    omega_d = vee(r_d.T @ (rd(h) - rd(-h)) / (2 * h))  # Ṙ_d = R_d [Ω_d]×
    # d/dt (R_dᵀ Ṙ_d) = Ṙ_dᵀ Ṙ_d + R_dᵀ R̈_d, the first term symmetric.
    domega_d = vee(r_d.T @ (rd(h) - 2 * r_d + rd(-h)) / h**2)
    e_r = vee(r_d.T @ r)  # ½ (R_dᵀR − RᵀR_d)^∨
    relative = r.T @ r_d
    e_w = omega - relative @ omega_d
    kr = np.array([k.kr_att, k.kr_att, k.kr_yaw])
    kw = np.array([k.komega_att, k.komega_att, k.komega_yaw])
    return -kr * e_r - kw * e_w - np.cross(omega, relative @ omega_d) + relative @ domega_d


def channels(state: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, ...]:
    """Measured (q, q̇) and reference (q_d, q̇_d, q̈_d) of roll, pitch and yaw."""
    x = plants.measure(state)[0]
    return x[[0, 2, 4]], x[[1, 3, 5]], ref[[0, 3, 6]], ref[[1, 4, 7]], ref[[2, 5, 8]]


def sta_smc_command(state: np.ndarray, ref: np.ndarray, v: np.ndarray) -> np.ndarray:
    """η̈_c = q̈_d − α s − α² z − k1 |s|^½ sign(s) + v, z = q_d − q, s = q̇ − q̇_d − α z."""
    k = STASMCGains()
    q, dq, qd, dqd, ddqd = channels(state, ref)
    alpha = np.array([k.alpha_att, k.alpha_att, k.alpha_yaw])
    k1 = np.array([k.k1_att, k.k1_att, k.k1_yaw])
    z = qd - q
    s = dq - dqd - alpha * z
    return ddqd - alpha * s - alpha**2 * z - k1 * np.sqrt(np.abs(s)) * np.sign(s) + v


def ntsmc_command(state: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """η̈_c = q̈_d − |ė|^(2−r) sign(ė)/(β r) − k sat(s/Φ) − λ s, s = e + β |ė|^r sign(ė)."""
    k = NTSMCGains()
    q, dq, qd, dqd, ddqd = channels(state, ref)
    beta = np.array([k.beta_att, k.beta_att, k.beta_yaw])
    gain = np.array([k.k_att, k.k_att, k.k_yaw])
    lam = np.array([k.lam_att, k.lam_att, k.lam_yaw])
    r = k.power
    e, de = q - qd, dq - dqd
    s = e + beta * np.abs(de) ** r * np.sign(de)
    sat = np.clip(s / k.boundary_layer, -1.0, 1.0)
    return ddqd - np.abs(de) ** (2 - r) * np.sign(de) / (beta * r) - gain * sat - lam * s


def assert_close(got: np.ndarray, want: np.ndarray) -> None:
    """rtol 1e-6 of the vector's size (a component may be near 0)."""
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6 * float(np.abs(want).max()))


def test_geometric_realises_its_body_acceleration_on_the_rigid_body() -> None:
    rng = np.random.default_rng(21)
    for _ in range(N_STATES):
        state, ref = random_state(rng), random_reference(rng)
        f = fly(Geometric(position_control=False), state, ref, np.zeros(12))
        assert_close(f[10:13], geometric_command(state, ref, GeometricGains()))


@pytest.mark.parametrize("law", ["sta-smc", "ntsmc"])
def test_sliding_mode_laws_realise_their_euler_accelerations_on_the_rigid_body(law: str) -> None:
    # Their sliding variables are in Euler angles, so they command η̈; on the rigid body the law
    # must turn it into the body acceleration Ω̇ = W η̈ + Ẇ η̇ and the torque that gives it.
    rng = np.random.default_rng(22)
    for _ in range(N_STATES):
        state, ref = random_state(rng), random_reference(rng)
        if law == "sta-smc":
            v = rng.normal(size=3)
            f = fly(STASMC(position_control=False), state, ref, np.r_[v, np.zeros(9)])
            want = sta_smc_command(state, ref, v)
        else:
            f = fly(NTSMC(position_control=False), state, ref, np.zeros(12))
            want = ntsmc_command(state, ref)
        assert_close(realised_euler_accelerations(state, f), want)


def test_only_the_rigid_body_sets_the_plant_flag() -> None:
    bound = Geometric().bind(PARAMS, "coupled")
    assert bound.for_plant("euler") is bound
    assert bound.plant_slot is not None and bound.gains[bound.plant_slot] == 0.0
    rigid = bound.for_plant("rigid-body")
    assert rigid.gains[bound.plant_slot] == 1.0 and bound.gains[bound.plant_slot] == 0.0
    pd = controllers.make("pd").bind(PARAMS, "coupled")
    assert pd.for_plant("rigid-body") is pd  # a law that flies both plants alike


# ---------------------------------------------------------------------------------------------
# Every controller on the rigid body

NO_XY_LOOP = {"pd"}  # controllers/pd.py: "x and y are not controlled"


def runs(name: str) -> dict[str, qt.SimResult]:
    """Hover (back to (0, 0, 1) m from a tilted start there, at rest), Scenario I and the
    helix, on the rigid body."""
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6]] = (0.3, -0.2, 0.4, 1.0)
    hover_run = qt.simulate(
        controllers.make(name), initial_state=x0, reference=qt.Reference.constant(z=1.0),
        duration=5.0, record_every=10, plant="rigid-body",
    )  # fmt: skip
    return {
        "hover": hover_run,
        "I": on_plant(scenarios.load("I"), "rigid-body").run(name),
        "helix": on_plant(scenarios.load("helix"), "rigid-body").run(name),
    }


@pytest.mark.parametrize("name", list(controllers.REGISTRY))
def test_every_controller_flies_hover_scenario_one_and_the_helix_on_the_rigid_body(
    name: str,
) -> None:
    for case, r in runs(name).items():
        assert r.statuses() == [qt.Status.COMPLETED], f"{name} on {case}: {r.message()}"
        final = r.state[-1]
        target = r.reference[-1, :, 0]  # (phi, theta, psi, z, x, y)
        if case == "helix":
            error = tracking_metrics(r, 3.0)["rms_position_error_m"]
            if name in NO_XY_LOOP:
                assert error > 1.0  # it holds its altitude and drifts off the circle
            else:
                assert error < 5e-3, name
            continue
        # z, φ, θ, ψ (and x, y where the law controls them) on their final references.
        measured = [6, 0, 2, 4] + ([] if name in NO_XY_LOOP else [8, 10])
        np.testing.assert_allclose(
            final[measured], target[[3, 0, 1, 2, 4, 5]][: len(measured)], atol=2e-2,
            err_msg=f"{name} on {case}",
        )  # fmt: skip
