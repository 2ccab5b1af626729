"""Rotor drag (the H-force) on the rigid-body plant: the force, its projection, the steady tilt
it gives in wind, and that a vehicle without it flies as before, bit for bit.

Each rotor at speed Omega_i drags the velocity relative to the air, ``v_a = v - w``, by
``k_d |Omega_i|`` in the rotor plane and by ``k_z |Omega_i|`` along the body z axis ``b3``:
summed, ``F = -S (k_d (v_a - (b3 . v_a) b3) + k_z (b3 . v_a) b3)`` with ``S = sum |Omega_i|``
(:mod:`quadtrack.kernels.rigid_body`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import plants, scenarios
from quadtrack.controllers import LQR, Geometric
from quadtrack.engine.stepper import Stepper
from quadtrack.errors import ParameterError, ScenarioError
from quadtrack.wind import Gust, Wind

HUMMINGBIRD = qt.QuadrotorParams.preset("hummingbird")  # K4..K6 = 0: only its rotors drag
LEVEL = (1.0, 0.0, 0.0, 0.0)


def _state(attitude: tuple[float, ...], velocity: tuple[float, ...], speeds: object) -> np.ndarray:
    """A rigid-body state at the origin with the given quaternion, velocity and rotor speeds."""
    y = np.zeros(18)
    y[3:6] = velocity
    y[6:10] = attitude
    y[13:17] = speeds
    return y


def _hover_inputs(p: qt.QuadrotorParams) -> np.ndarray:
    return np.array([p.m * p.g, 0.0, 0.0, 0.0])


def _acceleration(p: qt.QuadrotorParams, y: np.ndarray, wind: object = None) -> np.ndarray:
    """dv/dt of the compiled plant at state ``y`` under the hover command [m/s^2]."""
    return plants.rigid_body_derivative(y, _hover_inputs(p), p, wind)[0, 3:6]


# ---- the force ----------------------------------------------------------------------------------


@pytest.mark.parametrize("motors", ["lagged", "instant"])
@pytest.mark.parametrize("air", ["moving through still air", "hovering in wind"])
def test_a_level_vehicle_is_dragged_by_its_rotors_summed_speed(motors: str, air: str) -> None:
    # Level (b3 = e3): the in-plane part is the horizontal velocity, the axial part vz. With a
    # lag the speeds are the rotor states (unequal here); instant rotors turn at the speeds the
    # hover command asks for, whatever the (unused) rotor states say.
    relative = np.array([1.5, -0.7, 0.4])
    still = air == "moving through still air"
    v, w = (relative, np.zeros(3)) if still else (np.zeros(3), -relative)
    hover = HUMMINGBIRD.hover_rotor_speed
    if motors == "lagged":
        p, speeds = HUMMINGBIRD, hover * np.array([0.9, 1.05, 1.15, 0.95])
        y = _state(LEVEL, tuple(v), speeds)
    else:
        p, speeds = dataclasses.replace(HUMMINGBIRD, tau_m=0.0), np.full(4, hover)
        y = _state(LEVEL, tuple(v), np.zeros(4))
    s = speeds.sum()
    thrust = p.b * np.sum(speeds**2)
    expected = np.array([
        -p.k_d * s * relative[0] / p.m,
        -p.k_d * s * relative[1] / p.m,
        thrust / p.m - p.g - p.k_z * s * relative[2] / p.m,
    ])  # fmt: skip
    np.testing.assert_allclose(_acceleration(p, y, w), expected, rtol=1e-12, atol=0)
    assert abs(expected[0]) > 0.5  # the drag is a real acceleration, not rounding


def _rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """``Rz(psi) Ry(theta) Rx(phi)``, built by hand."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.mark.parametrize("k_z", [0.0, HUMMINGBIRD.k_z])
def test_a_tilted_rotor_plane_drags_the_velocity_projected_into_it(k_z: float) -> None:
    # The drag alone: the derivative with rotor drag less the one without (same state, same
    # thrust). With k_z = 0 it has no part along b3; k_z drags that part, and only that.
    angles = (0.3, -0.4, 0.7)
    attitude = tuple(plants.quaternion(*(np.array([a]) for a in angles))[0])
    v = np.array([2.0, -1.0, 1.5])
    p = dataclasses.replace(HUMMINGBIRD, k_z=k_z)
    speeds = p.hover_rotor_speed * np.array([1.0, 1.1, 0.95, 1.02])
    y = _state(attitude, tuple(v), speeds)
    drag = _acceleration(p, y) - _acceleration(dataclasses.replace(p, k_d=0.0, k_z=0.0), y)
    b3 = _rotation(*angles)[:, 2]
    s = speeds.sum()
    in_plane = v - (b3 @ v) * b3
    expected = -p.k_d * s * in_plane / p.m - k_z * s * (b3 @ v) * b3 / p.m
    np.testing.assert_allclose(drag, expected, rtol=1e-12, atol=0)
    along = drag @ b3
    if k_z == 0.0:
        assert abs(along) <= 1e-14 * np.linalg.norm(drag)
    else:
        assert along == pytest.approx(-k_z * s * (b3 @ v) / p.m, rel=1e-12)
    # The projection matters here: v has a large part along b3.
    assert np.linalg.norm(in_plane - v) > 0.3 * np.linalg.norm(v)


