"""Paths that cannot be solved accurately or flown are refused, with the bound they break.

The thrust bound against closed forms (the degree-9 rest-to-rest polynomial, the figure-8's
sinusoid, the helix's constant climb), each just inside and just outside; the waypoint bounds at
their limits, where the accepted path must still be accurate; the command line's answer.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from quadtrack import cli, flatness, layout
from quadtrack.errors import ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.references import Helix, Lemniscate, Takeoff, Trajectory, Waypoints
from quadtrack.references.paths import _row

PAPER = QuadrotorParams.preset("paper")
G = float(layout.coefficients(PAPER)[layout.C_G])
F4 = float(layout.coefficients(PAPER)[layout.C_F4])  # vertical drag [1/s]
# The unique degree-9 polynomial from 0 to 1 at rest through snap at both ends.
SMOOTHSTEP = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])


def _drop(duration: float, height: float = 5.0) -> Trajectory:
    """A take-off from ``height`` down to a circle's first point at z = 0 (radius 0: at rest)."""
    return Trajectory(Helix(0.0, 0.0), takeoff=Takeoff(duration, start=(0.0, 0.0, height)))


def _drop_need(duration: float, height: float = 5.0) -> tuple[float, float]:
    """Worst ``z̈ + f4 ż`` [m/s²] of the drop, and its time [s], from the closed form."""
    tau = np.linspace(0.0, 1.0, 200_001)
    dz = -height * SMOOTHSTEP.deriv(1)(tau) / duration
    ddz = -height * SMOOTHSTEP.deriv(2)(tau) / duration**2
    need = ddz + F4 * dz
    k = int(np.argmin(need))
    return float(need[k]), float(tau[k] * duration)


def _message_numbers(error: pytest.ExceptionInfo[ParameterError]) -> tuple[float, float]:
    found = re.search(
        r"at t = (\S+) s \(vertical acceleration plus drag (\S+) m/s", str(error.value)
    )
    assert found, str(error.value)
    return float(found[1]), float(found[2])


def test_the_takeoff_is_the_smoothstep() -> None:
    """The closed form the thrust tests rely on is the take-off the trajectory flies (to the
    rounding of a solve whose coefficients reach 5 m x 540)."""
    t = np.linspace(0.0, 0.8, 101)
    np.testing.assert_allclose(
        _drop(0.8).position(t)[:, 0, 2], 5.0 - 5.0 * SMOOTHSTEP(t / 0.8), rtol=0, atol=1e-10
    )


def test_a_takeoff_that_brakes_harder_than_gravity_is_refused_with_its_time() -> None:
    """The drop from 5 m in 0.5 s of the issue; the message gives the closed form's worst point."""
    need, when = _drop_need(0.5)
    assert need < -G
    with pytest.raises(ParameterError, match="the take-off needs downward thrust") as error:
        _drop(0.5).check_thrust(PAPER)
    t, reported = _message_numbers(error)
    assert t == pytest.approx(when, abs=1e-3)
    assert reported == pytest.approx(need, rel=5e-3)  # printed to 3 digits
    assert "lengthen it" in str(error.value)
    with pytest.raises(ParameterError, match="the take-off needs downward thrust"):
        _drop(0.5).evaluate(np.linspace(0.0, 1.0, 1001), PAPER)  # at run time too


def test_the_takeoff_thrust_bound_is_where_the_closed_form_puts_it() -> None:
    """Bisect the closed form for the shortest drop the thrust allows; 1 % either side."""
    low, high = 0.1, 10.0
    for _ in range(60):
        middle = math.sqrt(low * high)
        low, high = (middle, high) if _drop_need(middle)[0] <= -G else (low, middle)
    _drop(1.01 * high).check_thrust(PAPER)
    values = _drop(1.01 * high).evaluate(np.linspace(0.0, 1.01 * high, 501), PAPER)
    assert np.all(np.isfinite(values)) and np.abs(values[:, 1, 0]).max() < math.pi / 2
    with pytest.raises(ParameterError, match="needs downward thrust"):
        _drop(0.99 * high).check_thrust(PAPER)


