"""The built-in scenario files (the paper's four, four tracking paths) and the commented
template, read without parsing them (no NumPy, no controllers: ``quadtrack list`` and ``show``
answer at once)."""

from __future__ import annotations

import tomllib
from importlib import resources

from quadtrack.errors import ScenarioError

BUILTIN = ("I", "II", "III", "IV", "helix", "figure8", "figure8-fast", "waypoints")
PAPER = ("I", "II", "III", "IV")  # the paper's regulation experiments


def _packaged(*parts: str) -> str:
    """The text of a file shipped in ``quadtrack/scenarios``."""
    return resources.files("quadtrack").joinpath("scenarios", *parts).read_text("utf-8")


def builtin_text(name: str) -> str:
    """The text of a built-in scenario file.

    Parameters
    ----------
    name : str
        A name of :data:`BUILTIN`.

    Returns
    -------
    str
        The file's text, comments included.

    Raises
    ------
    ScenarioError
        If ``name`` is not a built-in name.
    """
    if name not in BUILTIN:
        raise ScenarioError(f"unknown built-in scenario {name!r}; allowed: {', '.join(BUILTIN)}")
    return _packaged("builtin", f"{name}.toml")


def builtin_title(name: str) -> str:
    """The ``title`` of a built-in scenario (what ``quadtrack list`` prints).

    Parameters
    ----------
    name : str
        A name of :data:`BUILTIN`.

    Returns
    -------
    str
        The file's ``title``, or ``""`` if it has none.
    """
    return str(tomllib.loads(builtin_text(name)).get("title", ""))


def template_text() -> str:
    """The commented template scenario file (what ``quadtrack show --template`` prints).

    Every key a scenario file accepts is listed with its default commented in (``# key =
    value``), and the keys without a default as commented examples (``#: key = value``); as it
    is, the file holds only the two required keys. ``docs/scenario-format.md`` describes the
    same keys.

    Returns
    -------
    str
        The text of ``scenarios/template.toml``.
    """
    return _packaged("template.toml")