# ---- the steady tilt in wind --------------------------------------------------------------------


def _balance(p: qt.QuadrotorParams, w: np.ndarray) -> tuple[float, float, float]:
    """``(phi, theta, Omega)`` of a vehicle at rest in steady wind ``w`` (yaw 0).

    At rest ``v_a = -w`` and the rotors turn equally fast (no torque is needed), S = 4 Omega.
    In the rotor plane the drag ``k_d S P w`` balances gravity's part ``-m g P e3``:
    ``P (m g e3 - k_d S w) = 0``, so ``b3`` is along ``m g e3 - k_d S w`` (for a horizontal
    wind ``m g tan(tilt) = k_d S |w|``). Along ``b3`` the thrust carries the rest:
    ``4 b Omega^2 = m g b3_z - k_z S (b3 . w)``. Solved by fixed-point iteration on Omega.
    """
    omega = p.hover_rotor_speed
    for _ in range(100):
        s = 4.0 * omega
        n = np.array([0.0, 0.0, p.m * p.g]) - p.k_d * s * w
        b3 = n / np.linalg.norm(n)
        omega = math.sqrt((p.m * p.g * b3[2] - p.k_z * s * (b3 @ w)) / (4.0 * p.b))
    # b3 = (c phi s theta, -s phi, c phi c theta) at psi = 0.
    return math.asin(-b3[1]), math.atan2(b3[0], b3[2]), omega


def test_steady_wind_tilts_a_drag_free_body_by_its_rotor_drag() -> None:
    # The hummingbird's K4..K6 are 0: its rotors are all the wind acts on. The LQR holds it
    # (downwind of its reference: it has no integral action), at rest, leaning into the wind.
    w = np.array([4.0, -3.0, 0.0])
    r = LQR()
    run = qt.simulate(r, params=HUMMINGBIRD, plant="rigid-body", wind=Wind(steady=tuple(w)),
                      duration=20.0, record_every=1000)  # fmt: skip
    assert run.statuses()[0].name == "COMPLETED"
    final, speeds = run.state[-1], run.rotor_speeds[-1]
    # After 20 s the transient is down to rounding (after 10 s it was 7e-9 of phi); measured
    # here: rates 1.3e-14, relative errors 1.4e-15 (phi), 4.1e-15 (theta), 2.2e-16 (speeds),
    # 3.1e-15 (the balance), and no more than 1.2e-14 after 30 s.
    np.testing.assert_allclose(final[[1, 3, 5, 7, 9, 11]], 0.0, atol=1e-13)  # at rest
    phi, theta, omega = _balance(HUMMINGBIRD, w)
    np.testing.assert_allclose([final[0], final[2]], [phi, theta], rtol=1e-13)
    np.testing.assert_allclose(speeds, omega, rtol=1e-13)
    # The balance in the brief's form, from the run's own numbers: m g tan(tilt) = k_d S |w|.
    b3 = _rotation(final[0], final[2], final[4])[:, 2]
    tilt = math.acos(b3[2])
    p, wind_speed = HUMMINGBIRD, np.linalg.norm(w)
    assert p.m * p.g * math.tan(tilt) == pytest.approx(p.k_d * speeds.sum() * wind_speed, rel=1e-13)
    assert tilt > 0.2  # a real lean: 13.3 deg


