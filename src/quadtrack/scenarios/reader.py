"""Typed access to the tables of a scenario file: each value checked for its type and bounds,
and refused with a one-line message that names the file and the key path."""

from __future__ import annotations

import difflib
from typing import Any

import numpy as np

from quadtrack._validate import INT64_MAX
from quadtrack.errors import ScenarioError


class _Reader:
    """Typed access to a TOML table, with messages that name the file and the key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {key}: {message}")

    def keys(self, table: dict[str, Any], allowed: set[str] | tuple[str, ...], where: str) -> None:
        for key in table:
            if key not in allowed:
                close = difflib.get_close_matches(key, list(allowed), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.fail(
                    f"{where}{key}", f"unknown key{hint}; allowed: {', '.join(sorted(allowed))}"
                )

    def number(
        self,
        table: dict[str, Any],
        key: str,
        where: str,
        *,
        default: float | None = None,
        positive: bool = False,
        minimum: float | None = None,
    ) -> float:
        if key not in table:
            if default is None:
                raise self.fail(f"{where}{key}", "missing (a number is required)")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(
                f"{where}{key}", f"expected a number, got {type(value).__name__} {value!r}"
            )
        number = float(value)
        if not np.isfinite(number):
            raise self.fail(f"{where}{key}", f"expected a finite number, got {number!r}")
        if positive and number <= 0:
            raise self.fail(f"{where}{key}", f"must be > 0, got {number!r}")
        if minimum is not None and number < minimum:
            raise self.fail(f"{where}{key}", f"must be >= {minimum:g}, got {number!r}")
        return number

    def integer(
        self,
        table: dict[str, Any],
        key: str,
        where: str,
        default: int,
        minimum: int,
        maximum: tuple[int, str] = (INT64_MAX, "the largest 64-bit integer"),
    ) -> int:
        """An integer in ``[minimum, maximum[0]]``; ``maximum[1]`` says where the bound comes
        from. TOML integers may be any size; the engine and the draws count in 64 bits."""
        value = table.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(
                f"{where}{key}", f"expected an integer, got {type(value).__name__} {value!r}"
            )
        if value < minimum:
            raise self.fail(f"{where}{key}", f"must be >= {minimum}, got {value}")
        most, why = maximum
        if value > most:
            raise self.fail(f"{where}{key}", f"must be <= {most} ({why}), got {value}")
        return value

    def text(
        self,
        table: dict[str, Any],
        key: str,
        where: str,
        *,
        default: str | None = None,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        if key not in table:
            if default is None:
                raise self.fail(f"{where}{key}", "missing (a string is required)")
            return default
        value = table[key]
        if not isinstance(value, str):
            raise self.fail(
                f"{where}{key}", f"expected a string, got {type(value).__name__} {value!r}"
            )
        if choices is not None and value not in choices:
            raise self.fail(f"{where}{key}", f"got {value!r}; allowed: {', '.join(choices)}")
        return value

    def flag(self, table: dict[str, Any], key: str, where: str, *, default: bool) -> bool:
        value = table.get(key, default)
        if not isinstance(value, bool):
            raise self.fail(
                f"{where}{key}", f"expected true or false, got {type(value).__name__} {value!r}"
            )
        return value

    def table(
        self, table: dict[str, Any], key: str, where: str, *, what: str = "a table"
    ) -> dict[str, Any]:
        value = table.get(key, {})
        if not isinstance(value, dict):
            raise self.fail(
                f"{where}{key}", f"expected {what}, got {type(value).__name__} {value!r}"
            )
        return value

    def tables(self, table: dict[str, Any], key: str, where: str) -> list[dict[str, Any]]:
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(
                f"{where}{key}",
                f"expected an array of tables, got {type(value).__name__} {value!r}",
            )
        return value

    def numbers(
        self, table: dict[str, Any], key: str, where: str, *, length: int | None = None
    ) -> list[float]:
        value = table.get(key)
        ok = isinstance(value, list) and all(
            isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in value
        )
        if not ok or (length is not None and len(value) != length):  # type: ignore[arg-type]
            size = f"{length} " if length is not None else ""
            raise self.fail(
                f"{where}{key}",
                f"expected an array of {size}finite numbers, got {type(value).__name__} {value!r}",
            )
        return [float(v) for v in value]  # type: ignore[union-attr]

    def rekeyed(self, where: str, owner: type[Any], error: Exception) -> ScenarioError:
        """A dataclass's own check, ``Owner.field must …``, as ``where.field: must …``.

        The dataclasses (vehicle, gains, controllers) validate their fields and name them as
        ``Owner.field``; in a scenario file the same field is the key ``where.field``.
        """
        text = str(error)
        head, _, rest = text.partition(" ")
        prefix, _, name = head.partition(".")
        if prefix == owner.__name__ and name.split("[")[0] in owner.__dataclass_fields__:
            return self.fail(f"{where}.{name}", rest)
        return self.fail(where, text)
