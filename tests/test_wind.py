"""Wind: steady air through the drag, MIL-F-8785C gusts, Dryden turbulence, per-run streams."""

from __future__ import annotations

import math

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import codes
from quadtrack.controllers import LQR, PD
from quadtrack.layout import C_F5, C_F6, coefficients
from quadtrack.wind import Dryden, Gust, Wind, turbulence_table

PAPER = qt.QuadrotorParams.preset("paper")


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_steady_wind_tilts_the_hover_by_the_drag_balance(plant: str) -> None:
    # At rest in a steady wind w the drag is +K l w (it acts on v - w = -w): the thrust must
    # lean into it. With psi = 0 the thrust direction (c phi s theta, -s phi, c phi c theta)
    # is (-F5 wx, -F6 wy, g) / a, a = |(-F5 wx, -F6 wy, g)|, F = K l / m the model's own drag.
    wind = (2.0, -1.5, 0.0)
    r = qt.simulate(LQR(), wind=Wind(steady=wind), duration=25.0, record_every=1000, plant=plant)
    assert r.statuses()[0].name == "COMPLETED"
    c = coefficients(PAPER)
    fx, fy = -c[C_F5] * wind[0], -c[C_F6] * wind[1]
    a = math.sqrt(fx * fx + fy * fy + PAPER.g**2)
    phi, theta = math.asin(-fy / a), math.atan2(fx, PAPER.g)
    final = r.state[-1]
    np.testing.assert_allclose(final[[1, 3, 5, 7, 9, 11]], 0.0, atol=1e-9)  # at rest
    np.testing.assert_allclose([final[0], final[2]], [phi, theta], rtol=1e-6)
    assert abs(theta) > 1e-3 and abs(phi) > 1e-3  # the test sees a real tilt


def test_the_recorded_gust_is_the_one_minus_cosine_ramp() -> None:
    gusts = (Gust(0.3, 0.4, (1.0, -2.0, 0.5)), Gust(0.9, 0.25, (-1.0, 0.0, 0.0)))
    wind = Wind(steady=(0.5, 0.0, 0.0), gusts=gusts)
    r = qt.simulate(PD(), wind=wind, duration=1.5, record_every=7)
    t = r.t
    expected = np.tile([0.5, 0.0, 0.0], (t.size, 1))
    for start, rise, peak in ((0.3, 0.4, (1.0, -2.0, 0.5)), (0.9, 0.25, (-1.0, 0.0, 0.0))):
        fraction = np.clip((t - start) / rise, 0.0, 1.0)  # MIL-F-8785C: rise, then hold
        expected += 0.5 * (1.0 - np.cos(np.pi * fraction))[:, None] * np.array(peak)
    assert r.wind is not None
    np.testing.assert_allclose(r.wind, expected, rtol=0, atol=1e-12)
    assert np.ptp(r.wind[:, 1]) > 1.9  # the gust ran its course within the run


def test_zero_wind_on_the_windy_path_is_still_air_bit_for_bit() -> None:
    # Before the gust starts the wind is exactly 0: the loop compiled for wind must give the
    # still-air loop's bits (v - 0 is v).
    x0 = np.zeros(12)
    x0[[0, 2]] = 0.2, -0.1
    kw = dict(initial_state=x0, duration=1.0, record_every=10)
    still = qt.simulate(PD(), **kw)
    windy = qt.simulate(PD(), wind=Wind(gusts=(Gust(0.6, 0.1, (3.0, 0.0, 0.0)),)), **kw)
    before = still.t <= 0.6
    np.testing.assert_array_equal(windy.state[before], still.state[before])
    assert not np.array_equal(windy.state[~before], still.state[~before])


def test_still_air_records_no_wind() -> None:
    assert qt.simulate(PD(), duration=0.1).wind is None
    assert qt.simulate(PD(), duration=0.1, wind=Wind()).wind is None


def _autocorrelation(x: np.ndarray, lag: int) -> float:
    x = x - x.mean(axis=1, keepdims=True)
    return float(np.mean(x[:, :-lag] * x[:, lag:]) / np.mean(x * x)) if lag else 1.0


