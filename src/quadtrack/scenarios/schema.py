"""The scenario file format: a TOML file read into a :class:`~quadtrack.scenarios.model.Scenario`,
every key checked.

:func:`parse` reads the top-level keys (the run's time grid, its recording, the controllers)
and hands each table to its parser (:mod:`quadtrack.scenarios.tables`, and
:mod:`quadtrack.scenarios.controller_tables` for the controllers'); the checks that span
tables (a path's thrust for the vehicle, the plant's variant and motors, the Monte Carlo
spread's reach) come last, on the scenario built.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from quadtrack import controllers, dynamics, plants
from quadtrack._validate import whole_multiple
from quadtrack.codes import MAX_OUTPUT_BYTES
from quadtrack.engine.tableau import SCHEMES
from quadtrack.errors import QuadtrackError, ScenarioError
from quadtrack.ground import Ground
from quadtrack.randomize import DEFAULT_SPREAD
from quadtrack.references import Reference, Trajectory
from quadtrack.scenarios import controller_tables, tables
from quadtrack.scenarios.builtins import BUILTIN, builtin_text
from quadtrack.scenarios.model import Scenario, check_spread, own_name
from quadtrack.scenarios.reader import _Reader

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


def parse(data: dict[str, Any], source: str) -> Scenario:
    """Validate a parsed TOML document and build the :class:`Scenario`."""
    r = _Reader(source)
    r.keys(data, TOP_KEYS, "")
    names = r.text(data, "name", "")
    duration, dt, control_period, delay = _time_grid(r, data)
    plant = r.text(data, "plant", "", default="euler", choices=plants.PLANTS)
    record_every = _record_every(r, data, duration, dt)
    chosen, custom = _controllers(r, data, source)
    known = {**controllers.REGISTRY, **custom}
    position = r.flag(data, "position_control", "", default=True)
    feedforward = r.flag(data, "feedforward", "", default=True)
    reference = _path_or_reference(r, data)
    x0 = tables.parse_initial(r, r.table(data, "initial", ""))
    gains = controller_tables.parse_gains(r, r.table(data, "gains", ""), known)
    options = controller_tables.parse_options(r, r.table(data, "options", ""), known)
    cases = tables.parse_cases(r, data, dt)
    spread, mc_runs, mc_chunk = tables.parse_montecarlo(r, r.table(data, "montecarlo", ""))
    tracking = tables.parse_tracking(r, r.table(data, "tracking", ""), duration)
    if "tracking" in data and "path" not in data:
        raise r.fail(
            "tracking",
            "sets the tracking metrics of a [path], and this scenario has none (its "
            "[[reference]] steps have the step metrics): remove [tracking], or fly a [path]",
        )
    params, vehicle_origin = tables.parse_vehicle(r, r.table(data, "vehicle", ""))
    wind = tables.parse_wind(r, r.table(data, "wind", ""), duration)
    ground = _ground(r, r.table(data, "ground", ""))
    scenario = Scenario(
        name=names,
        title=r.text(data, "title", "", default=names),
        params=params,
        vehicle_origin=vehicle_origin,
        wind=wind,
        ground=ground,
        initial_state=x0,
        reference=reference,
        duration=duration,
        dt=dt,
        integrator=r.text(data, "integrator", "", default="rk4", choices=tuple(SCHEMES)),
        record_every=record_every,
        control_period=control_period,
        variant=r.text(data, "variant", "", default="coupled", choices=dynamics.VARIANTS),
        plant=plant,
        measurement_delay=delay,
        seed=r.integer(data, "seed", "", default=0, minimum=0),
        controllers=chosen,
        gains=gains,
        options=options,
        position_control=position,
        feedforward=feedforward,
        tracking=tracking,
        cases=cases,
        spread=spread,
        mc_runs=mc_runs,
        mc_chunk=mc_chunk,
        bounds=controller_tables.parse_bounds(r, r.table(data, "tune", ""), known),
        custom=custom,
        source=source,
    )
    _check_across_tables(r, scenario)
    return scenario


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


def _ground(r: _Reader, table: dict[str, Any]) -> Ground | None:
    """``[ground]``: the ground plane (:mod:`quadtrack.ground`), on unless ``enabled = false``;
    no table: the ground at ``z = 0`` with the default safe speed."""
    r.keys(table, ("enabled", "height", "safe_speed"), "ground.")
    enabled = r.flag(table, "enabled", "ground.", default=True)
    height = r.number(table, "height", "ground.", default=Ground.height)
    safe_speed = r.number(table, "safe_speed", "ground.", default=Ground.safe_speed, minimum=0.0)
    return Ground(height, safe_speed) if enabled else None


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


def _controllers(
    r: _Reader, data: dict[str, Any], source: str
) -> tuple[tuple[str, ...], dict[str, controllers.Entry]]:
    """``controllers``: the names of the controllers flown, each a built-in one or a reference
    to the user's own (a file path relative to the scenario file's folder), and the entries of
    those the file names by reference."""
    chosen = data.get("controllers", ["smc-bs"])
    if not isinstance(chosen, list) or not chosen or not all(isinstance(c, str) for c in chosen):
        raise r.fail(
            "controllers",
            f"expected a non-empty array of controller names, got {type(chosen).__name__} "
            f"{chosen!r}",
        )
    base = None if source.startswith("builtin:") else Path(source).parent
    custom: dict[str, controllers.Entry] = {}
    names = []
    for text in dict.fromkeys(chosen):
        try:
            entry = controllers.resolve(text, custom, base)
            if entry.reference is not None:
                custom[own_name(entry, text, custom)] = entry
        except QuadtrackError as error:
            raise r.fail("controllers", str(error)) from None
        names.append(entry.name)
    return tuple(names), custom


def _path_or_reference(r: _Reader, data: dict[str, Any]) -> Reference | Trajectory:
    """What is flown: a ``[path]``, or ``[[reference]]`` steps (by default, none)."""
    if "path" in data and "reference" in data:
        raise r.fail("path", "a scenario has either [path] or [[reference]] entries, not both")
    if "path" in data:
        return tables.parse_path(r, r.table(data, "path", ""))
    return tables.parse_reference(r, r.tables(data, "reference", ""))


def _check_across_tables(r: _Reader, scenario: Scenario) -> None:
    """The checks that span tables, each refusal under the key that would fix it: a path's
    thrust for the vehicle, the plant's variant and motor lag, and the reach of the file's
    own Monte Carlo spreads."""
    if isinstance(scenario.reference, Trajectory):
        try:
            scenario.reference.check_thrust(scenario.params)
        except QuadtrackError as error:
            raise r.fail("path", str(error)) from None
    try:
        plants.check_plant(scenario.plant, scenario.variant)
    except QuadtrackError as error:
        raise r.fail("variant", str(error)) from None
    try:
        plants.check_motors(scenario.plant, [scenario.params], scenario.dt, scenario.integrator)
    except QuadtrackError as error:
        raise r.fail("vehicle.tau_m", str(error)) from None
    if scenario.spread is not DEFAULT_SPREAD:
        # The file's own spreads, at their extremes; the default spread (no [montecarlo]
        # spreads given) is checked when a campaign starts (quadtrack.montecarlo).
        try:
            check_spread(scenario)
        except QuadtrackError as error:
            key, _, rest = str(error).partition(": ")
            raise r.fail(key, rest) from None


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
