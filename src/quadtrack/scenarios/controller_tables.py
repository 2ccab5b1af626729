"""The tables of a scenario file that set its controllers: ``[gains.NAME]``,
``[options.NAME]`` and ``[tune.NAME]``, each checked against the controller's entry
(:class:`quadtrack.controllers.Entry`: its gains dataclass and its options)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from quadtrack._validate import INT64_MAX
from quadtrack.controllers import Entry
from quadtrack.errors import QuadtrackError
from quadtrack.scenarios.reader import _Reader


def parse_gains(
    r: _Reader, table: dict[str, Any], known: Mapping[str, Entry]
) -> dict[str, dict[str, Any]]:
    """``[gains.NAME]``: the gains the file gives each controller (the others keep their
    defaults), checked by the controller's gains dataclass."""
    if not table:  # listing the controllers with gains imports every one
        return {}
    r.keys(table, _with_gains(known), "gains.")
    gains: dict[str, dict[str, Any]] = {}
    for name in table:
        values = r.table(table, name, "gains.", what="a table of gain = value")
        gains_cls = known[name].gains
        assert gains_cls is not None  # _with_gains
        r.keys(values, tuple(gains_cls.__dataclass_fields__), f"gains.{name}.")
        try:
            gains_cls(**values)
        except QuadtrackError as error:
            raise r.rekeyed(f"gains.{name}", gains_cls, error) from None
        gains[name] = dict(values)
    return gains


def _with_gains(known: Mapping[str, Entry]) -> tuple[str, ...]:
    """The controllers of ``known`` that have a gains dataclass."""
    return tuple(name for name, entry in known.items() if entry.gains is not None)


def parse_options(
    r: _Reader, table: dict[str, Any], known: Mapping[str, Entry]
) -> dict[str, dict[str, Any]]:
    """``[options]``: per controller, its own settings (not its gains)."""
    r.keys(table, tuple(known), "options.")
    return {name: _controller_options(r, known[name], values) for name, values in table.items()}


def _controller_options(r: _Reader, entry: Entry, table: object) -> dict[str, Any]:
    """``[options.NAME]``: one controller's own settings, checked by type and value."""
    where = f"options.{entry.name}"
    if not isinstance(table, dict):
        raise r.fail(
            where, f"expected a table of option = value, got {type(table).__name__} {table!r}"
        )
    defaults = entry.options
    if not defaults and table:
        raise r.fail(f"{where}.{next(iter(table))}", f"unknown key; {entry.name} takes no options")
    r.keys(table, tuple(defaults), f"{where}.")
    chosen: dict[str, Any] = {}
    for key, default in ((k, defaults[k]) for k in table):
        if isinstance(default, bool):
            chosen[key] = r.flag(table, key, f"{where}.", default=default)
        elif isinstance(default, int):
            chosen[key] = r.integer(table, key, f"{where}.", default, -INT64_MAX)
        elif isinstance(default, float):
            chosen[key] = r.number(table, key, f"{where}.")
        else:
            chosen[key] = r.text(table, key, f"{where}.")
    try:
        entry.make(None if entry.gains is None else {}, **chosen)
    except QuadtrackError as error:
        field, _, rest = str(error).partition(" must ")
        owner = field.rpartition(".")[2] if rest else ""
        if owner in chosen:
            raise r.fail(f"{where}.{owner}", f"must {rest}") from None
        raise r.fail(where, str(error)) from None
    return chosen


def parse_bounds(
    r: _Reader, table: dict[str, Any], known: Mapping[str, Entry]
) -> dict[str, dict[str, tuple[float, float]]]:
    """``[tune.NAME]``: each controller's search range ``[low, high]`` per gain."""
    if not table:
        return {}
    r.keys(table, _with_gains(known), "tune.")
    out: dict[str, dict[str, tuple[float, float]]] = {}
    for name, gains in table.items():
        if not isinstance(gains, dict):
            raise r.fail(
                f"tune.{name}",
                f"expected a table of gain = [low, high], got {type(gains).__name__} {gains!r}",
            )
        gains_cls = known[name].gains
        assert gains_cls is not None  # _with_gains
        fields = gains_cls.__dataclass_fields__
        r.keys(gains, tuple(fields), f"tune.{name}.")
        out[name] = {}
        for gain, pair in gains.items():
            key = f"tune.{name}.{gain}"
            if not (isinstance(pair, list) and len(pair) == 2):
                raise r.fail(key, f"expected [low, high], got {pair!r}")
            low = r.number({"low": pair[0]}, "low", f"{key}.", positive=True)
            high = r.number({"high": pair[1]}, "high", f"{key}.", positive=True)
            if not low < high:
                raise r.fail(key, f"low must be < high, got [{low:g}, {high:g}]")
            out[name][gain] = (low, high)
    return out
