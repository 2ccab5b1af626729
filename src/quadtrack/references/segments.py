"""Reference signals: piecewise segments per channel with analytic derivatives.

A :class:`Reference` holds, for each of the six channels (phi, theta, psi, z, x, y), an initial
value and time-ordered :class:`Segment` transitions. It compiles to a small numeric table,
evaluated in compiled code (:mod:`quadtrack.kernels.references`) to each channel's value, rate
and acceleration.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from quadtrack._validate import finite, non_negative
from quadtrack.errors import ConfigurationError, ParameterError

CHANNELS = ("phi", "theta", "psi", "z", "x", "y")
SHAPES = ("step", "ramp", "minimum-jerk")
N_FIELDS = 5  # start, from, to, duration, shape code


@dataclass(frozen=True)
class Segment:
    """A transition of one channel to ``target``, starting at ``start``.

    ``shape`` is ``"step"`` (jump at ``start``), ``"ramp"`` (linear over ``duration``) or
    ``"minimum-jerk"`` (``10 s^3 - 15 s^4 + 6 s^5`` over ``duration``, zero rate and
    acceleration at both ends). A ramp's corners are not smoothed: its acceleration is 0
    everywhere (the impulses at the corners are not represented).
    """

    start: float  # time the transition begins [s]
    target: float  # value reached [rad or m]
    duration: float = 0.0  # transition time [s]; 0 for a step
    shape: str = "step"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", non_negative("Segment", "start", self.start))
        object.__setattr__(self, "target", finite("Segment", "target", self.target))
        object.__setattr__(self, "duration", non_negative("Segment", "duration", self.duration))
        if self.shape not in SHAPES:
            raise ConfigurationError(
                f"unknown segment shape {self.shape!r}; allowed: {', '.join(SHAPES)}"
            )
        if self.shape != "step" and self.duration <= 0.0:
            raise ParameterError(f"Segment.duration must be > 0 for a {self.shape}, got 0.0")


@dataclass(frozen=True)
class Reference:
    """Reference for the six channels: initial values and transitions.

    Parameters
    ----------
    initial : mapping of channel name to float, optional
        Value before the first segment; missing channels start at 0.
    segments : mapping of channel name to sequence of Segment, optional
        Transitions per channel, in increasing ``start``; a segment may not start before the
        previous one has finished.
    """

    initial: Mapping[str, float] = field(default_factory=dict)
    segments: Mapping[str, Sequence[Segment]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for mapping_name, mapping in (("initial", self.initial), ("segments", self.segments)):
            for name in mapping:
                if name not in CHANNELS:
                    raise ConfigurationError(
                        f"unknown reference channel {name!r} in {mapping_name}; "
                        f"allowed: {', '.join(CHANNELS)}"
                    )
        for name, value in self.initial.items():
            finite("Reference.initial", name, value)
        for name, segs in self.segments.items():
            end = 0.0
            for k, seg in enumerate(segs):
                if not isinstance(seg, Segment):
                    raise ConfigurationError(
                        f"Reference.segments[{name!r}][{k}] must be a Segment, got "
                        f"{type(seg).__name__}"
                    )
                if seg.start < end:
                    raise ParameterError(
                        f"Reference.segments[{name!r}][{k}] starts at {seg.start} s, before the "
                        f"previous transition ends at {end} s"
                    )
                end = seg.start + seg.duration

    @classmethod
    def constant(cls, **values: float) -> Reference:
        """A reference that holds each named channel at a value (others at 0)."""
        return cls(initial=values)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Compile to ``(table, counts)`` for :func:`reference_at`.

        Returns
        -------
        table : ndarray, shape (6, n_max, 5)
            Per channel and segment: start, from-value, to-value, duration, shape code.
        counts : ndarray of int64, shape (6,)
            Segments per channel. A channel without segments holds its initial value, which is
            stored as a zero-length step at t = 0.
        """
        n_max = max([1] + [len(self.segments.get(ch, ())) for ch in CHANNELS])
        table = np.zeros((len(CHANNELS), n_max, N_FIELDS))
        counts = np.zeros(len(CHANNELS), dtype=np.int64)
        for i, ch in enumerate(CHANNELS):
            value = float(self.initial.get(ch, 0.0))
            segs = list(self.segments.get(ch, ()))
            if not segs:
                table[i, 0] = (0.0, value, value, 0.0, 0.0)
                counts[i] = 1
                continue
            for k, seg in enumerate(segs):
                table[i, k] = (seg.start, value, seg.target, seg.duration, SHAPES.index(seg.shape))
                value = seg.target
            counts[i] = len(segs)
        return table, counts

    def evaluate(self, t: object, params: object = None) -> np.ndarray:
        """Value, rate and acceleration of every channel at times ``t``.

        Parameters
        ----------
        t : array_like, shape (n,)
            Times [s].
        params : QuadrotorParams, optional
            Not read: segments do not depend on the vehicle (the argument is the one
            :meth:`quadtrack.references.Trajectory.evaluate` takes).

        Returns
        -------
        ndarray, shape (n, 6, 3)
            ``[..., channel, (value, rate, acceleration)]``, channels in :data:`CHANNELS` order.
        """
        times = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)))
        table, counts = self.table()
        result = np.empty((times.size, 18))
        from quadtrack.kernels.references import reference_rows

        reference_rows(times, table, counts, result)
        return result.reshape(times.size, 6, 3)
