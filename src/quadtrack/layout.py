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
) = range(24)
N_COEFFICIENTS = 24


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
        (``[0, inf)`` without limits), and the motors' ``1/tau_m`` [1/s] and lag flag (1 with a
        lag, else 0; both 0 for instant rotors).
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
    return c
