"""Linear-quadratic regulator about hover (the paper's §3.2), applied to the nonlinear model.

The model is linearised about hover with :func:`quadtrack.dynamics.linearize` (inputs as
deviations ``δU1 = U1 − m g``, U2, U3, U4; plus ``u_x, u_y`` in the paper-literal model), the gain
is ``K = R⁻¹ Bᵀ S`` with ``S`` from SciPy's continuous algebraic Riccati solver (what
python-control's ``lqr`` computes, and is tested against), and the law is

    U = U_ref − K (X − X_ref),

with ``X_ref`` the reference values and rates of the six channels. ``U_ref`` is the hover input
``(m g, 0, 0, 0)``, or with ``feedforward`` (coupled model) the nominal input of the reference:
``U1 = m |p̈ + D ṗ + g e3|`` and U2-U4 from the reference's angular accelerations through the
model's attitude equations (:mod:`quadtrack.flatness`); for a step reference the two are equal.
The paper's printed A and B are not the Jacobians of its model (errata E9); this uses the
correct ones. Without position
control the x, y columns of K are dropped and roll and pitch track their references.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from quadtrack import dynamics, layout
from quadtrack._validate import positive
from quadtrack.controllers.base import BoundController
from quadtrack.errors import ConfigurationError
from quadtrack.params import QuadrotorParams

# Default weights by Bryson's rule, 1 / (acceptable deviation)^2: 0.1 rad and 1 rad/s on the
# angles, 0.1 m and 0.5 m/s on the positions, 1 N on U1, 0.05 N on U2, U3, 0.01 N m on U4 of
# the paper's vehicle. The input weights are the paper vehicle's: bind rescales them to the
# vehicle flown (input_scales), so that they weigh the same accelerations on every vehicle.
DEFAULT_Q = (100.0, 1.0, 100.0, 1.0, 100.0, 1.0, 100.0, 4.0, 100.0, 4.0, 100.0, 4.0)
DEFAULT_R = (1.0, 400.0, 400.0, 10000.0)
DEFAULT_R_LITERAL = (400.0, 400.0)  # u_x, u_y [-]: 0.05


def _weights(owner: str, values: Sequence[float], size: int) -> tuple[float, ...]:
    if not isinstance(values, Sequence) or isinstance(values, str):
        raise ConfigurationError(
            f"LQRGains.{owner} must be a list of {size} numbers, got {type(values).__name__} "
            f"{values!r}"
        )
    if len(values) != size:
        raise ConfigurationError(f"LQRGains.{owner} must have {size} entries, got {len(values)}")
    return tuple(positive("LQRGains", f"{owner}[{i}]", v) for i, v in enumerate(values))


@dataclass(frozen=True)
class LQRGains:
    """Diagonal LQR weights: ``Q`` on the 12 states (eq. 5 order), ``R`` on the inputs.

    ``r`` is given for the paper's vehicle and rescaled to the vehicle flown
    (:func:`input_scales`): the same ``r`` asks for the same accelerations on every vehicle.
    """

    q: tuple[float, ...] = DEFAULT_Q  # state weights [1/unit^2]
    r: tuple[float, ...] = DEFAULT_R  # input weights U1..U4 [1/unit^2], the paper vehicle's
    r_literal: tuple[float, ...] = DEFAULT_R_LITERAL  # u_x, u_y weights (paper-literal model)

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _weights("q", self.q, 12))
        object.__setattr__(self, "r", _weights("r", self.r, 4))
        object.__setattr__(self, "r_literal", _weights("r_literal", self.r_literal, 2))


def input_scales(params: QuadrotorParams) -> tuple[float, float, float, float]:
    """Factors on the weights ``R`` of U1..U4 that make them weigh the same accelerations on
    ``params`` as on the paper's vehicle.

    An input buys an acceleration through ``m`` (U1 [N]: ``z̈ = U1/m``), ``Ix/l``, ``Iy/l``
    (U2, U3 [N]: ``φ̈ = U2 l/Ix``) and ``Iz`` (U4 [N m]): a deviation of ``δU`` on the paper's
    vehicle is one of ``δU · s`` on ``params``, with ``s`` the ratio of those. Its weight
    ``1/δU²`` becomes ``1/(δU s)²``, i.e. ``r / s²``. Every factor is exactly 1.0 on the paper's
    vehicle (a ratio of equal floats), whose gains stay bit for bit those it always had.
    """
    paper = QuadrotorParams.preset("paper")
    return (
        (paper.m / params.m) ** 2,
        ((paper.Ix / paper.l) / (params.Ix / params.l)) ** 2,
        ((paper.Iy / paper.l) / (params.Iy / params.l)) ** 2,
        (paper.Iz / params.Iz) ** 2,
    )


def lqr_gain(
    params: QuadrotorParams, gains: LQRGains, variant: str = "coupled"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``K, S, E`` of the hover LQR (as python-control's ``lqr`` returns them), K shaped
    (inputs, 12), E the closed-loop eigenvalues of ``A − B K``."""
    k, s, e = _solve(params, gains, variant)
    return k.copy(), s.copy(), e.copy()


# Solving the Riccati equation takes about 3 ms, as long as simulating 10 s of a single run;
# every simulate() binds the controller again, so repeated runs of one design reuse it.
@lru_cache(maxsize=128)
def _solve(
    params: QuadrotorParams, gains: LQRGains, variant: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a, b = dynamics.linearize(
        np.zeros(12), dynamics.hover_inputs(params, variant), params, variant=variant
    )
    # SciPy's solver directly: python-control's lqr calls the same one, but importing
    # python-control (and with it scipy.signal) took 3.5 s of a 4.5 s 'quadtrack run I'.
    from scipy.linalg import solve_continuous_are

    weights = tuple(w * s for w, s in zip(gains.r, input_scales(params), strict=True))
    r = np.diag(weights + (gains.r_literal if variant == "paper-literal" else ()))
    s = solve_continuous_are(a, b, np.diag(gains.q), r)
    k = np.linalg.solve(r, b.T @ s)
    return k, s, np.linalg.eigvals(a - b @ k)


@dataclass(frozen=True)
class LQR:
    """Hover LQR on the nonlinear model (module docstring)."""

    gains: LQRGains = field(default_factory=LQRGains)
    position_control: bool = True
    feedforward: bool = True  # nominal input of the reference instead of hover (docstring)
    name: str = "lqr"

    def bind(self, params: QuadrotorParams, variant: str) -> BoundController:
        """Solve the Riccati equation for the nominal vehicle and pack ``K``."""
        k, _, eigenvalues = lqr_gain(params, self.gains, variant)
        full = np.zeros((6, 12))
        full[: k.shape[0]] = k
        if not self.position_control:
            full[:, 8:12] = 0.0
        feedforward = self.feedforward and variant == "coupled"
        vector = np.concatenate(
            [[params.m * params.g], full.ravel(), [float(feedforward)],
             layout.coefficients(params)]
        )  # fmt: skip
        from quadtrack.kernels.laws.lqr import lqr_law

        return BoundController(
            self.name,
            lqr_law,
            vector,
            description={
                "K": k.tolist(),
                "closed_loop_eigenvalues": [[z.real, z.imag] for z in eigenvalues],
            },
        )
