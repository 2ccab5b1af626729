"""Layouts shared by the NumPy side and the compiled kernels: the vehicle's coefficient vector.

The compiled model and laws (:mod:`quadtrack.kernels`) read the vehicle as a flat tuple of
derived coefficients, laid out here, below both :mod:`quadtrack.dynamics` and the kernels, so
that neither imports the other for it (and the kernels import nothing above them).
"""

from __future__ import annotations

import numpy as np

from quadtrack.params import QuadrotorParams

# Layout of the coefficient vector made by `coefficients`.
(
    C_INV_M,
    C_A1,
    C_A2,
    C_A3,
    C_A4,
    C_A5,
    C_BX,
    C_BY,
    C_BZ,
    C_F1,
    C_F2,
    C_F3,
    C_F4,
    C_F5,
    C_F6,
    C_INV_B,
    C_INV_D,
    C_G,
    C_B,
    C_D,
    C_WMIN,
    C_WMAX,
    C_INV_TAU,
    C_LAG,
    C_LIMITED,
    C_KD,
    C_KZ,
) = range(27)
N_COEFFICIENTS = 27


def coefficients(params: QuadrotorParams) -> np.ndarray:
    """Flatten ``params`` into the coefficient vector the compiled model reads.

    Parameters
    ----------
    params : QuadrotorParams
        The vehicle.

    Returns
    -------
    ndarray, shape (N_COEFFICIENTS,)
        Derived coefficients: ``a1 = (Iy - Iz)/Ix``, ``a2 = Jr/Ix``, ``a3 = (Iz - Ix)/Iy``,
        ``a4 = Jr/Iy``, ``a5 = (Ix - Iy)/Iz``, input gains ``l/Ix``, ``l/Iy``, ``1/Iz``, drag rates
        ``K1 l/Ix`` ... ``K6 l/m`` [1/s], reciprocals and the squared rotor limits
        (``[0, inf)`` without limits), the motors' ``1/tau_m`` [1/s] and lag flag (1 with a
        lag, else 0; both 0 for instant rotors), and the rotor-limit flag (1 when the rotors are
        limited, else 0: a run-time choice, so limited and unlimited vehicles share one compiled
        loop), and the rotor drag per unit mass ``k_d/m``, ``k_z/m`` [m/s² per (rad/s · m/s),
        per radian: no unit].
    """
    p = params
    w_min = 0.0 if p.omega_min is None else p.omega_min**2
    w_max = np.inf if p.omega_max is None else p.omega_max**2
    c = np.empty(N_COEFFICIENTS)
    c[C_INV_M] = 1.0 / p.m
    c[C_A1] = (p.Iy - p.Iz) / p.Ix
    c[C_A2] = p.Jr / p.Ix
    c[C_A3] = (p.Iz - p.Ix) / p.Iy
    c[C_A4] = p.Jr / p.Iy
    c[C_A5] = (p.Ix - p.Iy) / p.Iz
    c[C_BX] = p.l / p.Ix
    c[C_BY] = p.l / p.Iy
    c[C_BZ] = 1.0 / p.Iz
    c[C_F1] = p.K1 * p.l / p.Ix
    c[C_F2] = p.K2 * p.l / p.Iy
    c[C_F3] = p.K3 * p.l / p.Iz
    c[C_F4] = p.K4 * p.l / p.m
    c[C_F5] = p.K5 * p.l / p.m
    c[C_F6] = p.K6 * p.l / p.m
    c[C_INV_B] = 1.0 / p.b
    c[C_INV_D] = 1.0 / p.d
    c[C_G] = p.g
    c[C_B] = p.b
    c[C_D] = p.d
    c[C_WMIN] = w_min
    c[C_WMAX] = w_max
    c[C_INV_TAU] = 1.0 / p.tau_m if p.tau_m > 0.0 else 0.0
    c[C_LAG] = 1.0 if p.tau_m > 0.0 else 0.0
    c[C_LIMITED] = 1.0 if p.has_rotor_limits else 0.0
    c[C_KD] = p.k_d / p.m
    c[C_KZ] = p.k_z / p.m
    return c


# Memory slots a law integrates (its continuous states), and the rate of a law without any.
MEMORY_SIZE = 12
ZERO_MEMORY = (0.0,) * MEMORY_SIZE


def gain_layout(*parts: tuple[str, int]) -> dict[str, int]:
    """Offsets of the consecutive named parts of a law's gain vector.

    Parameters
    ----------
    *parts : (str, int)
        Each part's name and number of entries, in vector order. The nominal vehicle's
        coefficients (:func:`coefficients`) follow as ``"model"``.

    Returns
    -------
    dict
        Part name -> offset, ``"model"`` -> where the coefficients start and ``"size"`` -> the
        vector's length.
    """
    offsets, at = {}, 0
    for name, width in (*parts, ("model", N_COEFFICIENTS)):
        if name in offsets:
            raise ValueError(f"gain layout part {name!r} named twice")
        offsets[name], at = at, at + width
    offsets["size"] = at
    return offsets


# What every law with a position loop packs alike (quadtrack.controllers.base.pack_cascade):
# whether the loop is on, the paper-literal reading, the tilt limit (its sine, or its tangent
# for the geometric law), the floors of cos(phi) cos(theta) and of U1, the feed-forward flag.
CASCADE = (
    ("position", 1),
    ("literal", 1),
    ("tilt", 1),
    ("min_cos", 1),
    ("min_u1", 1),
    ("feedforward", 1),
)
# 1.0 on the rigid-body plant (quadtrack.controllers.base.BoundController.for_plant), else 0.0.
PLANT = (("rigid_body", 1),)

# The gain vectors of the laws with a cascade, each read by its compiled law
# (quadtrack.kernels.laws) and packed by its controller (quadtrack.controllers).
SMC_BS = gain_layout(
    ("alpha", 6), ("ksat", 6), ("klin", 6), ("width", 1), ("sign", 1), ("derived", 1),
    *CASCADE, ("integral", 2),
)  # fmt: skip
STA_SMC = gain_layout(("alpha", 6), ("k1", 6), ("k2", 6), *CASCADE, *PLANT, ("band_xy", 1))
NTSMC = gain_layout(
    ("beta", 6), ("k", 6), ("lam", 6), ("power", 1), ("width", 1), ("sign", 1), *CASCADE, *PLANT,
)  # fmt: skip
GEOMETRIC = gain_layout(("kx", 2), ("kv", 2), ("kr", 2), ("komega", 2), *CASCADE, *PLANT)
BACKSTEPPING = gain_layout(("a", 12), *CASCADE)
