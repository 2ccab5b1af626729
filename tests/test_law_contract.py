"""A user's law that breaks the law contract is refused in one line before anything compiles;
one that returns NaN ends its run as ``CONTROLLER_NAN``, not as a diverged plant."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from quadtrack.controllers import PD, ZERO_MEMORY
from quadtrack.controllers.base import law_output
from quadtrack.engine import contract
from quadtrack.errors import ConfigurationError

CONTRACT = (
    "the law contract (docs/controllers.md#writing-your-own) is (command: 6 floats U1..U4, "
    "u_x, u_y, memory_rate: 12 floats)"
)
HOVER = qt.QuadrotorParams.preset("paper")
HOVER_THRUST = (HOVER.m * HOVER.g,)


@njit
def three_inputs(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.0, 0.0), ZERO_MEMORY


@njit
def short_memory_rate(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), (0.0,) * 11


@njit
def command_only(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0)


@njit
def complex_thrust(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0] + 0.5j, 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


@njit
def late_short_rate(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    # Right at t = 0, where the check calls it; numba types both branches and cannot unify them.
    rate = ZERO_MEMORY if t < 1.0 else (0.0,) * 11
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), rate


@njit(error_model="numpy")
def nan_from_half_a_second(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0] if t < 0.5 else np.nan, 0.0, 0.0, 0.0, 0.0, 0.0), ZERO_MEMORY


def needs_three_gains(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return gains[0], gains[1], gains[2], 0.0


def plain_nan_from_half_a_second(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return np.array([gains[0] if t < 0.5 else np.inf, 0.0, 0.0, 0.0])


def _refusal(law: Any, **kw: Any) -> str:
    with pytest.raises(ConfigurationError) as refused:
        qt.simulate(law, params=HOVER, gains=kw.pop("gains", HOVER_THRUST), duration=0.1, **kw)
    return str(refused.value)


@pytest.mark.parametrize(
    ("law", "what"),
    [
        (three_inputs, "a tuple of 3 floats as its command"),
        (short_memory_rate, "a tuple of 11 floats as its memory rate"),
        (command_only, "a tuple of 6 floats as its result"),
        (complex_thrust, "a tuple of 6 values (complex, float, float, float, float, float) as its "
                         "command"),
    ],
)  # fmt: skip
def test_a_numba_law_that_breaks_the_contract_is_refused_in_one_line(law: Any, what: str) -> None:
    message = _refusal(law)
    assert message == f"law '{law.py_func.__name__}' returned {what}; {CONTRACT}"
    assert "Cannot unify" not in message and "\n" not in message
    assert law.signatures == []  # refused from its Python source: nothing was compiled


def test_a_law_that_raises_is_refused_with_its_error() -> None:
    message = _refusal(needs_three_gains, gains=(1.0, 2.0))
    assert message == (
        "law 'needs_three_gains' raised IndexError('index 2 is out of bounds for axis 0 with "
        "size 2') when called with gains of length 2 at t = 0 s on the first run's initial "
        "state (the law contract: docs/controllers.md#writing-your-own)"
    )


def test_a_plain_python_law_keeps_its_looser_contract() -> None:
    def five_inputs(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
        return np.zeros(5)

    assert _refusal(five_inputs) == (
        "law 'five_inputs' returned an array of shape (5,) as its command; the law contract "
        "(docs/controllers.md#writing-your-own) of a plain Python function is (command: 4 or 6 "
        "floats, memory_rate: at most 12 floats), or the command alone"
    )
    # Four inputs and no memory rate, as an array: padded to the engine's six and twelve.
    command, rate = law_output("four", np.arange(4.0), plain=True)
    assert command == (0.0, 1.0, 2.0, 3.0, 0.0, 0.0) and rate == ZERO_MEMORY


def test_integers_are_numbers_and_booleans_are_not() -> None:
    law_output("ints", ((1.0, 0, 0, 0, 0.0, 0.0), ZERO_MEMORY))  # numba compiles this as is
    with pytest.raises(ConfigurationError, match=r"6 values \(float, bool,"):
        law_output("flags", ((1.0, True, 0, 0, 0.0, 0.0), ZERO_MEMORY))


def test_what_numba_still_refuses_is_one_line() -> None:
    message = _refusal(late_short_rate)
    assert message.startswith("law 'late_short_rate' does not compile with numba: Cannot unify")
    assert "\n" not in message and "defined at" not in message


def test_the_built_in_laws_are_not_checked(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any) -> None:
        raise AssertionError("a built-in law was checked")

    monkeypatch.setattr(contract, "check_law", refuse)
    assert not contract.is_user_law(PD().bind(HOVER, "coupled").law)
    assert qt.simulate(PD(), params=HOVER, duration=0.01).statuses() == [qt.Status.COMPLETED]
    assert contract.is_user_law(three_inputs) and contract.is_user_law(needs_three_gains)


def test_a_sampled_law_that_returns_nan_ends_at_that_sample() -> None:
    r = qt.simulate(nan_from_half_a_second, gains=HOVER_THRUST, params=HOVER, duration=1.0,
                    control_period=0.01)  # fmt: skip
    assert r.statuses() == [qt.Status.CONTROLLER_NAN]
    assert r.t_end == pytest.approx(0.5, abs=1e-12)  # the first sample at or after 0.5 s
    assert np.all(np.isfinite(r.state)) and np.all(np.isfinite(r.final_state))
    assert r.message().startswith(
        "the controller returned a non-finite command (NaN or infinity) in the step from "
        "t = 0.5 s (state then: phi=0,"
    )
    assert "smaller dt" not in r.message()  # not the diverged run's advice


def test_a_continuous_plain_law_that_returns_inf_ends_in_that_step() -> None:
    r = qt.simulate(plain_nan_from_half_a_second, gains=HOVER_THRUST, params=HOVER,
                    duration=0.6)  # fmt: skip
    # The step from 0.499 s has its last RK4 stage at 0.5 s: 0.499 s is the last good state.
    assert r.statuses() == [qt.Status.CONTROLLER_NAN]
    assert r.t_end == pytest.approx(0.499, abs=1e-12)
    assert "in the step from t = 0.499 s" in r.message()


def test_a_plant_that_overflows_still_diverges() -> None:
    x0 = np.zeros(12)
    x0[1] = 1e200  # the plant overflows in the first step: the law then sees no finite state
    r = qt.simulate(PD(), params=HOVER, initial_state=x0, duration=0.1)
    assert r.statuses() == [qt.Status.DIVERGED] and "try a smaller dt" in r.message()
