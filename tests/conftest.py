"""Shared fixtures and small compiled laws used across the tests."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from quadtrack.controllers import ZERO_MEMORY


@njit(error_model="numpy")
def zero_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """All inputs zero: free fall."""
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


@njit(error_model="numpy")
def open_loop_law(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    """Smooth open-loop inputs around hover: gains = (m g, amplitude U2, U3, U4)."""
    u1 = gains[0] * (1.0 + 0.05 * np.sin(1.3 * t))
    u2, u3, u4 = gains[1] * np.sin(2.0 * t), gains[2] * np.cos(1.7 * t), gains[3] * np.sin(0.9 * t)
    return (u1, u2, u3, u4, 0.0, 0.0), ZERO_MEMORY


@pytest.fixture
def params() -> qt.QuadrotorParams:
    return qt.QuadrotorParams.preset("os4")


@pytest.fixture
def tilted() -> np.ndarray:
    x0 = np.zeros(12)
    x0[[0, 2, 4]] = (0.3, -0.2, 0.4)
    return x0


def pytest_terminal_summary(terminalreporter, exitstatus, config):  # type: ignore[no-untyped-def]
    """Print how many bad inputs the table-driven suite checked."""
    import test_bad_inputs

    ran = [r for r in terminalreporter.stats.get("passed", []) if "test_bad_inputs" in r.nodeid]
    terminalreporter.write_line(
        f"bad-input cases: {test_bad_inputs.N_BAD_INPUTS} in the table, "
        f"{sum('[' in r.nodeid for r in ran)} passed in this run"
    )
