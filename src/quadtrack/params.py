"""Vehicle parameters of the quadrotor model (paper Table 1), and the named vehicles.

All values are SI. The drag constants ``K1..K6`` enter the model as ``K·l/I`` and ``K·l/m``
exactly as the paper prints them (see ``docs/paper-errata.md``): ``K·l`` is the linear damping
coefficient, ``K1 l`` [N m s/rad] on a body rate, ``K4 l`` [N s/m] on a velocity. The presets'
numbers, their sources and unit conversions are in ``docs/vehicles.md``
(:mod:`quadtrack.vehicles` reads a scenario's ``[vehicle]`` table onto them).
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

# Every preset gives every field; docs/vehicles.md gives each number's source and conversion
# (tests/test_vehicles.py parses its tables against these). Rotor inertia and drag are 0 where
# the source's model has none (it leaves the gyroscopic torque or that drag out).
_PRESETS: dict[str, dict[str, float]] = {
    # Table 1 as printed: m = 0.23 kg (equal to the arm length; likely a typo, see errata).
    "paper": {"m": 0.23, **_TABLE1, "k_d": 0.0, "k_z": 0.0},
    # Bouabdallah's OS4, the vehicle Table 1 was taken from: the same values with m = 0.65 kg.
    "os4": {"m": 0.65, **_TABLE1, "k_d": 0.0, "k_z": 0.0},
    # Foerster's system identification of the Crazyflie 2.0 (ETH Zurich, 2015), whose airframe,
    # motors and propellers the 2.1 keeps; the motor lag and rotor drag are RotorPy's.
    "crazyflie-2.1": {
        "m": 0.027, "Ix": 1.4e-5, "Iy": 1.4e-5, "Iz": 2.17e-5, "b": 2.8816e-8, "d": 7.2404e-10,
        "Jr": 0.0, "l": 0.0397, "g": 9.81, "K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0,
        "K5": 0.0, "K6": 0.0, "omega_min": 0.0, "omega_max": 2274.0, "tau_m": 0.072,
        "k_d": 1.02506e-6, "k_z": 7.553e-7,
    },
    # The AscTec Hummingbird as RotorPy's hummingbird_params gives it.
    "hummingbird": {
        "m": 0.5, "Ix": 3.65e-3, "Iy": 3.68e-3, "Iz": 7.03e-3, "b": 5.57e-6, "d": 1.36e-7,
        "Jr": 0.0, "l": 0.17, "g": 9.81, "K1": 0.0, "K2": 0.0, "K3": 0.0, "K4": 0.0,
        "K5": 0.0, "K6": 0.0, "omega_min": 0.0, "omega_max": 1500.0, "tau_m": 0.005,
        "k_d": 1.19e-4, "k_z": 2.32e-4,
    },
    # PX4's simulation-in-hardware quadrotor X with its default SIH_* parameters.
    "px4-sih-1kg": {
        "m": 1.0, "Ix": 0.025, "Iy": 0.025, "Iz": 0.03, "b": 5e-6, "d": 1e-7,
        "Jr": 0.0, "l": 0.28284, "g": 9.80665, "K1": 0.08839, "K2": 0.08839, "K3": 0.08839,
        "K4": 3.5356, "K5": 3.5356, "K6": 3.5356, "omega_min": 0.0, "omega_max": 1000.0,
        "tau_m": 0.05, "k_d": 0.0, "k_z": 0.0,
    },
}  # fmt: skip

# Where a vehicle stops making physical sense. A rotor's spin inertia is a small part of the
# body's (its mass sits inside the rotor disc, the body's out at the arms): Jr above a tenth of
# the roll or pitch inertia is a rotor inertia from another vehicle. A drag time constant
# (I/(K l) or m/(K l)) shorter than the attitude time scale sqrt(I/(l m g)) (how long the hover
# thrust on one arm takes to turn the body by half a radian) is a drag from another vehicle:
# the air would stop the body before its own rotors could turn it.
ROTOR_INERTIA_SHARE = 0.1
_MAY_BE_ZERO = frozenset({"Jr", "K1", "K2", "K3", "K4", "K5", "K6", "tau_m", "k_d", "k_z"})
_ROTATIONAL_DRAG = (("K1", "Ix"), ("K2", "Iy"), ("K3", "Iz"))
_TRANSLATIONAL_DRAG = ("K4", "K5", "K6")
_ROTOR_DRAG = ("k_d", "k_z")


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters of the quadrotor (paper Table 1), validated on construction.

    Every Table 1 field must be finite and strictly positive, but for the rotor inertia ``Jr``
    and the drag constants ``K1..K6``, which may be 0 (a gyro-free or drag-free idealisation).
    What would make no physical sense for the vehicle is refused with the numbers: ``Jr`` above
    :data:`ROTOR_INERTIA_SHARE` of ``min(Ix, Iy)``, and a drag time constant ``I/(K l)`` or
    ``m/(K l)`` shorter than the attitude time scale :attr:`attitude_time_scale` (and for the
    rotor drag ``k_d``, ``k_z``, ``m/(4 k Omega_hover)``). Rotor-speed limits are optional:
    ``None`` means unlimited; when either is set, the commanded inputs are realised through
    rotor speeds clipped to ``[omega_min, omega_max]``, and the hover rotor speed
    ``sqrt(m g / (4 b))`` (thrust ``b Omega^2`` per rotor) must lie strictly inside them: a
    vehicle that cannot hover is refused. The motor time constant ``tau_m``
    (finite, >= 0) lags each rotor behind its commanded speed on the rigid-body plant
    (:mod:`quadtrack.kernels.rigid_body`); the Euler plant is the paper's, with instant rotors.
    The rotor drag ``k_d``, ``k_z`` (finite, >= 0; RotorPy's H-force) acts on the rigid-body
    plant only: the Euler plant's drag is the paper's ``K4..K6``.
    """

    m: float  # mass [kg]
    Ix: float  # roll moment of inertia [kg m^2]
    Iy: float  # pitch moment of inertia [kg m^2]
    Iz: float  # yaw moment of inertia [kg m^2]
    b: float  # thrust coefficient [N s^2]
    d: float  # rotor drag (yaw torque) coefficient [N m s^2]
    Jr: float  # rotor inertia [kg m^2], >= 0 (0: no gyroscopic torque)
    l: float  # arm length: centre of mass to each rotor [m]
    g: float  # gravitational acceleration [m/s^2]
    # Drag, >= 0 (0: none). K l is the damping: torque K1 l dphi [N m], force K4 l dz [N].
    K1: float  # roll drag constant [N s] (K1 l in N m s/rad), enters as K1 l / Ix
    K2: float  # pitch drag constant [N s] (K2 l in N m s/rad), enters as K2 l / Iy
    K3: float  # yaw drag constant [N s] (K3 l in N m s/rad), enters as K3 l / Iz
    K4: float  # z drag constant [N s/m^2] (K4 l in N s/m), enters as K4 l / m
    K5: float  # x drag constant [N s/m^2] (K5 l in N s/m), enters as K5 l / m
    K6: float  # y drag constant [N s/m^2] (K6 l in N s/m), enters as K6 l / m
    omega_min: float | None = None  # lowest rotor speed [rad/s]; None: no lower limit beyond 0
    omega_max: float | None = None  # highest rotor speed [rad/s]; None: unlimited
    tau_m: float = 0.0  # motor time constant [s] (rigid-body plant); 0: rotors follow instantly
    # Rotor drag (the H-force, rigid-body plant), >= 0 (0: none): each rotor at speed Omega
    # pulls on the air-relative velocity with k |Omega| [N per m/s], k_d in the rotor plane,
    # k_z along the body z axis.
    k_d: float = 0.0  # rotor drag coefficient in the rotor plane [N s^2/m] (N/(m/s) per rad/s)
    k_z: float = 0.0  # rotor drag coefficient along body z [N s^2/m] (N/(m/s) per rad/s)

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ("omega_min", "omega_max"):
                if value is not None:
                    object.__setattr__(
                        self, field.name, non_negative("QuadrotorParams", field.name, value)
                    )
                continue
            check = non_negative if field.name in _MAY_BE_ZERO else positive
            object.__setattr__(self, field.name, check("QuadrotorParams", field.name, value))
        self._check_physical_sense()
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

    def _check_physical_sense(self) -> None:
        """Refuse a rotor inertia or a drag that cannot belong to this body (module notes)."""
        inertia = min(self.Ix, self.Iy)
        if self.Jr > ROTOR_INERTIA_SHARE * inertia:
            raise ParameterError(
                f"QuadrotorParams.Jr must be <= {ROTOR_INERTIA_SHARE:g} min(Ix, Iy) = "
                f"{ROTOR_INERTIA_SHARE * inertia:.4g} kg m^2 (a rotor is a small part of the "
                f"body), got {self.Jr:.4g} kg m^2, {self.Jr / inertia:.3g} times the body's"
            )
        scale = self.attitude_time_scale
        drags = [(k, i, getattr(self, i), "N s") for k, i in _ROTATIONAL_DRAG]
        drags += [(k, "m", self.m, "N s/m^2") for k in _TRANSLATIONAL_DRAG]
        for name, over, inertia_or_mass, unit in drags:
            damping = getattr(self, name) * self.l
            if damping > 0.0 and inertia_or_mass / damping < scale:
                raise ParameterError(
                    f"QuadrotorParams.{name} must leave a drag time constant {over}/({name} l) "
                    f"longer than the attitude time scale sqrt(min(Ix, Iy) / (l m g)) = "
                    f"{scale:.3g} s, got {name} = {getattr(self, name):.4g} {unit}: "
                    f"{over}/({name} l) = {inertia_or_mass / damping:.3g} s"
                )
        # The rotor drag damps a velocity by 4 k Omega_hover [N s/m] at hover.
        hover = self.hover_rotor_speed
        for name in _ROTOR_DRAG:
            damping = 4.0 * getattr(self, name) * hover
            if damping > 0.0 and self.m / damping < scale:
                raise ParameterError(
                    f"QuadrotorParams.{name} must leave a drag time constant "
                    f"m/(4 {name} Omega_hover) longer than the attitude time scale "
                    f"sqrt(min(Ix, Iy) / (l m g)) = {scale:.3g} s at the hover rotor speed "
                    f"Omega_hover = {hover:.4g} rad/s, got {name} = {getattr(self, name):.4g} "
                    f"N s^2/m: m/(4 {name} Omega_hover) = {self.m / damping:.3g} s"
                )

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> QuadrotorParams:
        """Return a named parameter set, optionally with some fields replaced.

        Parameters
        ----------
        name : {"paper", "os4", "crazyflie-2.1", "hummingbird", "px4-sih-1kg"}
            ``"paper"`` is Table 1 exactly (m = 0.23 kg); ``"os4"`` is the OS4 vehicle
            Table 1 was taken from (m = 0.65 kg, all else equal); the others are the real
            vehicles of ``docs/vehicles.md``, with rotor limits and a motor lag (which needs
            the rigid-body plant, or ``tau_m=0``).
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
    def attitude_time_scale(self) -> float:
        """``sqrt(min(Ix, Iy) / (l m g))`` [s]: the hover thrust on one arm turns the body by
        half a radian in this time."""
        return math.sqrt(min(self.Ix, self.Iy) / (self.l * self.m * self.g))

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at hover, ``sqrt(m g / (4 b))`` [rad/s]."""
        return math.sqrt(self.m * self.g / (4.0 * self.b))
