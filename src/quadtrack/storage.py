"""Saving and loading simulation results: one ``.npz`` holding named runs and their metadata.

Each run ``name`` stores its arrays as ``name/t``, ``name/state``, … and its metadata, status
and envelope as JSON. Files are written atomically; :func:`load` gives back the same
:class:`~quadtrack.engine.result.SimResult` objects.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from quadtrack.engine.result import SimResult
from quadtrack.errors import QuadtrackError
from quadtrack.io import atomic_path

ARRAYS = (
    "t",
    "state",
    "inputs",
    "rotor_speeds",
    "memory",
    "reference",
    "status",
    "t_end",
    "final_state",
    "events",
    "event_time",
    "event_state",
)
FORMAT = "quadtrack-results-2"


class StorageError(QuadtrackError, ValueError):
    """A results file is missing, unreadable or not one quadtrack wrote."""


def save(path: str | Path, results: Mapping[str, SimResult]) -> Path:
    """Write ``results`` (name → SimResult) to ``path`` (``.npz``) atomically."""
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_suffix(target.suffix + ".npz")
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, object] = {"format": FORMAT, "runs": {}}
    for name, result in results.items():
        if "/" in name:
            raise StorageError(f"run name {name!r} must not contain '/'")
        for key in ARRAYS:
            arrays[f"{name}/{key}"] = np.asarray(getattr(result, key))
        meta["runs"][name] = {  # type: ignore[index]
            "envelope": result.envelope,
            "runaway": result.runaway,
            "metadata": result.metadata,
        }
    # Metadata may hold infinities (an unlimited rotor speed); Python's JSON round-trips them.
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with atomic_path(target) as tmp, tmp.open("wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return target


def load(path: str | Path) -> dict[str, SimResult]:
    """Read a file written by :func:`save` (or ``quadtrack run --save``)."""
    source = Path(path)
    if not source.is_file():
        raise StorageError(f"{source}: no such results file")
    try:
        with np.load(source, allow_pickle=False) as data:
            meta = json.loads(bytes(data["__meta__"]).decode())
            if meta.get("format") != FORMAT:
                raise StorageError(
                    f"{source}: not a quadtrack results file (format {meta.get('format')!r})"
                )
            out = {}
            for name, info in meta["runs"].items():
                arrays = {key: data[f"{name}/{key}"] for key in ARRAYS}
                out[name] = SimResult(
                    envelope=float(info["envelope"]),
                    runaway=float(info["runaway"]),
                    metadata=info["metadata"],
                    **arrays,
                )
    except (OSError, KeyError, ValueError) as error:
        if isinstance(error, StorageError):
            raise
        raise StorageError(f"{source}: not a readable quadtrack results file ({error})") from None
    return out
