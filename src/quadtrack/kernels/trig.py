"""Branch-free sine/cosine, arcsine and two-argument arctangent for the compiled hot loops.

libm's ``sin``/``cos`` are opaque calls that stop LLVM from vectorising a loop over vehicles. These
polynomial versions are plain arithmetic, so the batched engine runs them four lanes at a time.
All compiled code (the model and the controllers, single and batched) uses them, which keeps the
single-run and batched paths bit-for-bit the same physics. Accuracy against libm is tested:
about 2e-16 absolute for |x| <= 1e6 rad (``sincos``), 2e-15 on [-1, 1] (``asin``) and
1e-15 for ``atan2`` in every quadrant.
"""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np

from quadtrack.kernels import inline

# Taylor coefficients 1/n! of the reduced-argument series; |r| <= pi/4 makes the first omitted
# terms (r^17/17!, r^18/18!) smaller than 1e-16.
_S3, _S5, _S7, _S9, _S11, _S13, _S15 = (
    (-1.0) ** k / math.factorial(2 * k + 1) for k in range(1, 8)
)
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16 = (
    (-1.0) ** k / math.factorial(2 * k) for k in range(1, 9)
)
_TWO_OVER_PI = 2.0 / math.pi
_PIO2_HI = 1.5707963267948966  # pi/2 rounded to double
_PIO2_LO = 6.123233995736766e-17  # pi/2 - _PIO2_HI


def _split_pio2() -> tuple[float, float, float]:
    """pi/2 as three doubles of at most 32 significant bits each (Cody-Waite reduction).

    With 32-bit parts, ``k * part`` is exact for |k| < 2**21, so ``x - k pi/2`` keeps full
    accuracy up to |x| of about 3e6 rad.
    """
    digits = Decimal("1.57079632679489661923132169163975144209858469968755291048747229615390820")
    parts = []
    rest = digits
    for _ in range(3):
        mantissa, exponent = math.frexp(float(rest))
        part = math.ldexp(math.floor(mantissa * 2.0**32) / 2.0**32, exponent)
        parts.append(part)
        rest -= Decimal(part)
    return parts[0], parts[1], parts[2]


_PIO2_1, _PIO2_2, _PIO2_3 = _split_pio2()


def _asin_series() -> tuple[float, ...]:
    """Chebyshev coefficients of asin(s)/s as a function of u = 8 s^2 - 1 on [-1, 1].

    The nearest singularity (s^2 = 1) lies at u = 7, so the series converges like 13.9^-n;
    13 terms leave under 3e-16. It is evaluated by Clenshaw's recurrence, never converted to
    monomials (that conversion alone costs about 1e-14).
    """
    cheb = np.polynomial.chebyshev.Chebyshev.interpolate(
        lambda u: _asin_over_s((u + 1.0) / 8.0), 12, domain=[-1.0, 1.0]
    )
    return tuple(float(c) for c in cheb.coef)


def _asin_over_s(z: np.ndarray) -> np.ndarray:
    s = np.sqrt(z)
    safe = np.where(s == 0.0, 1.0, s)
    return np.where(s == 0.0, 1.0, np.arcsin(safe) / safe)


_ASIN = _asin_series()
_N_ASIN = len(_ASIN)
_TAN_PI_8 = math.tan(math.pi / 8)


def _atan_series() -> tuple[float, ...]:
    """Coefficients, lowest first, of a polynomial in ``u = v^2`` equal to atan(v)/v to
    rounding for ``|v| <= tan(pi/8)``.

    Interpolated at Chebyshev points of ``u`` in [0, tan^2(pi/8)]: the nearest singularity
    (``u = -1``) is 12.7 half-widths away, so degree 9 leaves under 1e-17, and on so short an
    interval the conversion to powers of ``u`` (for Horner's rule, half Clenshaw's work) costs
    nothing measurable.
    """

    def f(u: np.ndarray) -> np.ndarray:
        v = np.sqrt(u)
        safe = np.where(v == 0.0, 1.0, v)
        return np.where(v == 0.0, 1.0, np.arctan(safe) / safe)

    cheb = np.polynomial.chebyshev.Chebyshev.interpolate(f, 9, domain=[0.0, _TAN_PI_8**2])
    power = cheb.convert(kind=np.polynomial.Polynomial, domain=[-1.0, 1.0], window=[-1.0, 1.0])
    return tuple(float(c) for c in power.coef)


