"""Paths, trajectories and the flatness map against independent references.

Derivatives against central finite differences of the order below (error O(h²)); the
minimum-snap waypoints against their constraints and against feasible perturbations (the QP's
optimum cannot be improved); the flatness map against a hand computation and an open-loop
round trip through the model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import null_space

from quadtrack import dynamics, flatness
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.references import Helix, Lemniscate, Takeoff, Trajectory, Waypoints, Yaw
from quadtrack.references.paths import _row, _snap_cost

PAPER = QuadrotorParams.preset("paper")
SQUARE = [[0.0, 0.0, 2.0], [2.0, 0.0, 2.0], [2.0, 2.0, 2.0], [0.0, 2.0, 2.0], [0.0, 0.0, 2.0]]
H = 1e-4  # finite-difference step [s]

DEGREE = Waypoints.DEGREE
WAYPOINTS = {
    "waypoints": Waypoints(SQUARE, max_speed=1.0),
    "timed-waypoints": Waypoints([[0, 0, 0], [1, 2, 1], [3, 1, 0]], times=[0.0, 2.0, 5.0]),
    "stops": Waypoints(SQUARE, max_speed=1.0, stop=True),
    "one-leg": Waypoints([[0, 0, 1], [2, 1, 3]], times=[0.0, 1.5]),
}
PATHS = {
    "helix": Helix(1.0, 0.5, 0.1, center=(-1.0, 0.0, 1.0), phase=0.3),
    "circle": Helix(2.0, -1.5),
    "lemniscate": Lemniscate(4.0, 2.0, 4.5, center=(0.0, 0.0, 1.0), tilt=0.4),
    **WAYPOINTS,
}


def _fd_check(f: object, times: np.ndarray, orders: int) -> None:
    """Each derivative of ``f(t)`` (n, orders, ...) equals the central difference of the one
    below, to the O(h²) error of the difference scaled by the next derivative's size."""
    value = f(times)  # type: ignore[operator]
    ahead, behind = f(times + H), f(times - H)  # type: ignore[operator]
    for k in range(orders - 1):
        difference = (ahead[:, k] - behind[:, k]) / (2 * H)
        scale = 1.0 + np.abs(value[:, k + 1]).max()
        np.testing.assert_allclose(difference, value[:, k + 1], atol=1e-6 * scale, rtol=0)


@pytest.mark.parametrize("name", PATHS)
def test_path_derivatives_match_finite_differences(name: str) -> None:
    path = PATHS[name]
    end = min(path.duration, 12.0)
    # Inside the legs: a finite difference across a waypoint's knot sees two polynomials.
    times = np.linspace(0.05, end - 0.05, 157)
    _fd_check(path.derivatives, times, 5)


def test_helix_by_hand() -> None:
    p = Helix(2.0, 0.5, 0.1, center=(1.0, 2.0, 3.0), phase=math.pi / 2).derivatives(np.array([2.0]))
    angle = 0.5 * 2.0 + math.pi / 2
    np.testing.assert_allclose(p[0, 0], [1 + 2 * math.cos(angle), 2 + 2 * math.sin(angle), 3.2])
    np.testing.assert_allclose(p[0, 1], [-1 * math.sin(angle), math.cos(angle), 0.1])
    np.testing.assert_allclose(
        p[0, 4], [2 * 0.5**4 * math.cos(angle), 2 * 0.5**4 * math.sin(angle), 0]
    )


def test_lemniscate_peak_speed_is_through_the_centre() -> None:
    shape = Lemniscate(4.0, 2.0, 18.0)
    t = np.linspace(0.0, 18.0, 20001)
    speed = np.linalg.norm(shape.derivatives(t)[:, 1], axis=1)
    assert speed.max() == pytest.approx(shape.peak_speed, rel=1e-9)
    assert speed[0] == pytest.approx(shape.peak_speed, rel=1e-12)
    assert shape.peak_speed == pytest.approx(2 * math.pi / 18.0 * math.sqrt(8.0))


def _leg_derivative(w: Waypoints, leg: int, order: int, tau: float) -> np.ndarray:
    """``d^order p/dt^order`` of one leg's own polynomial at ``tau`` (0 or 1: its ends)."""
    duration = w.knots[leg + 1] - w.knots[leg]
    return np.asarray(_row(DEGREE, order, tau) @ w.coefficients[leg] / duration**order)


