"""The scenario file format: a TOML file read into a :class:`~quadtrack.scenarios.model.Scenario`,
every key checked.

:func:`parse` checks the header first (the top-level keys, the name, the run's time grid, its
plant and recording), which needs no model, and only then imports the modules that build a
scenario (:mod:`quadtrack.scenarios.build`: references, wind, vehicles, controllers): a file
refused for its header, or for a typo in a top-level key, is answered in about the time Python
takes to import NumPy.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from quadtrack import plants
from quadtrack._validate import whole_multiple
from quadtrack.codes import MAX_OUTPUT_BYTES
from quadtrack.errors import ScenarioError
from quadtrack.scenarios.builtins import BUILTIN, builtin_text
from quadtrack.scenarios.reader import _Reader

if TYPE_CHECKING:
    from quadtrack.scenarios.model import Scenario

TOP_KEYS = (
    "name",
    "title",
    "duration",
    "dt",
    "integrator",
    "record_every",
    "control_period",
    "measurement_delay",
    "plant",
    "variant",
    "seed",
    "controllers",
    "position_control",
    "feedforward",
    "vehicle",
    "initial",
    "reference",
    "path",
    "tracking",
    "disturbance",
    "wind",
    "ground",
    "noise",
    "cases",
    "gains",
    "options",
    "montecarlo",
    "tune",
)


class Header(NamedTuple):
    """A scenario file's header, checked (:func:`read_header`)."""

    name: str
    duration: float  # [s]
    dt: float  # [s]
    control_period: float | None  # [s]; None: continuous control
    delay: int  # measurement delay [control periods]
    plant: str
    record_every: int  # [steps]


def read_header(r: _Reader, data: dict[str, Any]) -> Header:
    """The header of a parsed TOML document: every top-level key known, the name, the time
    grid, the plant and the recording."""
    r.keys(data, TOP_KEYS, "")
    name = r.text(data, "name", "")
    duration, dt, control_period, delay = _time_grid(r, data)
    plant = r.text(data, "plant", "", default="euler", choices=plants.PLANTS)
    record_every = _record_every(r, data, duration, dt)
    return Header(name, duration, dt, control_period, delay, plant, record_every)


def parse(data: dict[str, Any], source: str) -> Scenario:
    """Validate a parsed TOML document and build the :class:`Scenario`."""
    r = _Reader(source)
    header = read_header(r, data)
    from quadtrack.scenarios import build

    return build.scenario(r, data, source, header)


def _time_grid(r: _Reader, data: dict[str, Any]) -> tuple[float, float, float | None, int]:
    """``duration``, ``dt`` and ``control_period`` [s], the first and last whole multiples of
    ``dt``, and ``measurement_delay`` [control periods], at most the run's control periods."""
    duration = r.number(data, "duration", "", positive=True)
    dt = r.number(data, "dt", "", default=1e-3, positive=True)
    if duration / dt > 5e7:
        raise r.fail(
            "duration", f"{duration / dt:.3g} steps of dt={dt:g} s is more than 5e7; raise dt"
        )
    control_period = (
        r.number(data, "control_period", "", positive=True) if "control_period" in data else None
    )
    for key, value in (("duration", duration), ("control_period", control_period)):
        if value is not None and whole_multiple(value, dt) is None:
            raise r.fail(key, f"must be a whole multiple of dt = {dt:g} s, got {value:g} s")
    delay = r.integer(data, "measurement_delay", "", default=0, minimum=0)
    if delay and control_period is None:
        raise r.fail(
            "measurement_delay",
            "counts control periods: it needs control_period (sampled control)",
        )
    if control_period is not None:
        samples = round(duration / dt) // round(control_period / dt) + 1
        if delay > samples:
            raise r.fail(
                "measurement_delay",
                f"must be at most {samples} (the control periods of the run), got {delay}",
            )
    return duration, dt, control_period, delay


def _record_every(r: _Reader, data: dict[str, Any], duration: float, dt: float) -> int:
    """``record_every`` [steps], such that one run records at most
    :data:`~quadtrack.codes.MAX_OUTPUT_BYTES`."""
    record_every = r.integer(data, "record_every", "", default=1, minimum=1)
    n_rec = round(duration / dt) // record_every + 1
    per_run = n_rec * (12 + 6 + 4 + 12) * 8
    if per_run > MAX_OUTPUT_BYTES:
        raise r.fail(
            "duration",
            f"one run would record {per_run / 2**30:.1f} GiB ({n_rec} samples); raise "
            f"record_every or dt (limit {MAX_OUTPUT_BYTES / 2**30:.0f} GiB)",
        )
    return record_every


def load(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name (``"I"`` … ``"IV"``) or a scenario file by path.

    A name that is no file and looks like a name, not a path (no folder, no suffix), is taken
    for a built-in name: ``quadtrack run V`` says which built-in names there are.
    """
    path = Path(name_or_path)
    looks_like_a_name = path.name == str(name_or_path) and not path.suffix
    if str(name_or_path) in BUILTIN or (looks_like_a_name and not path.is_file()):
        text, source = builtin_text(str(name_or_path)), f"builtin:{name_or_path}"
    else:
        if not path.is_file():
            raise ScenarioError(
                f"{path}: no such scenario file (built-in names: {', '.join(BUILTIN)})"
            )
        text, source = path.read_text(encoding="utf-8"), str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{source}: TOML syntax error: {error}") from None
    return dataclasses.replace(parse(data, source), text=text)
