"""A scenario from its file, past the header (:mod:`quadtrack.scenarios.schema`): each table
handed to its parser (:mod:`quadtrack.scenarios.tables`, and
:mod:`quadtrack.scenarios.controller_tables` for the controllers'), then the checks that span
tables (a path's thrust for the vehicle, the plant's variant and motors, the Monte Carlo
spread's reach), on the scenario built.
"""

from __future__ import annotations

from collections import ChainMap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadtrack import controllers, dynamics, plants
from quadtrack.engine.tableau import SCHEMES
from quadtrack.errors import QuadtrackError
from quadtrack.ground import Ground
from quadtrack.randomize import DEFAULT_SPREAD
from quadtrack.references import Reference, Trajectory
from quadtrack.scenarios import controller_tables, tables
from quadtrack.scenarios.model import Scenario, check_spread, own_name
from quadtrack.scenarios.reader import _Reader

if TYPE_CHECKING:
    from quadtrack.scenarios.schema import Header


def scenario(r: _Reader, data: dict[str, Any], source: str, header: Header) -> Scenario:
    """The :class:`Scenario` of a parsed TOML document whose ``header`` ``r`` has read."""
    names, duration, dt = header.name, header.duration, header.dt
    control_period, delay, plant = header.control_period, header.delay, header.plant
    record_every = header.record_every
    chosen, custom = _controllers(r, data, source)
    known = ChainMap(custom, controllers.REGISTRY)  # a built-in law imported when named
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


def _ground(r: _Reader, table: dict[str, Any]) -> Ground | None:
    """``[ground]``: the ground plane (:mod:`quadtrack.ground`), on unless ``enabled = false``;
    no table: the ground at ``z = 0`` with the default safe speed."""
    r.keys(table, ("enabled", "height", "safe_speed"), "ground.")
    enabled = r.flag(table, "enabled", "ground.", default=True)
    height = r.number(table, "height", "ground.", default=Ground.height)
    safe_speed = r.number(table, "safe_speed", "ground.", default=Ground.safe_speed, minimum=0.0)
    return Ground(height, safe_speed) if enabled else None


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