@pytest.mark.parametrize("name", WAYPOINTS)
def test_waypoints_pass_through_the_points_and_are_continuous_through_snap(name: str) -> None:
    """At every waypoint, both legs that meet there reach the point and agree in velocity
    through snap (with stops: both are at rest through snap); at both ends the path comes to
    rest through snap, matching the hold before its start and after its end."""
    w = WAYPOINTS[name]
    legs = len(w.points) - 1
    assert w.knots.size == legs + 1 and w.knots[0] == 0.0
    if w.times is not None:
        np.testing.assert_array_equal(w.knots, w.times)
    # The path as flown, at the knots: the waypoints, each at its time.
    np.testing.assert_allclose(w.derivatives(w.knots)[:, 0], w.points, rtol=0, atol=1e-9)
    for k in range(legs):
        np.testing.assert_allclose(_leg_derivative(w, k, 0, 0.0), w.points[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            _leg_derivative(w, k, 0, 1.0), w.points[k + 1], rtol=0, atol=1e-9
        )
    for k in range(legs - 1):
        for order in range(1, 5):
            size = 1.0 + np.abs(_leg_derivative(w, k, order, 1.0)).max()
            jump = _leg_derivative(w, k, order, 1.0) - _leg_derivative(w, k + 1, order, 0.0)
            assert np.abs(jump).max() <= 1e-9 * size, (k, order, jump)
            if w.stop:
                assert np.abs(_leg_derivative(w, k, order, 1.0)).max() <= 1e-9, (k, order)
    # Just before and after each end the path's derivatives agree (it holds at rest outside),
    # to 1e-6 of each derivative's largest size on the path (a jump would be of that size).
    largest = np.abs(w.derivatives(w.sample_times())).max(axis=(0, 2))
    step = 1e-9 * w.duration
    for end in (0.0, w.duration):
        near = w.derivatives(np.array([end - step, end, end + step]))
        np.testing.assert_allclose(near[:, 0], np.broadcast_to(near[1, 0], (3, 3)), atol=1e-12)
        for order in range(1, 5):
            assert np.abs(near[:, order]).max() <= 1e-6 * largest[order], (end, order, near)
    for order in range(1, 5):  # the polynomials themselves are at rest at the ends
        assert np.abs(_leg_derivative(w, 0, order, 0.0)).max() <= 1e-9, order
        assert np.abs(_leg_derivative(w, legs - 1, order, 1.0)).max() <= 1e-9, order
    # The path is not trivially at rest: it moves along each leg.
    middles = (w.knots[:-1] + w.knots[1:]) / 2
    assert np.linalg.norm(w.derivatives(middles)[:, 1], axis=1).min() > 0.1


def test_waypoints_are_the_minimum_of_the_snap_cost() -> None:
    """No feasible perturbation (in the null space of the constraints) lowers the cost."""
    w = Waypoints([[0, 0, 0], [1, 2, 1], [3, 1, 0], [4, 4, 2]], times=[0.0, 2.0, 3.5, 6.0])
    durations = np.diff(w.knots)
    width = DEGREE + 1

    def cost(c: np.ndarray) -> float:
        legs = c.reshape(-1, width)
        return float(
            sum(
                leg @ _snap_cost(DEGREE) @ leg / T**7
                for leg, T in zip(legs, durations, strict=True)
            )
        )

    rows = []
    for i in range(3):
        for tau in (0.0, 1.0):
            row = np.zeros(3 * width)
            row[i * width : (i + 1) * width] = _row(DEGREE, 0, tau)
            rows.append(row)
    for order in (1, 2, 3, 4):
        for leg, tau in ((0, 0.0), (2, 1.0)):
            row = np.zeros(3 * width)
            row[leg * width : (leg + 1) * width] = _row(DEGREE, order, tau)
            rows.append(row)
    for i in range(2):
        for order in range(1, 5):
            row = np.zeros(3 * width)
            row[i * width : (i + 1) * width] = _row(DEGREE, order, 1.0) / durations[i] ** order
            row[(i + 1) * width : (i + 2) * width] = (
                -_row(DEGREE, order, 0.0) / durations[i + 1] ** order
            )
            rows.append(row)
    directions = null_space(np.array(rows))
    assert directions.shape[1] == 3 * width - len(rows) == 8
    rng = np.random.default_rng(1)
    for axis in range(3):
        best = w.coefficients[:, :, axis].ravel()
        assert np.abs(np.array(rows) @ best).max() < 10  # sanity: it is the solved vector
        for _ in range(20):
            step = directions @ rng.normal(size=directions.shape[1])
            assert cost(best + 1e-3 * step) > cost(best)


def test_max_speed_sets_the_peak_speed() -> None:
    w = PATHS["waypoints"]
    t = np.linspace(0.0, w.duration, 40001)
    speed = np.linalg.norm(w.derivatives(t)[:, 1], axis=1)
    assert speed.max() == pytest.approx(1.0, rel=1e-4)


def test_waypoints_hold_still_outside_their_time() -> None:
    w = PATHS["waypoints"]
    p = w.derivatives(np.array([-1.0, w.duration + 1.0]))
    np.testing.assert_array_equal(p[0, 0], SQUARE[0])
    np.testing.assert_allclose(p[1, 0], SQUARE[-1], atol=1e-12)
    assert not np.any(p[:, 1:])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"points": [[0, 0, 0]], "max_speed": 1.0}, "at least 2 points"),
        ({"points": [[0, 0, 0], [0, 0, 0]], "max_speed": 1.0}, "points[1] repeats points[0]"),
        ({"points": SQUARE}, "exactly one of times and max_speed"),
        ({"points": SQUARE[:2], "times": [0.0, 1.0], "max_speed": 1.0}, "exactly one"),
        ({"points": SQUARE[:2], "times": [0.0]}, "one time per point"),
        ({"points": SQUARE[:2], "times": [1.0, 2.0]}, "must start at 0 and increase"),
        ({"points": SQUARE[:2], "max_speed": -1.0}, "max_speed must be > 0"),
        ({"points": [[0, 0]], "max_speed": 1.0}, "list of 3 numbers"),
    ],
)
def test_bad_waypoints_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises((ConfigurationError, ParameterError), match=None) as error:
        Waypoints(**kwargs)  # type: ignore[arg-type]
    assert message in str(error.value)


