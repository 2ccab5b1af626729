"""Explicit Runge-Kutta schemes as data (Butcher tableaux).

The tableaux name and describe the schemes; they do not drive the integration.
:mod:`quadtrack.engine.kernel` has one hand-written compiled stepper per scheme (``euler``,
``rk2``, ``rk4`` in its ``INTEGRATORS``, picked by the tableau's ``name``), each spelling out
its scheme's ``A`` and ``b``. Of a tableau the engine reads only ``name`` and the nodes ``c``
(the stage times at which the references are evaluated); ``A`` and ``b`` are read by the tests,
which check them for consistency and the steppers' convergence order. A new tableau therefore
needs a stepper of its own in the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadtrack.errors import ConfigurationError


@dataclass(frozen=True)
class ButcherTableau:
    """An explicit Runge-Kutta scheme ``(A, b, c)`` of a given order.

    Construction checks the shapes and that ``A`` is strictly lower triangular (explicit). The
    consistency conditions ``sum(b) == 1`` and ``sum(A, axis=1) == c`` (which SciPy also tests)
    are not checked here: ``tests/test_engine.py`` checks them for the built-in schemes.
    """

    name: str
    order: int
    a: np.ndarray = field(repr=False)  # stage coefficients, shape (s, s)
    b: np.ndarray = field(repr=False)  # weights, shape (s,)
    c: np.ndarray = field(repr=False)  # nodes, shape (s,)

    def __post_init__(self) -> None:
        a = np.ascontiguousarray(self.a, dtype=float)
        b = np.ascontiguousarray(self.b, dtype=float)
        c = np.ascontiguousarray(self.c, dtype=float)
        s = b.size
        if a.shape != (s, s) or c.shape != (s,):
            raise ConfigurationError(
                f"tableau {self.name!r}: A must be ({s}, {s}) and c ({s},), "
                f"got {a.shape}, {c.shape}"
            )
        if np.any(np.triu(a) != 0.0):
            raise ConfigurationError(f"tableau {self.name!r}: A must be strictly lower triangular")
        for name, value in (("a", a), ("b", b), ("c", c)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def stages(self) -> int:
        """Number of stages ``s``."""
        return int(self.b.size)


EULER = ButcherTableau("euler", 1, np.zeros((1, 1)), np.array([1.0]), np.array([0.0]))
RK2 = ButcherTableau(  # explicit midpoint
    "rk2", 2, np.array([[0.0, 0.0], [0.5, 0.0]]), np.array([0.0, 1.0]), np.array([0.0, 0.5])
)
RK4 = ButcherTableau(
    "rk4",
    4,
    np.array(
        [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]
    ),
    np.array([1.0, 2.0, 2.0, 1.0]) / 6.0,
    np.array([0.0, 0.5, 0.5, 1.0]),
)
SCHEMES: dict[str, ButcherTableau] = {t.name: t for t in (EULER, RK2, RK4)}


def scheme(name: str) -> ButcherTableau:
    """Look up a tableau by name (``"euler"``, ``"rk2"``, ``"rk4"``)."""
    if name not in SCHEMES:
        raise ConfigurationError(f"unknown integrator {name!r}; allowed: {', '.join(SCHEMES)}")
    return SCHEMES[name]