_ATAN = _atan_series()
_N_ATAN = len(_ATAN)


@inline
def sincos(x: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """Return ``(sin x, cos x)`` without branches or libm calls."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    r2 = r * r
    s = r + r * r2 * (
        _S3 + r2 * (_S5 + r2 * (_S7 + r2 * (_S9 + r2 * (_S11 + r2 * (_S13 + r2 * _S15)))))
    )
    c = 1.0 + r2 * (
        _C2
        + r2 * (_C4 + r2 * (_C6 + r2 * (_C8 + r2 * (_C10 + r2 * (_C12 + r2 * (_C14 + r2 * _C16))))))
    )
    # Quadrant q = k mod 4 selects (s, c), (c, -s), (-s, -c), (-c, s). Blend with exact 0/1
    # weights rather than branch: numba lowers conditional expressions to branches, which
    # LLVM does not always turn back into vector selects.
    half = np.floor(k * 0.5)
    odd = k - 2.0 * half  # 0 or 1
    sign = 1.0 - 2.0 * (half - 2.0 * np.floor(half * 0.5))  # +1 for q in {0, 1}, -1 otherwise
    even = 1.0 - odd
    sin_x = sign * (s * even + c * odd)
    cos_x = sign * (c * even - s * odd)
    return sin_x, cos_x


@inline
def asin(x: float) -> float:  # pragma: no cover - compiled
    """Arcsine of ``x`` in [-1, 1] without branches or libm calls (NaN outside, like libm)."""
    a = abs(x)
    large = a > 0.5
    # asin(a) = pi/2 - 2 asin(sqrt((1 - a)/2)) moves |a| > 1/2 into [0, 1/2].
    z = 0.5 * (1.0 - a) if large else a * a
    s = math.sqrt(z) if large else a
    u = 8.0 * z - 1.0
    # Clenshaw: b_k = c_k + 2 u b_{k+1} - b_{k+2}; the constant tuple unrolls at compile time.
    b1 = 0.0
    b2 = 0.0
    for k in range(_N_ASIN - 1, 0, -1):
        b1, b2 = _ASIN[k] + 2.0 * u * b1 - b2, b1
    p = _ASIN[0] + u * b1 - b2
    r = s * p
    r = _PIO2_HI - 2.0 * r + _PIO2_LO if large else r
    return -r if x < 0.0 else r


@inline
def atan2(y: float, x: float) -> float:  # pragma: no cover - compiled
    """``atan2(y, x)`` in [-pi, pi] without branches or libm calls (0 for ``(0, 0)``).

    With ``lo``, ``hi`` the smaller and larger magnitude, ``atan(lo / hi)`` in [0, pi/4] is
    ``atan v`` for ``v = lo / hi`` up to ``tan(pi/8)``, else ``pi/4 + atan v`` for
    ``v = (lo - hi) / (lo + hi)``: one division, and ``|v| <= tan(pi/8)``, where a polynomial
    of degree 9 in ``v^2`` (:func:`_atan_series`) is exact to rounding. The octant is then restored with exact
    reflections.
    """
    ay = abs(y)
    ax = abs(x)
    lo = min(ax, ay)
    hi = max(ax, ay)
    far = lo > _TAN_PI_8 * hi
    v = (lo - hi if far else lo) / max(lo + hi if far else hi, 1e-300)
    u = v * v
    p = 0.0
    for k in range(_N_ATAN - 1, -1, -1):  # Horner; the constant tuple unrolls at compile time
        p = p * u + _ATAN[k]
    a = v * p
    a = (0.5 * _PIO2_HI + a) + 0.5 * _PIO2_LO if far else a
    angle: float = _octant(a, y, x)
    return angle


@inline
def _octant(a: float, y: float, x: float) -> float:  # pragma: no cover - compiled
    """The angle of ``(x, y)`` from ``a = atan(min(|x|, |y|) / max(|x|, |y|))`` in
    [0, pi/4]: exact reflections into the point's octant."""
    ay = abs(y)
    ax = abs(x)
    a = (_PIO2_HI - a) + _PIO2_LO if ay > ax else a
    a = (2.0 * _PIO2_HI - a) + 2.0 * _PIO2_LO if x < 0.0 else a
    return -a if y < 0.0 else a