# ---- the Stepper shares the plant ---------------------------------------------------------------


def test_the_stepper_slows_a_coasting_vehicle_at_the_rotor_drag_rate() -> None:
    # Level at hover thrust and moving at vx through still air: dvx/dt = -(k_d S / m) vx with
    # S = 4 Omega_hover constant, so vx = v0 exp(-k_d S t / m).
    x0 = np.zeros(12)
    x0[9] = 2.0
    stepper = Stepper(1, params=HUMMINGBIRD, plant="rigid-body", initial_state=x0)
    stepper.step(stepper.hover_command(), 1000)
    rate = HUMMINGBIRD.k_d * 4.0 * HUMMINGBIRD.hover_rotor_speed / HUMMINGBIRD.m
    assert stepper.state[0, 9] == pytest.approx(2.0 * math.exp(-rate * 1.0), rel=1e-12)
    assert stepper.state[0, 9] < 1.3  # it slowed by a third


# ---- no rotor drag: as before, bit for bit ------------------------------------------------------

START = np.zeros(12)
START[[0, 2, 6, 8, 10]] = 0.1, -0.1, 1.2, 0.2, -0.2
WIND = Wind(steady=(3.0, -1.0, 0.2), gusts=(Gust(0.3, 0.4, (1.0, 2.0, -0.5)),))


def _record(name: str, wind: Wind | None, **fields: float) -> np.ndarray:
    vehicle = qt.QuadrotorParams.preset(name, **fields)
    run = qt.simulate(Geometric(), params=vehicle, plant="rigid-body", initial_state=START,
                      wind=wind, duration=1.0)  # fmt: skip
    assert run.statuses()[0].name == "COMPLETED"
    return np.ascontiguousarray(run.state, dtype="<f8")


# The final states of these runs (Geometric, 1 s), made with the plant as it was before it had
# rotor drag: px4-sih-1kg in wind (its K4..K6 drag), the hummingbird in still air.
BEFORE = {
    "px4-sih-1kg": [0.061217659808726434, -0.2275991218045898, -0.1151744658705577,
                    -0.38044552166470436, 0.180972147922139, -0.913417152601054,
                    0.050719857606252465, -0.22859880895048412, 0.25541687419716996,
                    0.6192868203273687, 0.0756303080277423, 0.33191887697211886],
    "hummingbird": [0.07108542946462812, -0.2732196813558105, 0.039725530707459426,
                    -0.12344265927101572, 0.0018997739654435042, 0.011548400341388878,
                    0.1520298715145714, -0.4090375166457197, -0.02437201917010168,
                    -0.05627717586287847, 0.11883754886168603, -0.001881084156427711],
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_without_rotor_drag_the_plant_is_the_one_before_it(name: str) -> None:
    wind = WIND if name == "px4-sih-1kg" else None
    states = _record(name, wind, k_d=0.0, k_z=0.0)
    # Bit for bit on the machine that recorded them; the tolerance is another CPU's rounding
    # (numba compiles for the host: fused multiply-adds where it has them), far below what any
    # force left in the plant would move them (1 s of flight).
    np.testing.assert_allclose(states[-1], BEFORE[name], rtol=1e-12, atol=1e-14)


def test_wind_reaches_a_body_without_drag_through_its_rotors_only() -> None:
    # K4..K6 = 0 and no rotor drag: nothing of the wind reaches the body, bit for bit.
    still = _record("hummingbird", None, k_d=0.0, k_z=0.0)
    assert np.array_equal(_record("hummingbird", WIND, k_d=0.0, k_z=0.0), still)
    # With the preset's rotor drag it does: blown downwind, +x, by the 3 m/s wind.
    windy = _record("hummingbird", WIND)
    assert windy[-1, 8] - _record("hummingbird", None)[-1, 8] > 0.05


# ---- the fields ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"k_d": -1e-4}, "QuadrotorParams.k_d must be >= 0, got -0.0001"),
        ({"k_z": float("nan")}, "QuadrotorParams.k_z must be finite, got nan"),
        ({"k_d": "1e-4"}, "QuadrotorParams.k_d must be a real number, got str '1e-4'"),
        ({"k_z": True}, "QuadrotorParams.k_z must be a real number, got bool True"),
    ],
)
def test_bad_rotor_drag_is_refused_naming_the_field(fields: dict, message: str) -> None:
    with pytest.raises(ParameterError) as raised:
        qt.QuadrotorParams.preset("hummingbird", **fields)
    assert str(raised.value) == message


