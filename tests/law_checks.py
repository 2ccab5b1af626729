"""Checks every built-in control law must pass: the compiled law equals its Python source run
through the engine's pure-Python path, and a batch member equals its lone run."""

from __future__ import annotations

from typing import Any

import numpy as np

import quadtrack as qt
from quadtrack.controllers import BoundController

ZERO_REF = (0.0,) * 18


def command(controller: Any, params: qt.QuadrotorParams, x: np.ndarray, variant: str = "coupled",
            memory: Any = None, ref: Any = ZERO_REF) -> Any:  # fmt: skip
    """The law's ``(command, memory_rate)`` at state ``x`` (memory: the initial one)."""
    bound: BoundController = controller.bind(params, variant)
    mem = tuple(bound.initial_memory(x)) if memory is None else tuple(memory)
    return bound.law(0.0, tuple(x), tuple(ref), tuple(bound.gains), mem)


def assert_compiled_equals_python(controller: Any, params: qt.QuadrotorParams,
                                  x0: np.ndarray, **kw: Any) -> None:  # fmt: skip
    """``simulate`` with the compiled law and with its ``py_func`` (pure-Python path) agree."""
    bound = controller.bind(params, kw.get("variant", "coupled"))

    class Uncompiled:
        name = f"{controller.name}-python"

        def bind(self, params: qt.QuadrotorParams, variant: str) -> BoundController:
            return BoundController(self.name, bound.law.py_func, bound.gains,
                                   bound.memory_size, bound.initial_memory)  # fmt: skip

    fast = qt.simulate(controller, params=params, initial_state=x0, duration=0.2, **kw)
    slow = qt.simulate(Uncompiled(), params=params, initial_state=x0, duration=0.2, **kw)
    assert fast.statuses() == [qt.Status.COMPLETED]
    np.testing.assert_allclose(fast.state, slow.state, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fast.inputs, slow.inputs, rtol=0, atol=1e-10)


def assert_batch_equals_single(controller: Any, params: qt.QuadrotorParams) -> None:
    """Run 42 of a batch of 100 tilted starts equals the same start run alone."""
    x0 = np.zeros((100, 12))
    x0[:, 0] = np.linspace(-0.5, 0.5, 100)
    x0[:, 6] = np.linspace(0.5, -0.5, 100)
    x0[:, 8] = 0.3
    batch = qt.simulate(controller, params=params, initial_state=x0, duration=1.0,
                        record_every=100)  # fmt: skip
    single = qt.simulate(controller, params=params, initial_state=x0[42], duration=1.0,
                         record_every=100)  # fmt: skip
    np.testing.assert_allclose(batch.state[42], single.state, rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.inputs[42], single.inputs, rtol=0, atol=1e-12)
