"""The options of the model predictive controllers, apart from the solvers that use them.

:mod:`quadtrack.controllers.mpc` and :mod:`quadtrack.controllers.nmpc` build on these; they
live here so that naming a controller (:data:`quadtrack.controllers.REGISTRY`, a scenario's
``[options.mpc]``) does not import SciPy's sparse matrices or a solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from quadtrack._validate import non_negative, positive
from quadtrack.controllers.lqr import LQRGains
from quadtrack.errors import ConfigurationError, ParameterError


@dataclass(frozen=True)
class MPCOptions:
    """What :class:`LinearMPC` optimises and how (module docstring).

    The defaults were chosen by measurement (``docs/derivations/mpc.md``, "Defaults"): at 50 Hz
    the error is half that at 25 Hz; 20 samples (0.4 s) tracked as well as 10 and 40, and 40
    took three times the OSQP iterations; one run's move took 0.1 ms (median) of the 20 ms
    period.
    """

    horizon: int = 20  # prediction samples N [-]
    sample_rate: float = 50.0  # samples per second [Hz]
    weights: LQRGains = field(default_factory=LQRGains)  # Q and R (r_literal unused)
    max_tilt_deg: float = 45.0  # bound on |phi|, |theta| of the predicted states [deg]
    feedforward: bool = True  # U_ref: the reference's nominal input instead of hover
    rotor_margin: float = 1e-3  # back-off from the rotor limits [fraction of hover omega^2]
    eps_abs: float = 1e-4  # OSQP absolute tolerance (constraint rows scaled to O(1)) [-]
    eps_rel: float = 1e-4  # OSQP relative tolerance [-]
    max_iter: int = 4000  # OSQP iterations per solve before it gives up [-]
    polishing: bool = True  # OSQP's active-set refinement: exact where it identifies the set
    unconstrained_first: bool = True  # skip the QP where the LQR rollout meets every constraint

    def __post_init__(self) -> None:
        for name in ("horizon", "max_iter"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"MPCOptions.{name} must be an integer >= 1, got {value!r}")
        for name in ("sample_rate", "eps_abs", "eps_rel"):
            object.__setattr__(self, name, positive("MPCOptions", name, getattr(self, name)))
        tilt = positive("MPCOptions", "max_tilt_deg", self.max_tilt_deg)
        if tilt >= 90.0:
            raise ParameterError(f"MPCOptions.max_tilt_deg must be < 90, got {tilt!r}")
        object.__setattr__(self, "max_tilt_deg", tilt)
        margin = non_negative("MPCOptions", "rotor_margin", self.rotor_margin)
        object.__setattr__(self, "rotor_margin", margin)
        if not isinstance(self.weights, LQRGains):
            raise ConfigurationError(
                f"MPCOptions.weights must be an LQRGains, got {type(self.weights).__name__}"
            )


@dataclass(frozen=True)
class NMPCOptions(MPCOptions):
    """:class:`MPCOptions` (``eps_*``, ``polishing`` and ``unconstrained_first`` unused) and
    the NLP's own."""

    rk4_steps: int = 1  # RK4 steps per sample period in the prediction [-]
    ipopt_tol: float = 1e-8  # IPOPT's convergence tolerance [-]
    ipopt_max_iter: int = 100  # IPOPT iterations per solve before it gives up [-]

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("rk4_steps", "ipopt_max_iter"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"NMPCOptions.{name} must be an integer >= 1, got {value!r}")
        object.__setattr__(self, "ipopt_tol", positive("NMPCOptions", "ipopt_tol", self.ipopt_tol))
