"""Vehicle parameters of the quadrotor model (paper Table 1).

All values are SI. The drag constants ``K1..K6`` enter the model as ``K·l/I`` and ``K·l/m``
exactly as the paper prints them (see ``docs/paper-errata.md``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from quadtrack._validate import non_negative, positive
from quadtrack.errors import ConfigurationError, ParameterError

_TABLE1: dict[str, float] = {
    "Ix": 7.5e-3,
    "Iy": 7.5e-3,
    "Iz": 1.3e-2,
    "b": 3.13e-5,
    "d": 7.5e-7,
    "Jr": 6e-5,
    "l": 0.23,
    "g": 9.8,
    "K1": 0.01,
    "K2": 0.01,
    "K3": 0.01,
    "K4": 0.012,
    "K5": 0.012,
    "K6": 0.012,
}

_PRESETS: dict[str, dict[str, float]] = {
    # Table 1 as printed: m = 0.23 kg (equal to the arm length; likely a typo, see errata).
    "paper": {"m": 0.23, **_TABLE1},
    # Bouabdallah's OS4, the vehicle Table 1 was taken from: the same values with m = 0.65 kg.
    "os4": {"m": 0.65, **_TABLE1},
}


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters of the quadrotor (paper Table 1), validated on construction.

    Every Table 1 field must be finite and strictly positive. Rotor-speed limits are optional:
    ``None`` means unlimited; when either is set, the commanded inputs are realised through
    rotor speeds clipped to ``[omega_min, omega_max]``, and the hover rotor speed
    ``sqrt(m g / (4 b))`` (thrust ``b Omega^2`` per rotor) must lie strictly inside them: a
    vehicle that cannot hover is refused. The motor time constant ``tau_m``
    (finite, >= 0) lags each rotor behind its commanded speed on the rigid-body plant
    (:mod:`quadtrack.kernels.rigid_body`); the Euler plant is the paper's, with instant rotors.
    """

    m: float  # mass [kg]
    Ix: float  # roll moment of inertia [kg m^2]
    Iy: float  # pitch moment of inertia [kg m^2]
    Iz: float  # yaw moment of inertia [kg m^2]
    b: float  # thrust coefficient [N s^2]
    d: float  # rotor drag (yaw torque) coefficient [N m s^2]
    Jr: float  # rotor inertia [kg m^2]
    l: float  # arm length [m]
    g: float  # gravitational acceleration [m/s^2]
    K1: float  # roll drag constant [N s/m], enters as K1 l / Ix
    K2: float  # pitch drag constant [N s/m], enters as K2 l / Iy
    K3: float  # yaw drag constant [N s/m], enters as K3 l / Iz
    K4: float  # z drag constant [N s/m], enters as K4 l / m
    K5: float  # x drag constant [N s/m], enters as K5 l / m
    K6: float  # y drag constant [N s/m], enters as K6 l / m
    omega_min: float | None = None  # lowest rotor speed [rad/s]; None: no lower limit beyond 0
    omega_max: float | None = None  # highest rotor speed [rad/s]; None: unlimited
    tau_m: float = 0.0  # motor time constant [s] (rigid-body plant); 0: rotors follow instantly

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ("omega_min", "omega_max"):
                if value is not None:
                    object.__setattr__(
                        self, field.name, non_negative("QuadrotorParams", field.name, value)
                    )
                continue
            check = non_negative if field.name == "tau_m" else positive
            object.__setattr__(self, field.name, check("QuadrotorParams", field.name, value))
        low, high = self.omega_min, self.omega_max
        if low is not None and high is not None and not low < high:
            raise ParameterError(
                f"QuadrotorParams.omega_min must be < omega_max, got {low!r} >= {high!r}"
            )
        if high == 0.0:
            raise ParameterError("QuadrotorParams.omega_max must be > 0, got 0.0")
        # Limited rotors must be able to hold the vehicle up, and to let it down: the hover
        # speed lies strictly inside the limits (at a limit every rotor is pinned there, with
        # nothing left to control it by). Else a run falls or climbs away and still completes.
        hover, weight = self.hover_rotor_speed, self.hover_thrust
        if high is not None and not hover < high:
            raise ParameterError(
                f"QuadrotorParams.omega_max must be > the hover rotor speed sqrt(m g / (4 b)) = "
                f"{hover:.4g} rad/s, got {high:g} rad/s: the rotors' most thrust 4 b omega_max^2 = "
                f"{4.0 * self.b * high**2:.4g} N does not exceed m g = {weight:.4g} N"
            )
        if low is not None and not low < hover:
            raise ParameterError(
                f"QuadrotorParams.omega_min must be < the hover rotor speed sqrt(m g / (4 b)) = "
                f"{hover:.4g} rad/s, got {low:g} rad/s: the rotors' least thrust 4 b "
                f"omega_min^2 = {4.0 * self.b * low**2:.4g} N is not below m g = {weight:.4g} N"
            )

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> QuadrotorParams:
        """Return a named parameter set, optionally with some fields replaced.

        Parameters
        ----------
        name : {"paper", "os4"}
            ``"paper"`` is Table 1 exactly (m = 0.23 kg); ``"os4"`` is the OS4 vehicle
            Table 1 was taken from (m = 0.65 kg, all else equal).
        **overrides
            Field values to replace, e.g. ``m=0.5``.
        """
        if name not in _PRESETS:
            allowed = ", ".join(sorted(_PRESETS))
            raise ConfigurationError(f"unknown vehicle preset {name!r}; allowed: {allowed}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigurationError(
                f"unknown QuadrotorParams field {unknown[0]!r}; allowed: {', '.join(sorted(known))}"
            )
        return cls(**{**_PRESETS[name], **overrides})

    @staticmethod
    def preset_names() -> tuple[str, ...]:
        """Names accepted by :meth:`preset`."""
        return tuple(sorted(_PRESETS))

    @property
    def has_rotor_limits(self) -> bool:
        """Whether rotor speeds are clipped (either limit set)."""
        return self.omega_min is not None or self.omega_max is not None

    @property
    def hover_thrust(self) -> float:
        """Total thrust that balances gravity, ``m g`` [N]."""
        return self.m * self.g

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at hover, ``sqrt(m g / (4 b))`` [rad/s]."""
        return math.sqrt(self.m * self.g / (4.0 * self.b))
