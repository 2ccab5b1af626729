"""Saving and loading simulation results: one ``.npz`` holding named runs and their metadata.

Each run ``name`` stores its arrays as ``name/t``, ``name/state``, … and its metadata, status
and envelope as JSON. Files are written atomically; :func:`load` gives back the same
:class:`~quadtrack.engine.result.SimResult` objects, and :func:`export_csv` writes each run's
time series as a CSV file with SI units in its header.
"""

from __future__ import annotations

import io
import json
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from quadtrack.dynamics import STATE_NAMES, unmix
from quadtrack.engine.result import SimResult
from quadtrack.errors import QuadtrackError
from quadtrack.io import atomic_path, write_text
from quadtrack.references import CHANNELS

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
OPTIONAL = ("plant_state", "wind")  # arrays a result may lack (None): stored only when present
FORMAT = "quadtrack-results-2"
STATE_UNITS = ("rad", "rad/s", "rad", "rad/s", "rad", "rad/s", "m", "m/s", "m", "m/s", "m", "m/s")
# What the model integrated (SimResult.inputs), and the same from the recorded rotor speeds.
INPUT_COLUMNS = (
    "U1_model [N]", "U2_model [N]", "U3_model [N]", "U4_model [N m]", "u_x [-]", "u_y [-]",
)  # fmt: skip
WIND_COLUMNS = ("wind_x [m/s]", "wind_y [m/s]", "wind_z [m/s]")  # earth frame, where windy
ROTOR_INPUT_COLUMNS = ("U1_rotors [N]", "U2_rotors [N]", "U3_rotors [N]", "U4_rotors [N m]")
CHANNEL_UNITS = {"phi": "rad", "theta": "rad", "psi": "rad", "z": "m", "x": "m", "y": "m"}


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
        for key in OPTIONAL:
            if getattr(result, key) is not None:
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
    if not zipfile.is_zipfile(source):
        raise StorageError(
            f"{source}: not a quadtrack results file (not an .npz archive; "
            "'quadtrack run --save FILE' writes one)"
        )
    try:
        with np.load(source, allow_pickle=False) as data:
            if "__meta__" not in data.files:
                raise StorageError(
                    f"{source}: not a quadtrack results file (an .npz archive without "
                    "quadtrack's metadata)"
                )
            meta = json.loads(bytes(data["__meta__"]).decode())
            if meta.get("format") != FORMAT:
                raise StorageError(
                    f"{source}: not a quadtrack results file (format {meta.get('format')!r})"
                )
            out = {}
            for name, info in meta["runs"].items():
                arrays = {key: data[f"{name}/{key}"] for key in ARRAYS}
                for key in OPTIONAL:
                    if f"{name}/{key}" in data.files:
                        arrays[key] = data[f"{name}/{key}"]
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


def _columns(result: SimResult) -> tuple[list[str], np.ndarray]:
    """Header and ``(n_samples, n_columns)`` table of one single-run result; the inputs from
    the rotor speeds only where the run records its vehicle (:meth:`SimResult.vehicle`)."""
    n_inputs = result.inputs.shape[-1]
    vehicle = result.vehicle()
    header = [
        "t [s]",
        *(f"{n} [{u}]" for n, u in zip(STATE_NAMES, STATE_UNITS, strict=True)),
        *INPUT_COLUMNS[:n_inputs],
        *(ROTOR_INPUT_COLUMNS if vehicle is not None else ()),
        *(f"Omega{k} [rad/s]" for k in range(1, 5)),
        *(f"{c}_ref [{CHANNEL_UNITS[c]}]" for c in CHANNELS),
        *(WIND_COLUMNS if result.wind is not None else ()),
    ]
    columns = [result.t, result.state, result.inputs]
    if vehicle is not None:
        columns.append(unmix(result.rotor_speeds, vehicle))
    columns += [result.rotor_speeds, result.reference[:, :, 0]]
    if result.wind is not None:
        columns.append(result.wind)
    return header, np.column_stack(columns)


def _file_stem(name: str, taken: set[str]) -> str:
    """A file name for run ``name`` (``"smc-bs | nominal"`` -> ``"smc-bs_nominal"``), unique."""
    stem = re.sub(r"[^\w.+-]+", "_", name).strip("_.") or "run"
    unique, n = stem, 1
    while unique in taken:
        n += 1
        unique = f"{stem}_{n}"
    taken.add(unique)
    return unique


def export_csv(results: Mapping[str, SimResult], directory: str | Path) -> list[Path]:
    """Write every run's time series to ``directory`` as one CSV file per run, atomically.

    Parameters
    ----------
    results : mapping of str to SimResult
        Runs by name, as :func:`load` returns them; each run of a batch gets its own file
        (``NAME.runK.csv``).
    directory : path
        Output folder (created if missing).

    Returns
    -------
    list of Path
        The files written. Each has a header row of column names with SI units (``t [s]``,
        ``phi [rad]``, ``dz [m/s]``, ``U1_model [N]``, ``U4_rotors [N m]``, ``Omega1 [rad/s]``,
        ``z_ref [m]`` …) and one row per recorded sample, values in full precision.
        ``U*_model`` are the inputs the model integrated: the law's command as given on a
        vehicle without rotor limits (the paper's model realises any command, a negative
        thrust included), the command clipped to the rotors' range on one with limits.
        ``U*_rotors`` are what the recorded rotor speeds give through the mixer
        (:func:`quadtrack.dynamics.unmix`): where a vehicle without limits was asked for a
        negative squared rotor speed, its rotors are recorded at 0 and the two differ.
    """
    folder = Path(directory)
    written: list[Path] = []
    taken: set[str] = set()
    for name, result in results.items():
        runs: list[int | None] = list(range(result.n_runs)) if result.is_batch else [None]
        for k in runs:
            single = result if k is None else result.run(k)
            stem = _file_stem(name if k is None else f"{name}.run{k}", taken)
            header, table = _columns(single)
            buffer = io.StringIO()
            np.savetxt(
                buffer, table, fmt="%.17g", delimiter=",", header=",".join(header), comments=""
            )
            written.append(write_text(folder / f"{stem}.csv", buffer.getvalue()))
    return written
