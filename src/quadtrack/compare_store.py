"""The folder of a comparison: where each file is, how it is written and read back.

A cell or a tuning outcome is kept as one JSON file together with what it was computed from;
:func:`read_kept` reads it back (None if absent or unreadable: then it is computed again), and
:func:`code_fingerprint` is the part of that identity that says which code computed it.
JSON has no infinity, so values are written by :func:`json_ready` and read by :func:`number`.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

import quadtrack


def file_name(text: str) -> str:
    """A file name for ``text`` (letters, digits, ``-``, ``_``, ``+`` and ``.`` kept)."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", text)


def cell_path(directory: Path, kind: str, scenario: str, case: str, controller: str) -> Path:
    """Where one cell's file is."""
    name = f"{file_name(case)}.{file_name(controller)}.json"
    return directory / "cells" / kind / file_name(scenario) / name


def code_fingerprint() -> str:
    """A hash of quadtrack's Python sources: a cell computed by other code is computed again
    (the version alone does not change while a checkout is edited)."""
    digest = hashlib.sha256()
    package = Path(quadtrack.__file__).parent
    for file in sorted(package.rglob("*.py")):
        digest.update(file.relative_to(package).as_posix().encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def data_digest(data: Any) -> str:
    """A short hash of JSON-ready ``data`` (a folder name that changes with the data)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def read_kept(path: Path) -> dict[str, Any] | None:
    """A JSON file written by :mod:`quadtrack.compare`, or None if absent or unreadable (then
    redone)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def json_ready(value: Any) -> Any:
    """``value`` with infinities as the string ``"inf"`` (JSON has none; read back by
    :func:`number`)."""
    if isinstance(value, float) and np.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def number(value: Any) -> float | None:
    """A metric value of a cell file as a float (``"inf"`` -> inf), None where it has none."""
    if value is None:
        return None
    return float(value)
