"""The model as python-control systems (the ``control`` extra).

:func:`to_nlsys` wraps a plant's own derivative as a ``control.NonlinearIOSystem``, and
:func:`linearize` the model's analytic Jacobians about hover as a ``control.StateSpace``, so
that a design made with python-control (``lqr``, ``place``, ``create_statefbk_iosystem``,
``input_output_response``, ``interconnect``) is made against the model quadtrack simulates.
Nothing is derived here: the right-hand sides are :func:`quadtrack.dynamics.derivatives` and
:func:`quadtrack.plants.rigid_body_derivative`, and the matrices are
:func:`quadtrack.dynamics.linearize`'s, the ones the LQR controller solves its Riccati
equation on.

Signals are named as quadtrack names them: the states and outputs of the Euler plant are the
12 values of eq. (5) (:data:`quadtrack.dynamics.STATE_NAMES`), the inputs ``U1 .. U4`` (plus
``u_x, u_y`` in the ``paper-literal`` variant). The rigid body's 18 states are
:data:`quadtrack.plants.RIGID_BODY_STATE_NAMES` and its outputs the eq. (5) measurement a
controller sees. python-control is imported on the first call, never by ``import quadtrack``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadtrack import dynamics, plants
from quadtrack._extras import require
from quadtrack.errors import ConfigurationError
from quadtrack.params import QuadrotorParams

OPERATING_POINTS: tuple[str, ...] = ("hover",)
INPUT_NAMES = ("U1", "U2", "U3", "U4")
LITERAL_INPUT_NAMES = (*INPUT_NAMES, "u_x", "u_y")


def input_names(variant: str = "coupled") -> tuple[str, ...]:
    """The inputs of the model ``variant``: ``U1 .. U4``, and ``u_x, u_y`` when literal."""
    dynamics.check_variant(variant)
    return LITERAL_INPUT_NAMES if variant == "paper-literal" else INPUT_NAMES


def _check_params(params: object) -> QuadrotorParams:
    if not isinstance(params, QuadrotorParams):
        raise ConfigurationError(f"params must be a QuadrotorParams, got {type(params).__name__}")
    return params


def to_nlsys(
    params: QuadrotorParams,
    plant: str = "euler",
    *,
    variant: str = "coupled",
    name: str | None = None,
) -> Any:
    """The plant as a ``control.NonlinearIOSystem``, continuous in time.

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle. Rotor limits, where set, act as in the engine (the commanded inputs are
        realised through clipped rotor speeds).
    plant : {"euler", "rigid-body"}
        ``"euler"``: the paper's model, 12 states in eq. (5) order [rad, rad/s, m, m/s], the
        outputs equal to the states; a vehicle with motor lag (``tau_m > 0``) is refused, as
        :func:`quadtrack.simulate` refuses it. ``"rigid-body"``: Newton-Euler with a unit
        quaternion and lagged rotors, 18 states (:data:`quadtrack.plants.RIGID_BODY_STATE_NAMES`,
        start one from an eq. (5) state with :func:`quadtrack.plants.initial_state`); its
        outputs are the 12 eq. (5) values the engine measures, the quaternion divided by its
        norm first, as the engine does after each step.
    variant : {"coupled", "paper-literal"}
        Model variant of the Euler plant (the literal one takes six inputs); the rigid body has
        only ``"coupled"``.
    name : str, optional
        The system's name in python-control (its own generic name if left out).

    Returns
    -------
    control.NonlinearIOSystem
        ``dynamics(t, x, u)`` is the plant's derivative and ``output(t, x, u)`` its
        measurement. Inputs ``U1 .. U4`` [N, N, N, N m] (``u_x, u_y`` [-] in the literal
        variant). The rigid body's yaw output is on the turn its ``psi_c`` state tells: the
        engine moves ``psi_c`` after each step, here it stays where the state started, so a
        run that turns by more than pi from there reports its yaw wrapped.
    """
    params = _check_params(params)
    dynamics.check_variant(variant)
    plants.check_plant(plant, variant)
    ct = require("control", "control")
    if plant == "euler":
        # A continuous system has no step for the lag's stability bound to refer to; the only
        # refusal that applies is the Euler plant's of any lag (its rotors are instant).
        plants.check_motors(plant, (params,), dt=0.0, scheme="rk4")

        def euler(t: float, x: np.ndarray, u: np.ndarray, _: object) -> np.ndarray:
            return dynamics.derivatives(x, u, params, variant=variant)

        return ct.nlsys(
            euler,
            None,  # outputs = states
            states=list(dynamics.STATE_NAMES),
            inputs=list(input_names(variant)),
            outputs=list(dynamics.STATE_NAMES),
            name=name,
        )

    def rigid_body(t: float, x: np.ndarray, u: np.ndarray, _: object) -> np.ndarray:
        derivative: np.ndarray = plants.rigid_body_derivative(x, u, params)[0]
        return derivative

    def measured(t: float, x: np.ndarray, u: np.ndarray, _: object) -> np.ndarray:
        settled = np.array(x, dtype=float)
        settled[6:10] /= np.linalg.norm(settled[6:10])
        measurement: np.ndarray = plants.measure(settled)[0]
        return measurement

    return ct.nlsys(
        rigid_body,
        measured,
        states=list(plants.RIGID_BODY_STATE_NAMES),
        inputs=list(INPUT_NAMES),
        outputs=list(dynamics.STATE_NAMES),
        name=name,
    )


def linearize(
    params: QuadrotorParams,
    at: str = "hover",
    *,
    variant: str = "coupled",
    name: str | None = None,
) -> Any:
    """The Euler model linearised about an operating point, as a ``control.StateSpace``.

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle. Rotor limits and motor lag are left out, as the LQR controller leaves
        them out of its design: the operating point is inside the limits and the rotors are
        taken as instant.
    at : {"hover"}
        ``"hover"``: the vehicle at rest at the origin with zero yaw, ``U = (m g, 0, 0, 0)``
        (and ``u_x = u_y = 0`` literal), the point the LQR controller designs about.
    variant : {"coupled", "paper-literal"}
        Model variant.
    name : str, optional
        The system's name in python-control.

    Returns
    -------
    control.StateSpace
        ``d(δX)/dt = A δX + B δU``, ``Y = δX``, in deviations from the operating point (the
        hover state is zero, so ``δX = X``; ``δU1 = U1 − m g``), with ``A, B`` from
        :func:`quadtrack.dynamics.linearize`, ``C`` the identity and ``D`` zero. States and
        outputs are named as :func:`to_nlsys`'s Euler plant's, inputs ``U1 .. U4``
        (``u_x, u_y``).
    """
    params = _check_params(params)
    dynamics.check_variant(variant)
    if not (isinstance(at, str) and at in OPERATING_POINTS):
        shown = repr(at) if isinstance(at, str) else type(at).__name__
        raise ConfigurationError(
            f"at: unknown operating point {shown}; allowed: {', '.join(OPERATING_POINTS)}"
        )
    ct = require("control", "control")
    a, b = dynamics.linearize(
        np.zeros(dynamics.N_STATES), dynamics.hover_inputs(params, variant), params,
        variant=variant,
    )  # fmt: skip
    return ct.ss(
        a,
        b,
        np.eye(dynamics.N_STATES),
        np.zeros(b.shape),
        states=list(dynamics.STATE_NAMES),
        inputs=list(input_names(variant)),
        outputs=list(dynamics.STATE_NAMES),
        name=name,
    )
