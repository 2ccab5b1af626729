"""Scenario files: TOML descriptions of a simulation experiment, validated on load.

A scenario names the vehicle, the model variant, the initial state, the reference segments,
disturbances and noise, the controllers (with gain overrides), the duration, step and control
mode. The paper's four scenarios ship as built-in files (``quadtrack list``; ``quadtrack show I``
prints one as a template). Every key is checked: an unknown key, a wrong type or an
out-of-range value raises :class:`ScenarioError` with a one-line message naming the file, the
key and what is allowed. Nothing in a file is evaluated.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# name -> module of this package that defines it; loaded on first use, so that the built-in
# files can be listed and printed without importing NumPy and the controllers.
_EXPORTS = {
    "BUILTIN": "quadtrack.scenarios.builtins",
    "builtin_text": "quadtrack.scenarios.builtins",
    "builtin_title": "quadtrack.scenarios.builtins",
    "Case": "quadtrack.scenarios.model",
    "Scenario": "quadtrack.scenarios.model",
    "ScenarioError": "quadtrack.errors",
    "on_plant": "quadtrack.scenarios.model",
    "run_label": "quadtrack.scenarios.model",
    "load": "quadtrack.scenarios.schema",
    "match_builtin": "quadtrack.scenarios.matching",
    "parse": "quadtrack.scenarios.schema",
}

if TYPE_CHECKING:
    from quadtrack.errors import ScenarioError
    from quadtrack.scenarios.builtins import BUILTIN, builtin_text, builtin_title
    from quadtrack.scenarios.matching import match_builtin
    from quadtrack.scenarios.model import Case, Scenario, on_plant, run_label
    from quadtrack.scenarios.schema import load, parse


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'quadtrack.scenarios' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


__all__ = [
    "BUILTIN",
    "Case",
    "Scenario",
    "ScenarioError",
    "builtin_text",
    "builtin_title",
    "load",
    "match_builtin",
    "on_plant",
    "parse",
    "run_label",
]
