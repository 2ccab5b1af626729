"""The controller interface the engine runs.

A control law is a function

    law(t, measured_state, reference, gains, memory) -> (command, memory_rate)

* ``t`` [s]; ``measured_state``: tuple of 12 floats in eq. (5) order (true state plus any
  measurement noise);
* ``reference``: tuple of 18 floats, the six channels (phi, theta, psi, z, x, y) each as
  ``(value, rate, acceleration)``;
* ``gains``: tuple of floats, the law's packed gains (and any nominal model it uses);
* ``memory``: tuple of :data:`MEMORY_SIZE` floats, the law's continuous states (integrators,
  filters), integrated by the engine together with the plant;
* returns ``command``: tuple of 6 floats ``(U1, U2, U3, U4, u_x, u_y)`` and ``memory_rate``:
  tuple of :data:`MEMORY_SIZE` floats, the time derivative of ``memory``. ``u_x, u_y`` are the
  horizontal components of the thrust direction a position loop asks for (0 if it has none):
  the paper-literal model is driven by them; in the coupled model the engine only checks them
  (``u_x² + u_y² > 1`` is outside the tilt inversion's domain, a ``TILT_DOMAIN`` event).

Everything is passed as tuples, by value: inside the compiled batch loop they become
registers, which is what lets LLVM vectorise the loop across vehicles.

Returning the memory *rate* rather than new memory keeps laws stateless: the engine integrates
memory with the same Runge-Kutta stages as the plant in continuous mode, and holds the rate
over the period in sampled mode, so a law never sees the same instant twice with different
memory. A law compiled with ``numba.njit`` runs on the fast path; any plain Python callable
with the same signature runs on the slower pure-Python path (see :func:`python_law`). A
user's law is held to this contract (:func:`law_output`) before its loop is compiled, by one
call in Python (:mod:`quadtrack.engine.contract`).

Controllers never import the engine. A controller object only has to offer :meth:`bind`,
which returns a :class:`BoundController` for a given vehicle and model variant.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Callable, Container, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from quadtrack import layout
from quadtrack._validate import non_negative, positive
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.layout import MEMORY_SIZE, ZERO_MEMORY
from quadtrack.params import QuadrotorParams

# The six regulated signals (quadtrack.metrics.SIGNAL_INDEX), and those a law without a
# position loop drives: the horizontal position then follows the attitude, uncontrolled.
SIGNALS = frozenset({"roll", "pitch", "yaw", "z", "x", "y"})
ATTITUDE_ALTITUDE = SIGNALS - {"x", "y"}


@dataclass(frozen=True)
class BoundController:
    """A control law with its packed gains, ready for the engine.

    Only the first ``memory_size`` memory slots are integrated; a law without memory costs
    nothing for the slots it does not use.

    ``law`` is a numba-compiled function or a plain Python callable with the signature in the
    module docstring. ``initial_memory`` maps the initial state (12,) to the initial memory
    (:data:`MEMORY_SIZE`,).

    ``plant_slot`` is the index of the gain that tells the law which plant it flies, for a law
    whose inputs depend on it (the rotational equations it solves for U2-U4 are the Euler
    plant's in Euler angles, or the rigid body's in body rates): 0.0 on the Euler plant, as
    ``bind`` packs it, and 1.0 on the rigid body, which :meth:`for_plant` sets. ``None``: the
    law flies every plant alike.
    """

    name: str
    law: Callable[..., Any]
    gains: np.ndarray
    memory_size: int = 0  # memory slots the law uses (the first ones); others stay 0
    initial_memory: Callable[[np.ndarray], np.ndarray] = field(
        default=lambda state: np.zeros(MEMORY_SIZE)
    )
    description: dict[str, Any] = field(default_factory=dict)
    plant_slot: int | None = None

    @property
    def compiled(self) -> bool:
        """Whether ``law`` is a numba dispatcher (fast path)."""
        return is_compiled(self.law)

    def for_plant(self, plant: str) -> BoundController:
        """This law told that it flies ``plant`` (:mod:`quadtrack.plants`): its ``plant_slot``
        gain set to 1.0 on the rigid body; itself where that changes nothing."""
        if self.plant_slot is None or plant != "rigid-body":
            return self
        gains = np.array(self.gains, dtype=float)
        gains[self.plant_slot] = 1.0
        return dataclasses.replace(self, gains=gains)

    def __post_init__(self) -> None:
        if not 0 <= self.memory_size <= MEMORY_SIZE:
            raise ConfigurationError(
                f"memory_size must be in [0, {MEMORY_SIZE}], got {self.memory_size}"
            )


class Controller(Protocol):
    """What :func:`quadtrack.simulate` accepts as a controller."""

    @property
    def name(self) -> str:
        """Name used in results, tables and figures."""
        ...

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Pack the gains for the vehicle ``params`` and model ``variant``."""
        ...


# The switching functions of the sliding-mode laws' reaching terms.
SWITCHING = ("sat", "sign")


