"""The built-in scenario files (the paper's four), read without parsing them."""

from __future__ import annotations

import tomllib
from importlib import resources

from quadtrack.errors import ScenarioError

BUILTIN = ("I", "II", "III", "IV")


def builtin_text(name: str) -> str:
    """The text of a built-in scenario file."""
    if name not in BUILTIN:
        raise ScenarioError(f"unknown built-in scenario {name!r}; allowed: {', '.join(BUILTIN)}")
    return (
        resources.files("quadtrack")
        .joinpath("scenarios")
        .joinpath("builtin", f"{name}.toml")
        .read_text("utf-8")
    )


def builtin_title(name: str) -> str:
    """The ``title`` of a built-in scenario (what ``quadtrack list`` prints)."""
    return str(tomllib.loads(builtin_text(name)).get("title", ""))
