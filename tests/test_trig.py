"""The branch-free sincos/asin used in compiled code agree with libm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadtrack.kernels.trig import asin, sincos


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
