"""Named vehicles and the rule that reads a vehicle from a table of fields.

The presets themselves are :meth:`quadtrack.params.QuadrotorParams.preset`'s; ``docs/vehicles.md``
gives every number with its source, unit and conversion. This module adds what a scenario's
``[vehicle]`` table needs on top of them: a vehicle is all of itself. A table either names a
``preset`` (its other keys replace that preset's fields) or gives every field; a table that
gives some fields and no preset is refused, because the fields it leaves out would silently be
another vehicle's (a Crazyflie's mass and inertia with the paper's rotor inertia, say).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

from quadtrack.errors import ConfigurationError
from quadtrack.params import QuadrotorParams

# Every field of a vehicle, and those a table without a preset must give: the fields with a
# default (rotor limits None: unlimited, tau_m 0: instant rotors, k_d and k_z 0: no rotor
# drag) may be left out: what they leave out is no other vehicle's value but none at all.
FIELDS = tuple(f.name for f in dataclasses.fields(QuadrotorParams))
REQUIRED = tuple(
    f.name
    for f in dataclasses.fields(QuadrotorParams)
    if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
)


@dataclass(frozen=True)
class Provenance:
    """Where each field of a vehicle read from a table came from.

    ``preset`` is the preset the table named (None: the table gave every field);
    ``from_preset`` the fields taken from it, ``from_table`` those the table set.
    """

    preset: str | None
    from_preset: tuple[str, ...]
    from_table: tuple[str, ...]

    def describe(self) -> str:
        """One line for ``run`` and ``show``: ``vehicle: preset 'hummingbird' (m, Ix … from
        the preset; tau_m from the file)`` or ``vehicle: every field from the file``."""
        if self.preset is None:
            return "vehicle: every field from the file"
        text = f"vehicle: preset {self.preset!r}"
        if not self.from_table:
            return f"{text} (every field from the preset)"
        return f"{text} ({', '.join(self.from_table)} from the file; the rest from the preset)"


# Where a scenario without a [vehicle] table takes its vehicle from.
PAPER = Provenance("paper", FIELDS, ())


def preset_names() -> tuple[str, ...]:
    """The presets a table may name."""
    return QuadrotorParams.preset_names()


def vehicle_from_table(table: Mapping[str, object]) -> tuple[QuadrotorParams, Provenance]:
    """The vehicle a ``[vehicle]`` table describes, and where each of its fields came from.

    Parameters
    ----------
    table : mapping
        ``preset`` (a name of :func:`preset_names`) and any fields of
        :class:`~quadtrack.params.QuadrotorParams` (SI units, as its field comments say), or
        no preset and at least every field of :data:`REQUIRED`.

    Returns
    -------
    QuadrotorParams
        The vehicle, validated (every check of ``QuadrotorParams``).
    Provenance
        Which fields came from the preset and which from the table.

    Raises
    ------
    ConfigurationError
        An unknown key, an unknown preset, or fields given without a preset while others are
        missing (one line naming the missing fields).
    ParameterError
        A value the vehicle refuses (``QuadrotorParams.FIELD must …``).
    """
    unknown = sorted(set(table) - {"preset", *FIELDS})
    if unknown:
        raise ConfigurationError(
            f"unknown vehicle field {unknown[0]!r}; allowed: preset, {', '.join(FIELDS)}"
        )
    given = tuple(name for name in FIELDS if name in table)
    overrides = {name: table[name] for name in given}
    if "preset" not in table:
        missing = [name for name in REQUIRED if name not in table]
        if missing:
            raise ConfigurationError(
                f"vehicle: a table without a preset gives every field; missing "
                f"{', '.join(missing)} (or name a preset: {', '.join(preset_names())})"
            )
        vehicle = QuadrotorParams(**overrides)  # type: ignore[arg-type]
        return vehicle, Provenance(None, (), given)
    name = table["preset"]
    if not isinstance(name, str) or name not in preset_names():
        raise ConfigurationError(
            f"unknown vehicle preset {name!r}; allowed: {', '.join(preset_names())}"
        )
    vehicle = QuadrotorParams.preset(name, **overrides)
    kept = tuple(field for field in FIELDS if field not in table)
    return vehicle, Provenance(name, kept, given)