def check_gains(
    gains: Any,
    zero_allowed: Callable[[str], bool] = lambda name: False,
    modes: Mapping[str, tuple[str, ...]] | None = None,
) -> None:
    """Check a cascade law's gains dataclass in place, one rule for all of them.

    Every number must be > 0 (>= 0 where ``zero_allowed(name)``, an option that is off at 0),
    and is stored as a float; a mode field (``modes``: name -> allowed values) one of its
    values; ``max_tilt_deg`` < 90 and ``min_tilt_cos``, ``min_thrust`` < 1 where the law has
    them. Errors name the class and the field (``SMCBSGains.k2 must be > 0, got -1.0``).
    """
    cls = type(gains).__name__
    allowed = modes or {}
    for f in dataclasses.fields(gains):
        value = getattr(gains, f.name)
        if f.name in allowed:
            if value not in allowed[f.name]:
                raise ConfigurationError(
                    f"{cls}.{f.name} must be one of {', '.join(allowed[f.name])}, got {value!r}"
                )
            continue
        check = non_negative if zero_allowed(f.name) else positive
        object.__setattr__(gains, f.name, check(cls, f.name, value))
    if getattr(gains, "max_tilt_deg", 0.0) >= 90.0:
        raise ParameterError(f"{cls}.max_tilt_deg must be < 90, got {gains.max_tilt_deg}")
    for name in ("min_tilt_cos", "min_thrust"):
        if getattr(gains, name, 0.0) >= 1.0:
            raise ParameterError(f"{cls}.{name} must be < 1, got {getattr(gains, name)}")


def pack_cascade(
    vector: np.ndarray,
    at: dict[str, int],
    controller: Any,
    params: QuadrotorParams,
    variant: str,
    tilt: Callable[[float], float] = math.sin,
) -> np.ndarray:
    """Pack into ``vector`` what every law with a position loop packs alike
    (:data:`quadtrack.layout.CASCADE`), and the nominal vehicle's coefficients.

    Parameters
    ----------
    vector : ndarray
        The law's gain vector, laid out as ``at`` (a :func:`quadtrack.layout.gain_layout`).
    at : dict
        Its offsets.
    controller : dataclass
        The controller: ``position_control``, ``feedforward`` and ``gains`` with
        ``max_tilt_deg`` [deg], ``min_tilt_cos`` [-] and ``min_thrust`` [fraction of m g].
    params : QuadrotorParams
        The vehicle the law is designed for.
    variant : str
        Model variant (``"paper-literal"`` sets the literal flag).
    tilt : callable
        What the law reads of the tilt limit: its sine (default) or its tangent.

    Returns
    -------
    ndarray
        ``vector``, filled in place.
    """
    k = controller.gains
    vector[at["position"]] = 1.0 if controller.position_control else 0.0
    vector[at["literal"]] = 1.0 if variant == "paper-literal" else 0.0
    vector[at["tilt"]] = tilt(math.radians(k.max_tilt_deg))
    vector[at["min_cos"]] = k.min_tilt_cos
    vector[at["min_u1"]] = k.min_thrust
    vector[at["feedforward"]] = 1.0 if controller.feedforward else 0.0
    vector[at["model"] :] = layout.coefficients(params)
    return vector


def controlled_signals(controller: object) -> frozenset[str]:
    """The signals ``controller`` drives to their references.

    A controller class declares them as ``controls`` (a frozenset of :data:`SIGNALS`);
    without a declaration it drives all six, less x and y when its position loop is off
    (``position_control = False``: the scenario's roll and pitch references are flown
    instead).
    """
    declared = getattr(controller, "controls", None)
    if declared is not None:
        return frozenset(declared)
    if getattr(controller, "position_control", True) is False:
        return ATTITUDE_ALTITUDE
    return SIGNALS


def drives_position(controller: object) -> bool:
    """Whether ``controller`` flies x and y (so roll and pitch are its position loop's)."""
    return {"x", "y"} <= controlled_signals(controller)


def is_compiled(law: object) -> bool:
    """Whether ``law`` is a numba dispatcher (``numba.njit``-decorated)."""
    return hasattr(law, "py_func") and hasattr(law, "signatures")


# What a law returns, as the refusals of a law that breaks it say (docs/controllers.md).
LAW_CONTRACT = (
    "the law contract (docs/controllers.md#writing-your-own) is (command: 6 floats U1..U4, "
    f"u_x, u_y, memory_rate: {MEMORY_SIZE} floats)"
)
PLAIN_LAW_CONTRACT = (
    "the law contract (docs/controllers.md#writing-your-own) of a plain Python function is "
    f"(command: 4 or 6 floats, memory_rate: at most {MEMORY_SIZE} floats), or the command alone"
)


def law_name(law: object) -> str:
    """The name of a user's law function (of the function a numba dispatcher compiles)."""
    source = getattr(law, "py_func", law)
    return str(getattr(source, "__name__", type(source).__name__))


