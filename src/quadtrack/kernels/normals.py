"""Standard normal draws of NumPy's default generator, compiled: PCG64 and NumPy's ziggurat.

``np.random.Generator(np.random.PCG64(seed)).standard_normal`` for many seeds costs some 5 µs
per seed in the interpreter (a bit generator and a generator object each), most of a batch's
turbulence draw. :func:`standard_normal_rows` gives the same numbers from each seed's four
PCG64 seeding words (``SeedSequence.generate_state(4, uint64)``), compiled:

- PCG64 (O'Neill's PCG XSL RR 128/64, as NumPy seeds and steps it): a 128-bit linear
  congruential state, in two 64-bit words here, ``state = state * M + inc``; the output of each
  step is its high and low words xor-ed, rotated right by the state's top 6 bits. Seeding:
  ``inc = 2 i + 1``, a step from 0, the seed added, a step;
- NumPy's standard normal: the 256-layer ziggurat of Marsaglia and Tsang as NumPy draws it, its
  layers' tables taken from numba (``numba.np.random._constants``, the tables numba's own
  ``Generator.standard_normal`` draws with), the tail by Marsaglia's method.

``tests/test_wind_draws.py`` checks every number against NumPy's own, seed by seed.
"""

from __future__ import annotations

import numpy as np
from numba.np.random._constants import fi_double, ki_double, wi_double, ziggurat_nor_inv_r
from numba.np.random._constants import ziggurat_nor_r as _nor_r

from quadtrack.kernels import exact, internal

_M32 = np.uint64(0xFFFFFFFF)
_MULT_HI = np.uint64(2549297995355413924)  # PCG's default 128-bit multiplier, high word
_MULT_LO = np.uint64(4865540595714422341)
_ONE = np.uint64(1)
_KI = np.asarray(ki_double, dtype=np.uint64)
_WI = np.asarray(wi_double, dtype=np.float64)
_FI = np.asarray(fi_double, dtype=np.float64)
_NOR_R = float(_nor_r)
_NOR_INV_R = float(ziggurat_nor_inv_r)


@internal
def _mul_high(a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The high 64 bits of the 128-bit product of two unsigned 64-bit words."""
    a0, a1 = a & _M32, a >> np.uint64(32)
    b0, b1 = b & _M32, b >> np.uint64(32)
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    middle = (p00 >> np.uint64(32)) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> np.uint64(32)) + (p10 >> np.uint64(32)) + (middle >> np.uint64(32))


@internal
def _step(hi, lo, inc_hi, inc_lo):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``state * M + inc`` modulo 2**128, each number as (high, low) words."""
    new_hi = _mul_high(lo, _MULT_LO) + lo * _MULT_HI + hi * _MULT_LO
    new_lo = lo * _MULT_LO
    out_lo = new_lo + inc_lo
    carry = _ONE if out_lo < new_lo else np.uint64(0)
    return new_hi + inc_hi + carry, out_lo


@internal
def _output(hi, lo):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """XSL RR: ``rotr64(hi ^ lo, hi >> 58)``."""
    value = hi ^ lo
    rot = hi >> np.uint64(58)
    return (value >> rot) | (value << ((np.uint64(64) - rot) & np.uint64(63)))


@internal
def _double(word):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """A uniform double in [0, 1) from a 64-bit output, as NumPy makes one."""
    return np.float64(word >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@exact
def standard_normal_rows(words, out):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``out[k].ravel()`` = the first standard normals of the PCG64 seeded by ``words[k]``.

    ``words`` is ``(n, 4)`` uint64, each row a bit generator's seeding words (seed high, low,
    increment high, low); ``out`` is ``(n, ...)`` float64, filled row by row in C order.
    """
    n = words.shape[0]
    flat = out.reshape(n, -1)
    for k in range(n):
        inc_hi = (words[k, 2] << _ONE) | (words[k, 3] >> np.uint64(63))
        inc_lo = (words[k, 3] << _ONE) | _ONE
        hi, lo = _step(np.uint64(0), np.uint64(0), inc_hi, inc_lo)
        lo_sum = lo + words[k, 1]
        hi = hi + words[k, 0] + (_ONE if lo_sum < lo else np.uint64(0))
        hi, lo = _step(hi, lo_sum, inc_hi, inc_lo)
        for i in range(flat.shape[1]):
            while True:
                hi, lo = _step(hi, lo, inc_hi, inc_lo)
                r = _output(hi, lo)
                idx = np.int64(r & np.uint64(0xFF))
                r = r >> np.uint64(8)
                rabs = (r >> _ONE) & np.uint64(0x000FFFFFFFFFFFFF)
                x = np.float64(rabs) * _WI[idx]
                if r & _ONE:
                    x = -x
                if rabs < _KI[idx]:  # nearly always
                    break
                if idx == 0:  # the tail, beyond the base layer
                    while True:
                        hi, lo = _step(hi, lo, inc_hi, inc_lo)
                        xx = -_NOR_INV_R * np.log1p(-_double(_output(hi, lo)))
                        hi, lo = _step(hi, lo, inc_hi, inc_lo)
                        yy = -np.log1p(-_double(_output(hi, lo)))
                        if yy + yy > xx * xx:
                            break
                    x = -(_NOR_R + xx) if (rabs >> np.uint64(8)) & _ONE else _NOR_R + xx
                    break
                hi, lo = _step(hi, lo, inc_hi, inc_lo)
                u = _double(_output(hi, lo))
                if (_FI[idx - 1] - _FI[idx]) * u + _FI[idx] < np.exp(-0.5 * x * x):
                    break
            flat[k, i] = x
