"""What a sweep varies: ``KEY=VALUES`` axes, read as TOML values and set in a scenario's document.

An axis is one dotted scenario key (``path.period``, ``vehicle.tau_m``, ``measurement_delay``)
and the values it takes. ``KEY=V1,V2,…`` lists them; each value is read as TOML reads the right
side of ``key = …`` (``5`` an integer, ``5.0`` a float, ``true`` a boolean, ``"rk4"`` or the
bare word ``rk4`` a string, ``[0, 0, 1]`` an array: commas inside brackets and quotes do not
split). ``START:STOP:STEP`` is a range: ``START + k STEP`` for k = 0, 1, … up to and
*including* ``STOP`` where it falls on the grid (to 1e-9 of a step); integers where all three
are integers, else floats rounded to 12 significant figures (``0.1:0.3:0.1`` gives 0.1, 0.2,
0.3, not 0.30000000000000004). A list may mix values and ranges (``1,2,5:10:5``).

:func:`apply` sets a value in a parsed TOML document, creating the tables on the way, so that
the scenario's own checks (:func:`quadtrack.scenarios.parse`) judge every value as they would
judge the same key written in the file.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass
from typing import Any

from quadtrack.errors import ConfigurationError, ParameterError

RANGE_LIMIT = 1000  # values one range may give: a step too small for its span is a typo
_KEY = re.compile(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*")  # TOML bare keys, dotted
_FORM = "KEY=VALUES, a dotted scenario key and its values (V1,V2,… or START:STOP:STEP)"


@dataclass(frozen=True)
class Axis:
    """One swept key and its values, in the order given.

    Parameters
    ----------
    key : str
        A dotted scenario key (``path.period``), set in the file's document as written.
    values : tuple
        TOML values (int, float, bool, str, list, dict), none twice.
    """

    key: str
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not _KEY.fullmatch(self.key):
            raise ConfigurationError(f"--set {self.key}: expected {_FORM}")
        if not self.values:
            raise ConfigurationError(
                f"--set {self.key}: no values; give V1,V2,… or START:STOP:STEP"
            )
        seen: set[str] = set()
        for value in self.values:
            text = literal(value)
            if text in seen:
                raise ConfigurationError(f"--set {self.key}: {text} is given twice")
            seen.add(text)

    @classmethod
    def parse(cls, text: str) -> Axis:
        """The axis of one ``--set KEY=VALUES`` (module docstring)."""
        key, equals, values = text.partition("=")
        key = key.strip()
        if not equals or not _KEY.fullmatch(key):
            raise ConfigurationError(f"--set {text}: expected {_FORM}")
        items = [item for item in _split(values) if item]
        out: list[Any] = []
        for item in items:
            out += _range(key, item) if _is_range(item) else [_value(item)]
        return cls(key, tuple(out))


def literal(value: Any) -> str:
    """``value`` as TOML writes it (how the tables, names and files of a sweep print it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {literal(v)}" for k, v in value.items()) + " }"
    return str(value)  # TOML dates and times print as they read


def apply(document: dict[str, Any], key: str, value: Any) -> None:
    """Set dotted ``key`` to ``value`` in a parsed TOML ``document``, creating missing tables.

    Raises
    ------
    ConfigurationError
        Where a part of ``key`` before its last names a value that is not a table.
    """
    table = document
    parts = key.split(".")
    for k, part in enumerate(parts[:-1]):
        inner = table.setdefault(part, {})
        if not isinstance(inner, dict):
            where = ".".join(parts[: k + 1])
            raise ConfigurationError(
                f"--set {key}: {where} is not a table in the scenario (it is {_kind(inner)})"
            )
        table = inner
    table[parts[-1]] = value


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return f"a {type(value).__name__}"


def _split(text: str) -> list[str]:
    """``text`` split at the commas outside brackets, braces and quotes, each part stripped."""
    parts, depth, quote, start = [], 0, "", 0
    for k, char in enumerate(text):
        if quote:
            quote = "" if char == quote and text[k - 1] != "\\" else quote
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(text[start:k].strip())
            start = k + 1
    parts.append(text[start:].strip())
    return parts


def _is_range(item: str) -> bool:
    """Whether a value is ``START:STOP:STEP``: a colon outside quotes and brackets."""
    return ":" in item and item[0] not in "\"'[{"


def _value(item: str) -> Any:
    """A value as TOML reads it; a bare word that TOML cannot read is a string."""
    try:
        return tomllib.loads(f"v = {item}")["v"]
    except tomllib.TOMLDecodeError:
        return item


def _range(key: str, item: str) -> list[Any]:
    """The values of ``START:STOP:STEP`` (module docstring)."""
    parts = [_value(p.strip()) for p in item.split(":")]
    numeric = all(
        isinstance(p, int | float) and not isinstance(p, bool) and math.isfinite(p) for p in parts
    )
    if len(parts) != 3 or not numeric:
        raise ConfigurationError(
            f"--set {key}: the range START:STOP:STEP takes three finite numbers, got {item!r}"
        )
    start, stop, step = parts
    if step == 0 or (stop - start) * step < 0:
        raise ParameterError(f"--set {key}: the range {item!r} must step from START towards STOP")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > RANGE_LIMIT:
        raise ParameterError(
            f"--set {key}: the range {item!r} has {count} values, more than {RANGE_LIMIT}; "
            "take a larger step"
        )
    if all(isinstance(p, int) for p in parts):
        return [start + k * step for k in range(count)]
    return [float(f"{start + k * step:.12g}") for k in range(count)]
