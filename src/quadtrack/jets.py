"""Second-order jets: a quantity with its first two time derivatives, carried through formulas.

A :class:`Jet` holds arrays ``(value, d1, d2)`` of one quantity over many times. Arithmetic and
the few functions the flatness map needs (:mod:`quadtrack.flatness`) apply the chain rule
exactly, so a formula written once gives its value, rate and acceleration together, analytic
(no finite differences). The rules, for ``w = f(u)``: ``w' = f'(u) u'`` and
``w'' = f''(u) u'² + f'(u) u''``; for products, Leibniz's ``(uv)'' = u''v + 2u'v' + uv''``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Jet:
    """A quantity and its first two derivatives, each an array over the same times."""

    value: np.ndarray
    d1: np.ndarray
    d2: np.ndarray

    @classmethod
    def of(cls, value: object, d1: object = 0.0, d2: object = 0.0) -> Jet:
        """A jet from arrays (or scalars, broadcast)."""
        v = np.asarray(value, dtype=float)
        return cls(v, np.broadcast_to(np.asarray(d1, float), v.shape),
                   np.broadcast_to(np.asarray(d2, float), v.shape))  # fmt: skip

    def stack(self) -> np.ndarray:
        """``(..., 3)``: value, first and second derivative along the last axis."""
        return np.stack([self.value, self.d1, self.d2], axis=-1)

    def _chain(self, f0: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> Jet:
        """``f(self)`` from ``f``, ``f'`` and ``f''`` evaluated at ``self.value``."""
        return Jet(f0, f1 * self.d1, f2 * self.d1 * self.d1 + f1 * self.d2)

    def __add__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.value + other.value, self.d1 + other.d1, self.d2 + other.d2)
        return Jet(self.value + other, self.d1, self.d2)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.value, -self.d1, -self.d2)

    def __sub__(self, other: Jet | float) -> Jet:
        return self + (-other)

    def __rsub__(self, other: float) -> Jet:
        return (-self) + other

    def __mul__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return Jet(
                self.value * other.value,
                self.d1 * other.value + self.value * other.d1,
                self.d2 * other.value + 2.0 * self.d1 * other.d1 + self.value * other.d2,
            )
        return Jet(self.value * other, self.d1 * other, self.d2 * other)

    __rmul__ = __mul__

    def __truediv__(self, other: Jet) -> Jet:
        # w = u / v  =>  w' = (u' - w v') / v,  w'' = (u'' - 2 w' v' - w v'') / v.
        w = self.value / other.value
        w1 = (self.d1 - w * other.d1) / other.value
        w2 = (self.d2 - 2.0 * w1 * other.d1 - w * other.d2) / other.value
        return Jet(w, w1, w2)


def sqrt(u: Jet) -> Jet:
    """``√u`` (``u`` > 0)."""
    root = np.sqrt(u.value)
    return u._chain(root, 0.5 / root, -0.25 / (root * u.value))


def sin(u: Jet) -> Jet:
    """``sin u``."""
    s, c = np.sin(u.value), np.cos(u.value)
    return u._chain(s, c, -s)


def cos(u: Jet) -> Jet:
    """``cos u``."""
    s, c = np.sin(u.value), np.cos(u.value)
    return u._chain(c, -s, -c)


def asin(u: Jet) -> Jet:
    """``asin u`` (``|u|`` < 1)."""
    rest = 1.0 - u.value * u.value
    inv = 1.0 / np.sqrt(rest)
    return u._chain(np.arcsin(u.value), inv, u.value * inv / rest)


def atan2(y: Jet, x: Jet) -> Jet:
    """``atan2(y, x)``, the angle of ``(x, y)`` (not both zero).

    ``θ' = (x y' − y x') / r²`` with ``r² = x² + y²``, and ``θ''`` its derivative,
    ``((x y'' − y x'') r² − (x y' − y x') (r²)') / r⁴``.
    """
    r2 = x.value * x.value + y.value * y.value
    n = x.value * y.d1 - y.value * x.d1
    dn = x.value * y.d2 - y.value * x.d2
    dr2 = 2.0 * (x.value * x.d1 + y.value * y.d1)
    return Jet(np.arctan2(y.value, x.value), n / r2, (dn * r2 - n * dr2) / (r2 * r2))