def test_takeoff_joins_the_path_through_snap() -> None:
    helix = PATHS["helix"]
    tr = Trajectory(helix, takeoff=Takeoff(2.5, start=(0.0, 0.0, 0.0)))
    joined = tr.position(np.array([2.5 - 1e-12, 2.5]))
    np.testing.assert_allclose(joined[0], joined[1], atol=1e-9)
    np.testing.assert_allclose(joined[1], helix.derivatives(np.zeros(1))[0], atol=1e-12)
    start = tr.position(np.array([-1.0, 0.0]))
    np.testing.assert_allclose(start[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(start[:, 1:], 0.0, atol=1e-12)
    _fd_check(tr.position, np.linspace(0.01, 2.49, 97), 5)


@pytest.mark.parametrize("mode", ["constant", "rate", "velocity"])
def test_trajectory_channels_match_finite_differences(mode: str) -> None:
    tr = Trajectory(PATHS["lemniscate"], Yaw(mode, value=0.2, rate=0.3))
    times = np.linspace(0.1, 8.0, 211)

    def channels(t: np.ndarray) -> np.ndarray:
        return tr.evaluate(t, PAPER).transpose(0, 2, 1)  # (n, 3 orders, 6 channels)

    _fd_check(channels, times, 3)


def test_velocity_yaw_faces_the_velocity_and_stays_continuous() -> None:
    tr = Trajectory(Helix(1.0, 0.5), Yaw("velocity"))
    t = np.linspace(0.0, 40.0, 4001)  # three turns: the heading keeps growing
    psi = tr.evaluate(t, PAPER)[:, 2]
    np.testing.assert_allclose(psi[:, 0], 0.5 * t + math.pi / 2, atol=1e-12)
    np.testing.assert_allclose(psi[:, 1], 0.5, atol=1e-12)
    np.testing.assert_allclose(psi[:, 2], 0.0, atol=1e-12)


def test_velocity_yaw_holds_its_heading_when_still() -> None:
    tr = Trajectory(PATHS["waypoints"], Yaw("velocity", value=0.5), Takeoff(3.0))
    t = np.linspace(0.0, 30.0, 3001)
    psi = tr.evaluate(t, PAPER)[:, 2]
    assert np.all(psi[t < 3.0] == [0.5, 0.0, 0.0])  # before moving: the given value
    end = tr.duration
    assert np.all(psi[t > end, 1:] == 0.0) and np.ptp(psi[t > end, 0]) == 0.0


def test_nominal_thrust_by_hand() -> None:
    """U1 = m |p̈ + D ṗ + g e3| at the helix's first point (ṗ = (0, rω, v_z), p̈ = (−rω², 0, 0))."""
    helix = Helix(1.0, 0.5, 0.1)
    p = helix.derivatives(np.zeros(1))
    yaw = np.zeros((1, 3))
    drag = 0.012 * 0.23 / 0.23  # K5 l / m, the same for x, y and z (K4 = K5 = K6)
    a = np.array([-0.25, drag * 0.5, 9.8 + drag * 0.1])
    nominal = flatness.nominal(p, yaw, PAPER)
    assert nominal.inputs[0, 0] == pytest.approx(0.23 * math.sqrt(a @ a), rel=1e-14)
    b3 = a / np.linalg.norm(a)
    assert nominal.state[0, 0] == pytest.approx(math.asin(-b3[1]), rel=1e-14)  # ψ = 0
    assert nominal.state[0, 2] == pytest.approx(math.atan2(b3[0], b3[2]), rel=1e-14)


def _round_trip_error(trajectory: Trajectory) -> float:
    """Largest position error over 10 s of the nominal inputs fed open loop (RK4, 1 ms)."""
    dt, n = 1e-3, 10_000
    stage_times = np.arange(2 * n + 1) * (dt / 2)
    position = trajectory.position(stage_times)
    yaw = trajectory.yaw.evaluate(stage_times, position)
    nominal = flatness.nominal(position, yaw, PAPER)
    u = nominal.inputs
    x = nominal.state[0].copy()
    worst = 0.0

    def f(state: np.ndarray, k: int) -> np.ndarray:
        return dynamics.derivatives(state, u[k], PAPER)

    for step in range(n):
        k = 2 * step
        k1 = f(x, k)
        k2 = f(x + 0.5 * dt * k1, k + 1)
        k3 = f(x + 0.5 * dt * k2, k + 1)
        k4 = f(x + dt * k3, k + 2)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, float(np.abs(x[[8, 10, 6]] - position[k + 2, 0]).max()))
    return worst


@pytest.mark.parametrize(
    "trajectory",
    [
        Trajectory(Helix(1.0, 0.5, 0.1, center=(-1.0, 0.0, 1.0)), Yaw("rate", rate=0.2)),
        Trajectory(Lemniscate(4.0, 2.0, 9.0, center=(0.0, 0.0, 1.0), tilt=0.3), Yaw("velocity")),
    ],
    ids=["helix", "figure8"],
)
def test_nominal_inputs_fly_the_path_open_loop(trajectory: Trajectory) -> None:
    assert _round_trip_error(trajectory) <= 1e-6


def test_flatness_refuses_free_fall() -> None:
    falling = np.zeros((1, 5, 3))
    falling[0, 2, 2] = -9.8  # p̈ = −g e3 at rest: no thrust at all
    with pytest.raises(ParameterError, match="zero thrust"):
        flatness.attitude(falling, np.zeros((1, 3)), PAPER)


def test_nominal_refuses_a_path_that_stops_a_rotor() -> None:
    """Facing the velocity on the fast figure-8 needs a yaw torque that stops rotor 2."""
    tr = Trajectory(Lemniscate(4.0, 2.0, 4.5), Yaw("velocity"))
    t = np.arange(0.0, 4.0, 5e-4)
    position = tr.position(t)
    with pytest.raises(ParameterError, match="needs a rotor to"):
        flatness.nominal(position, tr.yaw.evaluate(t, position), PAPER)


def test_waypoints_with_stops_fly_straight_legs_and_rest_at_each_point() -> None:
    w = Waypoints(SQUARE, max_speed=1.0, stop=True)
    t = np.linspace(0.0, w.duration, 8001)
    p = w.derivatives(t)
    # Each leg of the square runs along one axis: the other horizontal coordinate stays put.
    for k in range(4):
        inside = (t >= w.knots[k]) & (t <= w.knots[k + 1])
        fixed = 1 if k % 2 == 0 else 0
        np.testing.assert_allclose(p[inside, 0, fixed], SQUARE[k][fixed], atol=1e-12)
    for k in range(1, 4):
        for order in (1, 2, 3, 4):
            assert np.abs(_leg_derivative(w, k - 1, order, 1.0)).max() <= 1e-9
            assert np.abs(_leg_derivative(w, k, order, 0.0)).max() <= 1e-9
    assert np.linalg.norm(p[:, 1], axis=1).max() == pytest.approx(1.0, rel=1e-4)