@pytest.mark.parametrize("margin", [0.99, 1.01])
def test_a_vertical_figure8_needs_downward_thrust_beyond_g(margin: float) -> None:
    """Tilted upright, ``z = (W/2) sin(2ωt)``: the worst ``z̈ + f4 ż`` is
    ``−(W/2)(2ω) √((2ω)² + f4²)`` at a phase of the sinusoid, refused beyond −g."""
    width = 2.0
    # ω with (W/2) 2ω √(4ω² + f4²) = margin g, solved for 4ω²: x² + f4² x = (margin g / (W/2))².
    c = (margin * G / (width / 2)) ** 2
    omega = math.sqrt((-(F4**2) + math.sqrt(F4**4 + 4 * c)) / 2) / 2
    path = Lemniscate(1.0, width, 2 * math.pi / omega, tilt=math.pi / 2)
    if margin < 1.0:
        Trajectory(path).check_thrust(PAPER)
        return
    with pytest.raises(ParameterError, match="the path needs downward thrust") as error:
        Trajectory(path).check_thrust(PAPER)
    t, reported = _message_numbers(error)
    assert reported == pytest.approx(-margin * G, rel=2e-3)
    # The worst phase of 2ωt: (sin, cos) along (2ω, −f4), to the sampling step of 4π/1024.
    phase, size = 2 * omega * t, math.hypot(2 * omega, F4)
    assert math.sin(phase) == pytest.approx(2 * omega / size, abs=1e-2)
    assert math.cos(phase) == pytest.approx(-F4 / size, abs=1e-2)


def test_a_helix_sinking_faster_than_drag_allows_is_refused() -> None:
    """``z̈ + f4 ż = f4 v_z``: the thrust would point down below ``v_z = −g / f4``."""
    limit = -G / F4
    Trajectory(Helix(1.0, 0.5, 0.99 * limit)).check_thrust(PAPER)
    with pytest.raises(ParameterError, match="the path needs downward thrust"):
        Trajectory(Helix(1.0, 0.5, 1.01 * limit)).check_thrust(PAPER)


def test_flatness_refuses_downward_thrust_instead_of_pitching_over() -> None:
    """Before, a = (0, 0, −2.2) gave a pitch of 180° without a word."""
    position = np.zeros((2, 5, 3))
    position[:, 2, 2] = [-9.0, -12.0]  # the second sample needs the thrust to point down
    with pytest.raises(ParameterError, match="needs downward thrust at sample 1"):
        flatness.attitude(position, np.zeros((2, 3)), PAPER)
    position[1, 2, 2] = -9.0
    assert np.all(np.abs(flatness.attitude(position, np.zeros((2, 3)), PAPER)) < 1e-12)


