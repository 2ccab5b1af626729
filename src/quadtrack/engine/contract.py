"""A user's control law held to the law contract before its loop is compiled.

A law that breaks the contract (:mod:`quadtrack.controllers.base`) would otherwise fail deep
inside numba's type inference, in terms of the engine's own code ("Cannot unify
UniTuple(float64 x 6) and UniTuple(float64 x 3)"), or, on the pure-Python path, with an
IndexError from the engine's loop. :func:`check_law` calls the law once in Python, as the loop
will first call it (at t = 0 on the first run's initial state, with the reference at t = 0, the
packed gains and the initial memory), and refuses it in one line naming what it returned;
:func:`compiling` turns what numba still refuses into one line. Only a user's law is checked:
the built-in laws are tested against the contract (``tests/law_checks.py``).

Nothing here is compiled: a numba law is called through its Python twin
(:func:`quadtrack.engine.kernel.python_twin`), so the check compiles nothing.
"""

from __future__ import annotations

import contextlib
import re
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from quadtrack.controllers.base import law_name, law_output
from quadtrack.errors import ConfigurationError


def is_user_law(law: object) -> bool:
    """Whether ``law`` is a user's (defined outside quadtrack), not a built-in law."""
    source = getattr(law, "py_func", law)
    module = str(getattr(source, "__module__", None) or "")
    return module != "quadtrack" and not module.startswith("quadtrack.")


def check_law(law: Any, state: Sequence[float], data: tuple[Any, ...]) -> None:
    """Call a user's ``law`` once in Python and check what it returns against the contract.

    Parameters
    ----------
    law : callable
        The bound law: a numba dispatcher or a plain Python callable taking tuples.
    state : sequence of 12 floats
        The first run's initial state, eq. (5) order [rad, rad/s, m, m/s].
    data : tuple
        The compiled loop's inputs (:func:`quadtrack.engine.simulate._prepare`): the initial
        memory, the packed gains and the reference at every stage time are read from it.

    Raises
    ------
    ConfigurationError
        Where the law raises, or returns anything but ``(command, memory_rate)`` of 6 and
        :data:`~quadtrack.layout.MEMORY_SIZE` real numbers; one line, naming the law.
    """
    from quadtrack.engine.kernel import python_twin

    name = law_name(law)
    m0, gains, ref_stages = data[1], data[3], data[4]
    # A law compiled with error_model="numpy" gets inf for x / 0 where Python would raise: give
    # it NumPy floats, which divide as it does.
    numpy_errors = getattr(law, "targetoptions", {}).get("error_model") == "numpy"
    number = np.float64 if numpy_errors else float
    args = (
        number(0.0),
        tuple(number(v) for v in state),
        tuple(number(v) for v in ref_stages[0, 0]),
        tuple(number(v) for v in gains),
        tuple(number(v) for v in m0[:, 0]),
    )
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # NaN, overflow: what the run then reports
        try:
            out = python_twin(law)(*args)
        except ConfigurationError:  # a plain function's adapter refused what it returned
            raise
        except Exception as error:
            raise ConfigurationError(
                f"law {name!r} raised {error!r} when called with gains of length "
                f"{len(gains)} at t = 0 s on the first run's initial state (the law contract: "
                "docs/controllers.md#writing-your-own)"
            ) from error
    law_output(name, out)


@contextlib.contextmanager
def compiling(law: Any) -> Iterator[None]:
    """Report numba's refusal to compile a user's ``law`` in one line (numba's first line
    that says what failed), not as numba's trace through the engine's functions."""
    from numba.core.errors import TypingError

    try:
        yield
    except TypingError as error:
        if not is_user_law(law):
            raise
        raise ConfigurationError(
            f"law {law_name(law)!r} does not compile with numba: {first_reason(str(error))}"
        ) from None


def first_reason(message: str) -> str:
    """The first line of a numba error message that says what failed: not its "Failed in
    nopython mode pipeline" headers, not the file it points at, no terminal colours."""
    for line in re.sub(r"\x1b\[[0-9;]*m", "", message).splitlines():
        line = line.strip()
        if line and not line.startswith("Failed in "):
            return re.sub(r",? defined at \S.*$", "", line)
    return "numba gave no reason"
