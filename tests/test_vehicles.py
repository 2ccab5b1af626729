"""Vehicle presets: docs/vehicles.md's numbers, their conversions, hover, and the table rule."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import vehicles
from quadtrack.controllers import PD, LQRGains
from quadtrack.controllers.lqr import lqr_gain
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.params import QuadrotorParams

DOC = Path(__file__).resolve().parents[1] / "docs" / "vehicles.md"
RPM2_PER_RAD2 = (60.0 / (2.0 * math.pi)) ** 2  # rpm² per (rad/s)²
REAL = ("crazyflie-2.1", "hummingbird", "px4-sih-1kg")


def documented() -> dict[str, dict[str, float | None]]:
    """Each preset's table in docs/vehicles.md: field -> value (None for "none")."""
    text = DOC.read_text(encoding="utf-8").split("## The numbers\n", 1)[1]
    tables: dict[str, dict[str, float | None]] = {}
    for block in text.split("\n### ")[1:]:
        name, _, body = block.partition("\n")
        rows = re.findall(r"^\| (\w+) \| ([^|]+?) \| [^|]* \| .*\|$", body, flags=re.M)
        tables[name.strip()] = {
            field: None if value == "none" else float(value)
            for field, value in rows
            if field != "field"
        }
    return tables


def test_every_preset_has_a_table_and_every_number_is_the_presets() -> None:
    tables = documented()
    assert sorted(tables) == sorted(QuadrotorParams.preset_names())
    fields = [f.name for f in dataclasses.fields(QuadrotorParams)]
    for name, table in tables.items():
        assert list(table) == fields, name  # every field, in the fields' order
        preset = QuadrotorParams.preset(name)
        for field, value in table.items():
            assert getattr(preset, field) == value, f"{name}.{field}"


@pytest.mark.parametrize("name", QuadrotorParams.preset_names())
def test_hover_rotor_speed_is_the_thrust_balance(name: str) -> None:
    # Independent of the property: four rotors of b Omega^2 carry m g; and the simulated
    # vehicle, held at hover by the PD, spins its rotors at that speed.
    p = QuadrotorParams.preset(name)
    expected = math.sqrt(p.m * p.g / (4.0 * p.b))
    assert p.hover_rotor_speed == pytest.approx(expected, rel=1e-15)
    state = np.zeros(12)
    state[6] = 1.0
    plant = "rigid-body" if p.tau_m > 0.0 else "euler"
    run = qt.simulate(PD(), params=p, initial_state=state, plant=plant, duration=0.1,
                      reference=qt.Reference(initial={"z": 1.0}))  # fmt: skip
    assert run.status == qt.Status.COMPLETED
    np.testing.assert_allclose(run.rotor_speeds[-1], expected, rtol=1e-9)


def test_the_crazyflie_coefficients_are_foersters_per_rad_s() -> None:
    cf = QuadrotorParams.preset("crazyflie-2.1")
    assert abs(RPM2_PER_RAD2 - 91.189) < 5e-4
    assert cf.b == pytest.approx(3.16e-10 * RPM2_PER_RAD2, rel=5e-5)  # 5 digits kept
    assert cf.d == pytest.approx(7.94e-12 * RPM2_PER_RAD2, rel=5e-5)
    # omega_max is cf2x.urdf's thrust-to-weight ratio 2.25, to the rad/s.
    assert 4.0 * cf.b * cf.omega_max**2 / (cf.m * cf.g) == pytest.approx(2.25, abs=2.25 * 2 / 2274)


def test_the_sih_quadrotor_is_its_parameters_on_the_arm() -> None:
    sih = QuadrotorParams.preset("px4-sih-1kg")
    assert sih.l == pytest.approx(0.2 * math.sqrt(2.0), rel=5e-5)  # SIH_L_ROLL on the diagonal
    assert sih.b * sih.omega_max**2 == pytest.approx(5.0)  # SIH_T_MAX per rotor [N]
    assert sih.d * sih.omega_max**2 == pytest.approx(0.1)  # SIH_Q_MAX per rotor [N m]
    for k in ("K1", "K2", "K3"):  # SIH_KDW = 0.025 N m/(rad/s) = K l
        assert getattr(sih, k) * sih.l == pytest.approx(0.025, rel=1e-4)
    for k in ("K4", "K5", "K6"):  # SIH_KDV = 1.0 N/(m/s) = K l
        assert getattr(sih, k) * sih.l == pytest.approx(1.0, rel=1e-4)