def _kind(value: object) -> str:
    """What ``value`` is, in a few words (``"float"``, ``"complex"``, ``"array of shape (3,)"``)."""
    if isinstance(value, bool | np.bool_):
        return "bool"
    if isinstance(value, numbers.Integral):
        return "int"
    if isinstance(value, numbers.Real):
        return "float"
    if isinstance(value, numbers.Complex):
        return "complex"
    if isinstance(value, np.ndarray):
        dtype = "" if value.dtype == np.float64 else f"{value.dtype} "
        return f"{dtype}array of shape {value.shape}"
    return "None" if value is None else type(value).__name__


def _described(value: object) -> str:
    """What a law returned, in words: ``"a tuple of 3 floats"``, ``"a tuple of 6 values (float,
    complex, …)"``, ``"an array of shape (6, 1)"``."""
    if isinstance(value, tuple | list):
        sort = type(value).__name__
        kinds = [_kind(v) for v in value]
        if kinds and set(kinds) <= {"float", "int"}:
            return f"a {sort} of {len(kinds)} {'floats' if set(kinds) == {'float'} else 'numbers'}"
        shown = ", ".join(kinds[:6]) + (", …" if len(kinds) > 6 else "")
        return f"a {sort} of {len(kinds)} values ({shown})" if kinds else f"an empty {sort}"
    kind = _kind(value)
    return kind if kind == "None" else ("an " if kind[0] in "aeiou" else "a ") + kind


def _reals(value: object, sizes: Container[int], arrays: bool) -> tuple[float, ...] | None:
    """``value`` as floats where it is a flat tuple (a list or 1-D array where ``arrays``) of
    real numbers whose length is in ``sizes``; else None."""
    if arrays and isinstance(value, np.ndarray) and value.ndim == 1:
        items = value.tolist()
    elif isinstance(value, tuple) or (arrays and isinstance(value, list)):
        items = list(value)
    else:
        return None
    real = all(isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_) for v in items)
    return tuple(float(v) for v in items) if real and len(items) in sizes else None


def law_output(name: str, out: Any, plain: bool = False) -> tuple[tuple[float, ...], ...]:
    """Check what law ``name`` returned against the law contract (module docstring).

    ``plain``: the looser contract of a user's plain Python function (:func:`python_law`):
    4 or 6 inputs, at most :data:`MEMORY_SIZE` memory rates, lists or arrays, or the inputs
    alone. Returns the command (6 floats) and memory rate (:data:`MEMORY_SIZE` floats); raises
    :class:`ConfigurationError` naming what the law returned where it breaks the contract.
    """
    contract = PLAIN_LAW_CONTRACT if plain else LAW_CONTRACT
    if plain and not (isinstance(out, tuple) and len(out) == 2 and np.ndim(out[0]) == 1):
        out = (out, ZERO_MEMORY)  # the inputs alone
    if not (isinstance(out, tuple) and len(out) == 2):
        raise ConfigurationError(
            f"law {name!r} returned {_described(out)} as its result; {contract}"
        )
    command = _reals(out[0], (4, 6) if plain else (6,), arrays=plain)
    if command is None:
        raise ConfigurationError(
            f"law {name!r} returned {_described(out[0])} as its command; {contract}"
        )
    rate = _reals(out[1], range(MEMORY_SIZE + 1) if plain else (MEMORY_SIZE,), arrays=plain)
    if rate is None:
        raise ConfigurationError(
            f"law {name!r} returned {_described(out[1])} as its memory rate; {contract}"
        )
    return command + (0.0,) * (6 - len(command)), rate + (0.0,) * (MEMORY_SIZE - len(rate))


def python_law(user: Callable[..., Any]) -> Callable[..., Any]:
    """Adapt a user's plain-Python control function to the engine's law signature.

    The user's function receives ``(t, state, reference, gains, memory)`` with numpy arrays and
    may return just the inputs (length 4 or 6) or ``(inputs, memory_rate)``, each a tuple, list
    or array (:func:`law_output` checks every return). The adapter carries the function's name
    and module (``functools.wraps``).
    """
    name = law_name(user)

    @functools.wraps(user)
    def law(t: float, x: Any, ref: Any, gains: Any, memory: Any) -> Any:
        out = user(
            float(t), np.array(x, dtype=float), np.array(ref), np.array(gains), np.array(memory)
        )
        return law_output(name, out, plain=True)

    return law


@dataclass(frozen=True)
class FunctionController:
    """A user's control function with a fixed gain vector (compiled or plain Python)."""

    law: Callable[..., Any]
    gains: tuple[float, ...] = ()
    name: str = "user"
    memory_size: int = MEMORY_SIZE

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Return the function as is (compiled) or adapted (plain Python)."""
        law = self.law if is_compiled(self.law) else python_law(self.law)
        gains = np.asarray(self.gains, dtype=float).reshape(-1)
        return BoundController(self.name, law, gains, memory_size=self.memory_size)