def test_a_rotor_drag_faster_than_the_attitude_is_refused_at_the_time_scale() -> None:
    # The Crazyflie at hover damps a velocity by 4 k_d Omega_hover; the hummingbird's k_d on it
    # leaves m/(4 k_d Omega_hover) = 0.0374 s, just above its attitude time scale 0.0365 s.
    cf = qt.QuadrotorParams.preset("crazyflie-2.1")
    limit = cf.m / (4.0 * cf.hover_rotor_speed * cf.attitude_time_scale)
    assert qt.QuadrotorParams.preset("crazyflie-2.1", k_d=HUMMINGBIRD.k_d).k_d < limit
    qt.QuadrotorParams.preset("crazyflie-2.1", k_z=0.999 * limit)  # just inside
    with pytest.raises(ParameterError, match=r"^QuadrotorParams.k_z must leave a drag time "
                       r"constant m/\(4 k_z Omega_hover\) longer than the attitude time scale "
                       r"sqrt\(min\(Ix, Iy\) / \(l m g\)\) = 0.0365 s at the hover rotor speed "
                       r"Omega_hover = 1516 rad/s, got k_z = 0.001 N s\^2/m: m/\(4 k_z "
                       r"Omega_hover\) = 0.00445 s$"):  # fmt: skip
        qt.QuadrotorParams.preset("crazyflie-2.1", k_z=1e-3)


def _vehicle_table(**table: object) -> qt.QuadrotorParams:
    data = {"name": "t", "duration": 0.1, "plant": "rigid-body", "controllers": ["pd"],
            "vehicle": table}  # fmt: skip
    return scenarios.parse(data, "t").params


def test_a_vehicle_table_gives_rotor_drag_or_leaves_it_at_none() -> None:
    assert _vehicle_table(preset="hummingbird").k_d == 1.19e-4  # the preset's
    assert _vehicle_table(preset="hummingbird", k_d=0.0, k_z=1e-4).k_z == 1e-4
    # A table without a preset gives every field but those with a default: no rotor drag.
    full = {f: getattr(qt.QuadrotorParams.preset("paper"), f) for f in ("m", "Ix", "Iy", "Iz",
            "b", "d", "Jr", "l", "g", "K1", "K2", "K3", "K4", "K5", "K6")}  # fmt: skip
    assert (_vehicle_table(**full).k_d, _vehicle_table(**full).k_z) == (0.0, 0.0)
    assert _vehicle_table(**full, k_d=1e-4).k_d == 1e-4
    with pytest.raises(ScenarioError, match=r"vehicle\.k_d: must be >= 0, got -1\.0$"):
        _vehicle_table(preset="hummingbird", k_d=-1.0)