@pytest.mark.parametrize("name", REAL)
def test_the_real_vehicles_are_gyro_free_with_limited_lagging_rotors(name: str) -> None:
    p = QuadrotorParams.preset(name)
    assert p.Jr == 0.0
    assert p.omega_min == 0.0 and p.omega_max is not None and p.tau_m > 0.0


# --- a vehicle is all of itself ------------------------------------------------------------


def test_zero_rotor_inertia_and_drag_are_an_idealisation_that_flies() -> None:
    free = QuadrotorParams.preset("paper", Jr=0.0, **{f"K{i}": 0.0 for i in range(1, 7)})
    state = np.zeros(12)
    state[0] = 0.2
    run = qt.simulate(PD(), params=free, initial_state=state, duration=2.0)
    assert run.status == qt.Status.COMPLETED
    # Without drag or gyroscopic torque the PD's roll loop is exactly its design,
    # phi'' = -36 phi - 12 phi': a double pole at -6 [1/s], phi(t) = 0.2 (1 + 6 t) exp(-6 t).
    t = run.t
    np.testing.assert_allclose(run.state[:, 0], 0.2 * (1 + 6 * t) * np.exp(-6 * t), atol=1e-6)


def test_a_rotor_inertia_from_another_vehicle_is_refused_with_the_numbers() -> None:
    cf = QuadrotorParams.preset("crazyflie-2.1")
    limit = 0.1 * cf.Ix
    QuadrotorParams.preset("crazyflie-2.1", Jr=limit)  # at the bound: accepted
    with pytest.raises(ParameterError) as refused:
        QuadrotorParams.preset("crazyflie-2.1", Jr=6e-5)  # the paper's, 4.3 times the body's
    assert str(refused.value) == (
        "QuadrotorParams.Jr must be <= 0.1 min(Ix, Iy) = 1.4e-06 kg m^2 (a rotor is a small "
        "part of the body), got 6e-05 kg m^2, 4.29 times the body's"
    )


@pytest.mark.parametrize(("field", "over"), [("K1", "Ix"), ("K3", "Iz"), ("K5", "m")])
def test_a_drag_faster_than_the_attitude_is_refused_at_the_time_scale(
    field: str, over: str
) -> None:
    p = QuadrotorParams.preset("crazyflie-2.1")
    scale = math.sqrt(min(p.Ix, p.Iy) / (p.l * p.m * p.g))  # 0.0365 s
    assert p.attitude_time_scale == pytest.approx(scale, rel=1e-15)
    bound = getattr(p, over) / (scale * p.l)  # K whose time constant is the time scale
    QuadrotorParams.preset("crazyflie-2.1", **{field: bound * (1 - 1e-9)})
    message = rf"{field} must leave a drag time constant {over}/\({field} l\) longer than the"
    with pytest.raises(ParameterError, match=rf"QuadrotorParams\.{message} attitude time scale"):
        QuadrotorParams.preset("crazyflie-2.1", **{field: bound * (1 + 1e-9)})
    # The paper's drag on a Crazyflie is such a drag; on its own vehicle it is 27 times slower.
    with pytest.raises(ParameterError, match=r"Ix/\(K1 l\) = 0.0353 s"):
        QuadrotorParams.preset("crazyflie-2.1", K1=0.01)
    paper = QuadrotorParams.preset("paper")
    assert paper.Ix / (paper.K1 * paper.l) > 27 * paper.attitude_time_scale


def test_a_table_with_a_preset_says_which_fields_came_from_it() -> None:
    vehicle, origin = vehicles.vehicle_from_table({"preset": "hummingbird", "tau_m": 0.0, "m": 0.6})
    assert vehicle == QuadrotorParams.preset("hummingbird", tau_m=0.0, m=0.6)
    assert origin.preset == "hummingbird"
    assert origin.from_table == ("m", "tau_m")
    assert set(origin.from_preset) == set(vehicles.FIELDS) - {"m", "tau_m"}
    assert origin.describe() == (
        "vehicle: preset 'hummingbird' (m, tau_m from the file; the rest from the preset)"
    )
    _, whole = vehicles.vehicle_from_table({"preset": "paper"})
    assert whole.describe() == "vehicle: preset 'paper' (every field from the preset)"


