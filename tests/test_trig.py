"""The branch-free sincos, asin and atan2 used in compiled code agree with libm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.kernels.trig import asin, atan2, sincos


@pytest.mark.parametrize("span", [math.pi, 100.0, 1e4, 1e6])
def test_sincos_matches_libm(span: float) -> None:
    x = np.random.default_rng(7).uniform(-span, span, 20_000)
    x = np.concatenate([x, np.arange(-8, 9) * math.pi / 4])
    err = max(max(abs(sincos(v)[0] - math.sin(v)), abs(sincos(v)[1] - math.cos(v))) for v in x)
    assert err <= 3e-16


def test_sincos_special_points() -> None:
    assert sincos(0.0) == (0.0, 1.0)
    s, c = sincos(math.pi / 2)
    assert s == 1.0 and abs(c) < 1e-16
    assert all(math.isnan(v) for v in sincos(math.nan))
    assert all(math.isnan(v) for v in sincos(math.inf))


def test_asin_matches_libm() -> None:
    x = np.concatenate([np.linspace(-1.0, 1.0, 40_001), [0.5, -0.5, 0.5 + 1e-12, 1.0, -1.0]])
    err = max(abs(asin(v) - math.asin(v)) for v in x)
    assert err <= 2.5e-15
    assert asin(1.0) == math.pi / 2 and asin(-1.0) == -math.pi / 2


def test_asin_outside_domain_is_nan_like_libm() -> None:
    assert math.isnan(asin(1.0 + 1e-9)) and math.isnan(asin(-2.0))


def test_atan2_matches_libm_in_every_quadrant() -> None:
    rng = np.random.default_rng(11)
    angle = rng.uniform(-math.pi, math.pi, 20_000)
    radius = 10.0 ** rng.uniform(-6, 6, angle.size)
    ys, xs = radius * np.sin(angle), radius * np.cos(angle)
    # the octant boundaries, the axes and the diagonal, both signs
    edges = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, 0.0), (-1.0, 0.0),
             (0.0, 1.0), (0.0, -1.0), (1.0, 1.0 + 1e-12), (1e-300, 1.0)]  # fmt: skip
    pairs = [*zip(ys, xs, strict=True), *edges]
    err = max(abs(atan2(y, x) - math.atan2(y, x)) for y, x in pairs)
    assert err <= 1e-15
    assert atan2(0.0, 0.0) == 0.0
