"""QuadrotorParams: the paper's presets are Table 1, and every bad value is refused naming its
field (the other presets' numbers: tests/test_vehicles.py)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from quadtrack import QuadrotorParams
from quadtrack.errors import ConfigurationError, ParameterError

TABLE1 = {
    "Ix": 7.5e-3, "Iy": 7.5e-3, "Iz": 1.3e-2, "b": 3.13e-5, "d": 7.5e-7, "Jr": 6e-5,
    "l": 0.23, "g": 9.8, "K1": 0.01, "K2": 0.01, "K3": 0.01, "K4": 0.012, "K5": 0.012, "K6": 0.012,
}  # fmt: skip
TABLE1_FIELDS = ["m", *TABLE1]
# Rotor inertia and drag may be 0 (a gyro-free, drag-free idealisation); the rest must be > 0.
MAY_BE_ZERO = {"Jr", "K1", "K2", "K3", "K4", "K5", "K6"}


def test_paper_preset_is_table1_exactly() -> None:
    p = QuadrotorParams.preset("paper")
    assert p.m == 0.23
    for name, value in TABLE1.items():
        assert getattr(p, name) == value
    assert p.omega_min is None and p.omega_max is None and not p.has_rotor_limits


def test_os4_preset_differs_only_in_mass() -> None:
    paper, os4 = QuadrotorParams.preset("paper"), QuadrotorParams.preset("os4")
    assert os4.m == 0.65
    assert dataclasses.replace(os4, m=0.23) == paper


def test_hover_quantities() -> None:
    p = QuadrotorParams.preset("os4")
    assert p.hover_thrust == pytest.approx(0.65 * 9.8)
    assert p.hover_rotor_speed == pytest.approx(math.sqrt(0.65 * 9.8 / (4 * 3.13e-5)))


@pytest.mark.parametrize("field", TABLE1_FIELDS)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, -math.inf, "1.0", True, None])
def test_bad_values_are_refused_naming_the_field(field: str, bad: object) -> None:
    if bad == 0.0 and not isinstance(bad, bool) and field in MAY_BE_ZERO:
        assert getattr(QuadrotorParams.preset("paper", **{field: bad}), field) == 0.0
        return
    with pytest.raises(ParameterError, match=rf"QuadrotorParams\.{field} "):
        QuadrotorParams.preset("paper", **{field: bad})


@pytest.mark.parametrize("field", sorted(MAY_BE_ZERO))
def test_zero_is_allowed_where_it_is_an_idealisation_and_negative_is_not(field: str) -> None:
    assert getattr(QuadrotorParams.preset("paper", **{field: 0.0}), field) == 0.0
    with pytest.raises(ParameterError, match=rf"QuadrotorParams\.{field} must be >= 0, got -1"):
        QuadrotorParams.preset("paper", **{field: -1e-12})


def test_numpy_scalars_are_accepted() -> None:
    import numpy as np

    p = QuadrotorParams.preset("paper", m=np.float32(0.5), Ix=np.int64(1))
    assert p.m == 0.5 and isinstance(p.m, float) and p.Ix == 1.0


@pytest.mark.parametrize(
    ("low", "high", "message"),
    [
        (-1.0, None, "omega_min must be >= 0"),
        (None, math.nan, "omega_max must be finite"),
        (500.0, 400.0, "omega_min must be < omega_max"),
        (None, 0.0, "omega_max must be > 0"),
    ],
)
def test_rotor_limits_are_validated(low: object, high: object, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        QuadrotorParams.preset("paper", omega_min=low, omega_max=high)


def test_unknown_preset_and_field_name_the_allowed_values() -> None:
    allowed = "allowed: crazyflie-2.1, hummingbird, os4, paper, px4-sih-1kg"
    with pytest.raises(ConfigurationError, match=allowed):
        QuadrotorParams.preset("crazyflie")
    with pytest.raises(ConfigurationError, match="unknown QuadrotorParams field 'mass'"):
        QuadrotorParams.preset("paper", mass=1.0)


def test_frozen() -> None:
    p = QuadrotorParams.preset("paper")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.m = 1.0  # type: ignore[misc]


# Table 1's hover rotor speed, from its numbers: 4 b Omega^2 = m g [rad/s].
PAPER_HOVER = math.sqrt(0.23 * 9.8 / (4 * 3.13e-5))


def test_rotor_limits_leave_room_to_hover() -> None:
    p = QuadrotorParams.preset("paper")
    assert p.hover_rotor_speed == pytest.approx(PAPER_HOVER, rel=1e-15)
    # At the limit itself every rotor is pinned there: refused, like anything beyond.
    for high in (100.0, PAPER_HOVER, PAPER_HOVER * (1 - 1e-12)):
        with pytest.raises(ParameterError, match=r"omega_max must be > the hover rotor speed"):
            QuadrotorParams.preset("paper", omega_max=high)
    for low in (150.0, PAPER_HOVER, PAPER_HOVER * (1 + 1e-12)):
        with pytest.raises(ParameterError, match=r"omega_min must be < the hover rotor speed"):
            QuadrotorParams.preset("paper", omega_min=low)
    inside = QuadrotorParams.preset(
        "paper", omega_min=PAPER_HOVER * (1 - 1e-9), omega_max=PAPER_HOVER * (1 + 1e-9)
    )
    assert inside.omega_min < inside.hover_rotor_speed < inside.omega_max


def test_the_hover_message_gives_the_thrust_against_the_weight() -> None:
    with pytest.raises(ParameterError) as refused:
        QuadrotorParams.preset("paper", omega_max=100.0)
    assert str(refused.value) == (
        "QuadrotorParams.omega_max must be > the hover rotor speed sqrt(m g / (4 b)) = "
        f"{PAPER_HOVER:.4g} rad/s, got 100 rad/s: the rotors' most thrust 4 b omega_max^2 = "
        f"{4 * 3.13e-5 * 100.0**2:.4g} N does not exceed m g = {0.23 * 9.8:.4g} N"
    )


def test_a_heavier_vehicle_needs_faster_rotors() -> None:
    # The OS4 (m = 0.65 kg) hovers at sqrt(0.65 / 0.23) times the paper's speed: 225.6 rad/s.
    os4_hover = PAPER_HOVER * math.sqrt(0.65 / 0.23)
    QuadrotorParams.preset("paper", omega_max=200.0)
    with pytest.raises(ParameterError, match=f"= {os4_hover:.4g} rad/s, got 200 rad/s"):
        QuadrotorParams.preset("os4", omega_max=200.0)
    # Weaker rotors (b down) hover faster: b (134.2 / 200)^2 hovers at 200 rad/s.
    weak_b = 3.13e-5 * (PAPER_HOVER / 200.0) ** 2
    QuadrotorParams.preset("paper", omega_max=200.0, b=weak_b * 1.001)
    with pytest.raises(ParameterError, match="omega_max must be > the hover rotor speed"):
        QuadrotorParams.preset("paper", omega_max=200.0, b=weak_b * 0.999)