def test_a_table_without_a_preset_gives_every_field() -> None:
    full = {f: getattr(QuadrotorParams.preset("px4-sih-1kg"), f) for f in vehicles.FIELDS}
    vehicle, origin = vehicles.vehicle_from_table(full)
    assert vehicle == QuadrotorParams.preset("px4-sih-1kg")
    assert origin.preset is None and origin.from_preset == ()
    assert origin.describe() == "vehicle: every field from the file"
    # The optional fields (rotor limits, motor lag, rotor drag) may be left out.
    required = {f: full[f] for f in vehicles.REQUIRED}
    optional = {"omega_min", "omega_max", "tau_m", "k_d", "k_z"}
    assert set(vehicles.FIELDS) - set(vehicles.REQUIRED) == optional
    left_out = vehicles.vehicle_from_table(required)[0]
    assert (left_out.tau_m, left_out.k_d, left_out.k_z) == (0.0, 0.0, 0.0)


def test_a_partial_table_without_a_preset_is_refused_naming_what_is_missing() -> None:
    # A new user's Crazyflie: mass, inertia, thrust and drag-torque coefficients, and nothing
    # else; it once flew with the paper's rotor inertia and drag.
    partial = {"m": 0.027, "Ix": 1.4e-5, "Iy": 1.4e-5, "Iz": 2.17e-5, "b": 2.88e-8,
               "d": 7.24e-10}  # fmt: skip
    with pytest.raises(ConfigurationError) as refused:
        vehicles.vehicle_from_table(partial)
    assert str(refused.value) == (
        "vehicle: a table without a preset gives every field; missing Jr, l, g, K1, K2, K3, "
        "K4, K5, K6 (or name a preset: crazyflie-2.1, hummingbird, os4, paper, px4-sih-1kg)"
    )


def test_a_table_names_known_fields_and_presets_only() -> None:
    with pytest.raises(ConfigurationError, match="unknown vehicle field 'mass'; allowed: preset"):
        vehicles.vehicle_from_table({"preset": "paper", "mass": 1.0})
    with pytest.raises(ConfigurationError, match="unknown vehicle preset 'crazyflie'; allowed"):
        vehicles.vehicle_from_table({"preset": "crazyflie"})
    with pytest.raises(ParameterError, match=r"QuadrotorParams\.m must be > 0"):
        vehicles.vehicle_from_table({"preset": "paper", "m": -1.0})


# --- default gains relative to the vehicle ---------------------------------------------------


def test_lqr_weights_mean_the_same_accelerations_on_every_vehicle() -> None:
    # A vehicle 2x heavier with 3x the inertias and drags scaled to keep K l / I and K l / m:
    # the same A, B's columns scaled. With R rescaled the closed loop is the paper's exactly
    # (the same eigenvalues), and the gains scale by the input scales.
    paper = QuadrotorParams.preset("paper")
    big = dataclasses.replace(
        paper, m=2 * paper.m, Ix=3 * paper.Ix, Iy=3 * paper.Iy, Iz=3 * paper.Iz,
        K1=3 * paper.K1, K2=3 * paper.K2, K3=3 * paper.K3,
        K4=2 * paper.K4, K5=2 * paper.K5, K6=2 * paper.K6, Jr=3 * paper.Jr,
    )  # fmt: skip
    k0, _, e0 = lqr_gain(paper, LQRGains())
    k1, _, e1 = lqr_gain(big, LQRGains())
    np.testing.assert_allclose(np.sort_complex(e1), np.sort_complex(e0), rtol=1e-9)
    np.testing.assert_allclose(k1, np.diag([2.0, 3.0, 3.0, 3.0]) @ k0, rtol=1e-8, atol=1e-12)


def test_lqr_weights_are_the_papers_own_on_the_paper_vehicle() -> None:
    from quadtrack.controllers.lqr import input_scales

    assert input_scales(QuadrotorParams.preset("paper")) == (1.0, 1.0, 1.0, 1.0)