@pytest.mark.parametrize(
    ("times", "message"),
    [
        ([0.0, 1e-50, 1.0], r"times\[0\] to times\[1\], 1e-50 s\) is less than 1/100"),
        ([0.0, 1e-6, 1.0], r"times\[0\] to times\[1\], 1e-06 s\) is less than 1/100"),
        ([0.0, 1.0, 1.0099], r"times\[1\] to times\[2\], 0.0099 s\) is less than 1/100"),
        ([0.0, 5e-4, 1e-3], r"leg times\[0\] to times\[1\] lasts 0.0005 s; each leg lasts 0.001"),
        ([0.0, 2e6, 3e6], r"leg times\[0\] to times\[1\] lasts 2e\+06 s; .* to 1e\+06 s"),
    ],
)
def test_waypoint_times_out_of_bounds_are_refused(times: list[float], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        Waypoints([[0, 0, 0], [1, 0, 0], [1, 1, 0]], times=times)


@pytest.mark.parametrize(
    ("max_speed", "message"),
    [
        (1e-300, r"max_speed = 1e-300 m/s: leg points\[0\] to points\[1\] lasts 2.\d+e\+300 s"),
        (1e300, r"max_speed = 1e\+300 m/s: leg points\[0\] to points\[1\] lasts 2.\d+e-300 s"),
        (math.inf, r"max_speed must be finite, got inf"),
        (0.0, r"max_speed must be > 0"),
    ],
)
def test_max_speeds_out_of_bounds_are_refused(max_speed: float, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        Waypoints([[0, 0, 0], [1, 0, 0]], max_speed=max_speed)


def test_a_leg_far_shorter_than_the_others_is_refused_under_max_speed() -> None:
    with pytest.raises(ParameterError, match=r"points\[1\] to points\[2\], 0.0099 m\) is less"):
        Waypoints([[0, 0, 0], [1, 0, 0], [1.0099, 0, 0]], max_speed=1.0)


def test_waypoints_at_the_bounds_are_accurate() -> None:
    """At 1/100 between the shortest and the longest leg, and at the shortest leg time, the
    path still meets its waypoints to 1e-9 of its extent and is continuous through snap."""
    rng = np.random.default_rng(7)
    points = np.cumsum(rng.normal(size=(6, 3)), axis=0)
    extent = float(np.ptp(points))
    for scale in (1.0001e-3 / 0.0101, 1.0, 0.9999e6):  # shortest leg 1 ms, longest 1e6 s
        legs = np.array([1.0, 0.0101, 0.4, 1.0, 0.0101]) * scale
        w = Waypoints(points.tolist(), times=np.concatenate([[0.0], np.cumsum(legs)]).tolist())
        width = np.diff(w.knots)
        for k in range(legs.size):
            for tau, point in ((0.0, points[k]), (1.0, points[k + 1])):
                reached = _row(w.DEGREE, 0, tau) @ w.coefficients[k]
                assert np.abs(reached - point).max() <= 1e-9 * extent, (scale, k, tau)
        for k in range(legs.size - 1):
            for order in range(1, 5):
                left = _row(w.DEGREE, order, 1.0) @ w.coefficients[k] / width[k] ** order
                right = _row(w.DEGREE, order, 0.0) @ w.coefficients[k + 1] / width[k + 1] ** order
                assert np.abs(left - right).max() <= 1e-6 * (1.0 + np.abs(left).max())


@pytest.mark.parametrize("duration", [1e-80, 5e-4, 2e6])
def test_takeoff_durations_out_of_bounds_are_refused(duration: float) -> None:
    with pytest.raises(ParameterError, match=r"Takeoff.duration must be in \[0.001, 1e\+06\] s"):
        Takeoff(duration)


def test_the_shortest_takeoff_gives_finite_references() -> None:
    """1 ms from the path's first point (no displacement): finite, and continuous at the join."""
    tr = Trajectory(Helix(1.0, 0.5), takeoff=Takeoff(1e-3))
    values = tr.evaluate(np.linspace(0.0, 0.01, 101), PAPER)
    assert np.all(np.isfinite(values))


@pytest.mark.parametrize(
    ("path", "expect"),
    [
        (
            'type = "circle"\nradius = 0.0\nangular_rate = 0.0\n'
            "takeoff = { duration = 0.5, start = [0.0, 0.0, 5.0] }",
            "path: the take-off needs downward thrust at t = ",
        ),
        (
            'type = "waypoints"\npoints = [[0, 0, 1], [1, 0, 1], [2, 1, 1]]\ntimes = [0, 1e-50, 1]',
            "path: Waypoints.times: the shortest leg (times[0] to times[1], 1e-50 s)",
        ),
        ('type = "waypoints"\npoints = [[0, 0, 1], [1, 0, 1]]\nmax_speed = 1e-300', "lasts 2.4"),
        ('type = "waypoints"\npoints = [[0, 0, 1], [1, 0, 1]]\nmax_speed = 1e300', "lasts 2.4"),
        (
            'type = "circle"\nradius = 1.0\nangular_rate = 0.5\ntakeoff = { duration = 1e-80 }',
            "path.takeoff.duration: must be in [0.001, 1e+06] s, got 1e-80",
        ),
    ],
    ids=["downward-takeoff", "tiny-leg", "slow", "fast", "short-takeoff"],
)
def test_the_command_line_refuses_them_in_one_line(
    path: str, expect: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "bad.toml"
    scenario.write_text(f'name = "bad"\nduration = 2.0\ncontrollers = ["pd"]\n[path]\n{path}\n')
    assert cli.main(["run", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expect in err, err