def test_dryden_intensities_and_autocorrelations_follow_mil_f_8785c() -> None:
    sigma, scale, speed, h = (1.2, 0.8, 0.5), (30.0, 30.0, 10.0), 6.0, 0.05
    dryden = Dryden(sigma=sigma, scale=scale, sample_period=h)
    samples = dryden.samples(300.0, (speed, 0.0, 0.0), seed=4, runs=range(300))
    along, cross, up = samples[..., 0], samples[..., 1], samples[..., 2]  # wind along x
    for values, s in zip((along, cross, up), sigma, strict=True):
        assert abs(values.std() / s - 1.0) < 0.05
    for values, length, second in ((along, scale[0], False), (cross, scale[1], True),
                                   (up, scale[2], True)):  # fmt: skip
        tau = length / speed
        for multiple in (0.25, 0.5, 1.0, 2.0):
            lag = round(multiple * tau / h)
            t = lag * h
            form = (1.0 - t / (2 * tau)) * math.exp(-t / tau) if second else math.exp(-t / tau)
            assert abs(_autocorrelation(values, lag) - form) < 0.05, (length, multiple)


def test_low_altitude_defaults_are_the_standards_forms() -> None:
    # At 50 ft with W20 = 30 kt: L_w = 50 ft, L_u = 50 / (0.177 + 0.000823 * 50)^1.2 ft,
    # sigma_w = 3 kt, sigma_u = sigma_w / (0.177 + 0.000823 * 50)^0.4.
    ft, kt = 0.3048, 1852.0 / 3600.0
    d = Dryden.low_altitude(50 * ft, 30 * kt)
    factor = 0.177 + 0.000823 * 50
    np.testing.assert_allclose(d.scale, [50 / factor**1.2 * ft] * 2 + [50 * ft], rtol=1e-12)
    np.testing.assert_allclose(d.sigma, [3 * kt / factor**0.4] * 2 + [3 * kt], rtol=1e-12)


def test_turbulence_is_drawn_per_run_and_replays_in_any_batch() -> None:
    wind = Wind(steady=(3.0, 1.0, 0.0), dryden=Dryden.low_altitude(5.0, 6.0))
    x0 = np.zeros((5, 12))
    kw = dict(wind=wind, duration=1.0, record_every=20, seed=7, block=codes.BLOCK)
    batch = qt.simulate(PD(), initial_state=x0, **kw)
    alone = qt.simulate(PD(), initial_state=x0[3], first_run=3, **kw)
    assert batch.wind is not None and alone.wind is not None
    np.testing.assert_array_equal(alone.wind, batch.wind[3])
    np.testing.assert_array_equal(alone.state, batch.state[3])
    assert not np.array_equal(batch.wind[2], batch.wind[3])  # each run its own stream


def test_the_engine_interpolates_the_turbulence_table() -> None:
    dryden = Dryden(sigma=(1.0, 1.0, 0.5), scale=(20.0, 20.0, 5.0), sample_period=0.01)
    wind = Wind(steady=(4.0, 0.0, 0.0), dryden=dryden)
    r = qt.simulate(PD(), wind=wind, duration=0.5, record_every=5, seed=2)
    table, period = turbulence_table([wind], 0.5, seed=2, first_run=0)
    assert period == 0.01
    exact = r.t[::2]  # samples every 5 ms: every other one sits on a table node
    assert r.wind is not None
    np.testing.assert_allclose(
        r.wind[::2] - wind.steady, table[0, : exact.size], rtol=0, atol=1e-12
    )
    halfway = 0.5 * (table[0, : exact.size - 1] + table[0, 1 : exact.size])
    np.testing.assert_allclose(r.wind[1::2][: halfway.shape[0]] - wind.steady, halfway, atol=1e-12)


def test_turbulence_without_a_speed_is_refused() -> None:
    with pytest.raises(qt.errors.ParameterError, match="needs a mean wind or an airspeed"):
        qt.simulate(PD(), duration=0.1, wind=Wind(dryden=Dryden.low_altitude(5.0, 6.0)))
