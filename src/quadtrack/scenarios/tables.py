"""The tables of a scenario file, one parser each: ``[vehicle]``, ``[initial]``,
``[[reference]]`` or ``[path]``, ``[tracking]``, ``[disturbance]``, ``[noise]``, ``[[cases]]``,
``[gains]``, ``[options]``, ``[montecarlo]`` and ``[tune]``.

Each takes the file's :class:`~quadtrack.scenarios.reader._Reader` and its table (the cases
take the whole file: a case falls back on the file's ``[disturbance]`` and ``[noise]``), checks
every key (an unknown key is refused by name) and builds what the table describes. The checks
that span tables are :func:`quadtrack.scenarios.schema.parse`'s.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadtrack import dynamics
from quadtrack._validate import whole_multiple
from quadtrack.disturbances import Disturbance, MeasurementNoise, Sinusoid
from quadtrack.errors import ConfigurationError, ParameterError, QuadtrackError, ScenarioError
from quadtrack.params import QuadrotorParams
from quadtrack.randomize import (
    DEFAULT_SPREAD,
    DISTRIBUTIONS,
    MAX_RUNS,
    PERTURBABLE,
    FieldSpread,
    Spread,
)
from quadtrack.references import (
    CHANNELS,
    SHAPES,
    YAW_MODES,
    Helix,
    Lemniscate,
    Reference,
    Segment,
    Takeoff,
    Trajectory,
    Waypoints,
    Yaw,
)
from quadtrack.scenarios.model import Case, Tracking
from quadtrack.scenarios.reader import _Reader
from quadtrack.vehicles import PAPER, preset_names, vehicle_from_table
from quadtrack.wind import INTENSITIES, Dryden, Gust, Wind

PARAM_FIELDS = tuple(QuadrotorParams.__dataclass_fields__)


def parse_vehicle(r: _Reader, table: dict[str, Any]) -> tuple[QuadrotorParams, str]:
    """``[vehicle]``: a preset and the fields it overrides, or every field
    (:func:`quadtrack.vehicles.vehicle_from_table`); with the line saying where each field
    came from. No table: the paper's vehicle."""
    if not table:
        return QuadrotorParams.preset("paper"), PAPER.describe()
    r.keys(table, ("preset", *PARAM_FIELDS), "vehicle.")
    values: dict[str, object] = {}
    if "preset" in table:
        values["preset"] = r.text(table, "preset", "vehicle.", choices=preset_names())
    values.update({k: r.number(table, k, "vehicle.") for k in table if k != "preset"})
    try:
        params, provenance = vehicle_from_table(values)
    except ParameterError as error:
        raise r.rekeyed("vehicle", QuadrotorParams, error) from None
    except ConfigurationError as error:  # the fields a table without a preset misses
        raise r.fail("vehicle", str(error).removeprefix("vehicle: ")) from None
    return params, provenance.describe()


def parse_initial(r: _Reader, table: dict[str, Any]) -> np.ndarray:
    """``[initial]``: the initial state, ``(12,)`` in eq. (5) order, zero where not given."""
    r.keys(table, dynamics.STATE_NAMES, "initial.")
    x0 = np.zeros(dynamics.N_STATES)
    for key in table:
        x0[dynamics.STATE_NAMES.index(key)] = r.number(table, key, "initial.")
    return x0


def parse_reference(r: _Reader, entries: list[dict[str, Any]]) -> Reference:
    """``[[reference]]``: per channel, its initial value and its segments."""
    initial: dict[str, float] = {}
    segments: dict[str, list[Segment]] = {}
    for n, entry in enumerate(entries):
        where = f"reference[{n}]."
        r.keys(entry, ("channel", "initial", "segments"), where)
        channel = r.text(entry, "channel", where, choices=CHANNELS)
        if channel in segments or channel in initial:
            raise r.fail(f"{where}channel", f"{channel!r} is given twice")
        if "initial" in entry:
            initial[channel] = r.number(entry, "initial", where)
        segs = []
        for k, seg in enumerate(r.tables(entry, "segments", where)):
            sw = f"{where}segments[{k}]."
            r.keys(seg, ("start", "target", "duration", "shape"), sw)
            shape = r.text(seg, "shape", sw, default="step", choices=SHAPES)
            try:
                segs.append(
                    Segment(
                        r.number(seg, "start", sw, minimum=0.0),
                        r.number(seg, "target", sw),
                        r.number(seg, "duration", sw, default=0.0, minimum=0.0),
                        shape,
                    )
                )
            except QuadtrackError as error:
                raise r.rekeyed(sw.rstrip("."), Segment, error) from None
        segments[channel] = segs
    try:
        return Reference(initial=initial, segments=segments)
    except QuadtrackError as error:
        raise r.fail("reference", str(error)) from None


PATH_KEYS = {
    "helix": ("radius", "angular_rate", "climb_rate", "center", "phase"),
    "circle": ("radius", "angular_rate", "center", "phase"),
    "lemniscate": ("length", "width", "period", "center", "tilt"),
    "waypoints": ("points", "times", "max_speed", "stop"),
}


def parse_path(r: _Reader, table: dict[str, Any]) -> Trajectory:
    """``[path]``: a path, its yaw profile and an optional take-off."""
    kind = r.text(table, "type", "path.", choices=tuple(PATH_KEYS))
    r.keys(table, ("type", "yaw", "takeoff", *PATH_KEYS[kind]), "path.")
    shape: Helix | Lemniscate | Waypoints
    try:
        center = tuple(r.numbers(table, "center", "path.", length=3)) if "center" in table else None
        if kind in ("helix", "circle"):
            shape = Helix(
                r.number(table, "radius", "path.", minimum=0.0),
                r.number(table, "angular_rate", "path."),
                r.number(table, "climb_rate", "path.", default=0.0) if kind == "helix" else 0.0,
                center or (0.0, 0.0, 0.0),  # type: ignore[arg-type]
                r.number(table, "phase", "path.", default=0.0),
            )
        elif kind == "lemniscate":
            shape = Lemniscate(
                r.number(table, "length", "path.", minimum=0.0),
                r.number(table, "width", "path.", minimum=0.0),
                r.number(table, "period", "path.", positive=True),
                center or (0.0, 0.0, 0.0),  # type: ignore[arg-type]
                r.number(table, "tilt", "path.", default=0.0),
            )
        else:
            if not isinstance(table.get("points"), list):
                raise r.fail("path.points", "missing (an array of [x, y, z] points is required)")
            points = [
                r.numbers({f"points[{k}]": p}, f"points[{k}]", "path.", length=3)
                for k, p in enumerate(table["points"])
            ]
            if ("times" in table) == ("max_speed" in table):
                raise r.fail("path", "give exactly one of times and max_speed for waypoints")
            shape = Waypoints(
                points,
                times=r.numbers(table, "times", "path.") if "times" in table else None,
                max_speed=(
                    r.number(table, "max_speed", "path.", positive=True)
                    if "max_speed" in table
                    else None
                ),
                stop=r.flag(table, "stop", "path.", default=False),
            )
    except QuadtrackError as error:
        if isinstance(error, ScenarioError):
            raise
        raise r.fail("path", str(error)) from None
    yaw_table = r.table(table, "yaw", "path.")
    r.keys(yaw_table, ("mode", "value", "rate", "min_speed"), "path.yaw.")
    yaw = Yaw(
        r.text(yaw_table, "mode", "path.yaw.", default="constant", choices=YAW_MODES),
        r.number(yaw_table, "value", "path.yaw.", default=0.0),
        r.number(yaw_table, "rate", "path.yaw.", default=0.0),
        r.number(yaw_table, "min_speed", "path.yaw.", default=0.1, positive=True),
    )
    takeoff = None
    if "takeoff" in table:
        lead = r.table(table, "takeoff", "path.")
        r.keys(lead, ("duration", "start"), "path.takeoff.")
        start = r.numbers(lead, "start", "path.takeoff.", length=3) if "start" in lead else None
        try:
            takeoff = Takeoff(
                r.number(lead, "duration", "path.takeoff.", positive=True),
                None if start is None else (start[0], start[1], start[2]),
            )
        except QuadtrackError as error:
            raise r.rekeyed("path.takeoff", Takeoff, error) from None
    return Trajectory(shape, yaw, takeoff)


def parse_tracking(r: _Reader, table: dict[str, Any], duration: float) -> Tracking:
    """``[tracking]``: how the tracking metrics are computed."""
    r.keys(table, ("transient", "tolerance"), "tracking.")
    # 3 s, or half of a shorter run: a short run still has samples to measure.
    default = min(3.0, duration / 2)
    transient = r.number(table, "transient", "tracking.", default=default, minimum=0.0)
    if transient >= duration:
        raise r.fail(
            "tracking.transient",
            f"must be shorter than the duration ({duration:g} s), got {transient:g} s",
        )
    tolerance = r.number(table, "tolerance", "tracking.", default=0.1, positive=True)
    return Tracking(transient, tolerance)


def parse_disturbance(r: _Reader, table: dict[str, Any], where: str) -> Disturbance | None:
    """``[disturbance]`` (or a case's, at key path ``where``): biases and sinusoids per
    channel; ``None`` for an empty table."""
    if not table:
        return None
    r.keys(table, ("bias", "sinusoids"), where)
    bias_table = r.table(table, "bias", where)
    r.keys(bias_table, CHANNELS, f"{where}bias.")
    bias = {k: r.number(bias_table, k, f"{where}bias.") for k in bias_table}
    terms = []
    for k, term in enumerate(r.tables(table, "sinusoids", where)):
        sw = f"{where}sinusoids[{k}]."
        r.keys(term, ("channel", "amplitude", "omega", "phase"), sw)
        terms.append(
            Sinusoid(
                r.text(term, "channel", sw, choices=CHANNELS),
                r.number(term, "amplitude", sw),
                r.number(term, "omega", sw),
                r.number(term, "phase", sw, default=0.0),
            )
        )
    return Disturbance(bias=bias, sinusoids=tuple(terms))


def parse_wind(r: _Reader, table: dict[str, Any], duration: float) -> Wind | None:
    """``[wind]``: steady wind, gusts ``[[wind.gust]]`` and Dryden turbulence
    ``[wind.dryden]`` (:mod:`quadtrack.wind`); ``None`` for an empty table."""
    if not table:
        return None
    r.keys(table, ("steady", "gust", "dryden"), "wind.")
    steady = tuple(r.numbers(table, "steady", "wind.", length=3)) if "steady" in table else (
        0.0, 0.0, 0.0
    )  # fmt: skip
    speed = float(np.linalg.norm(steady))
    gusts = []
    for k, entry in enumerate(r.tables(table, "gust", "wind.")):
        where = f"wind.gust[{k}]."
        r.keys(entry, ("start", "rise", "length", "peak"), where)
        start = r.number(entry, "start", where, minimum=0.0)
        if start >= duration:
            raise r.fail(
                f"{where}start", f"must be before the run's end ({duration:g} s), got {start:g} s"
            )
        if ("rise" in entry) == ("length" in entry):
            raise r.fail(where.rstrip("."), "give its rise time (rise [s]) or length [m], one")
        if "length" in entry and speed == 0.0:
            raise r.fail(
                f"{where}length", "a length needs a mean wind (wind.steady) to pass it: give rise"
            )
        rise = (
            r.number(entry, "rise", where, positive=True) if "rise" in entry
            else r.number(entry, "length", where, positive=True) / speed
        )  # fmt: skip
        px, py, pz = r.numbers(entry, "peak", where, length=3)
        gusts.append(Gust(start, rise, (px, py, pz)))
    dryden = _parse_dryden(r, r.table(table, "dryden", "wind."), steady)
    return Wind(steady=steady, gusts=tuple(gusts), dryden=dryden)  # type: ignore[arg-type]


def _parse_dryden(r: _Reader, table: dict[str, Any], steady: tuple[float, ...]) -> Dryden | None:
    """``[wind.dryden]``: MIL-F-8785C's low-altitude turbulence at ``height`` for the wind
    speed ``w20`` at 6 m (or an ``intensity``), ``sigma`` and ``scale`` overriding it."""
    if not table:
        return None
    where = "wind.dryden."
    r.keys(
        table, ("intensity", "w20", "height", "sigma", "scale", "airspeed", "sample_period"), where
    )
    if "intensity" in table and "w20" in table:
        raise r.fail("wind.dryden", "give intensity or w20 (the wind speed at 6 m), not both")
    if "intensity" in table:
        w20 = INTENSITIES[r.text(table, "intensity", where, choices=tuple(INTENSITIES))]
    else:
        w20 = r.number(table, "w20", where, default=float(np.linalg.norm(steady)), minimum=0.0)
    height = r.number(table, "height", where, default=10.0, positive=True)
    airspeed = r.number(table, "airspeed", where, default=0.0, minimum=0.0)
    period = r.number(table, "sample_period", where, default=0.05, positive=True)
    try:
        base = Dryden.low_altitude(height, w20, airspeed=airspeed, sample_period=period)
    except ParameterError as error:  # the height beyond the low-altitude forms
        raise r.fail("wind.dryden.height", str(error).removeprefix("Dryden.height ")) from None
    sigma = _per_axis(r, table, "sigma", base.sigma, minimum=0.0)
    scale = _per_axis(r, table, "scale", base.scale, minimum=None)
    dryden = Dryden(sigma, scale, airspeed=airspeed, sample_period=period)
    try:
        dryden.speed(steady)  # turbulence needs a speed to carry it
    except ParameterError as error:
        raise r.fail("wind.dryden", str(error).removeprefix("wind.dryden: ")) from None
    return dryden


def _per_axis(
    r: _Reader, table: dict[str, Any], key: str, default: tuple[float, ...], minimum: float | None
) -> tuple[float, float, float]:
    """``key`` as one number for all three axes or three numbers (u, v, w); each >= ``minimum``
    (> 0 when None)."""
    where = "wind.dryden."
    if key not in table:
        return default  # type: ignore[return-value]
    if isinstance(table[key], list):
        values = r.numbers(table, key, where, length=3)
    else:
        values = [r.number(table, key, where)] * 3
    for value in values:
        if minimum is None and value <= 0.0:
            raise r.fail(f"{where}{key}", f"must be > 0, got {value!r}")
        if minimum is not None and value < minimum:
            raise r.fail(f"{where}{key}", f"must be >= {minimum:g}, got {value!r}")
    return values[0], values[1], values[2]


def parse_noise(
    r: _Reader, table: dict[str, Any], where: str, dt: float
) -> MeasurementNoise | None:
    """``[noise]`` (or a case's, at key path ``where``): variances per state, sampled every
    ``sample_period`` (a whole multiple of ``dt`` [s]); ``None`` for an empty table."""
    if not table:
        return None
    r.keys(table, ("sample_period", "variance"), where)
    variance_table = r.table(table, "variance", where)
    r.keys(variance_table, dynamics.STATE_NAMES, f"{where}variance.")
    variance = {
        k: r.number(variance_table, k, f"{where}variance.", minimum=0.0) for k in variance_table
    }
    period = r.number(table, "sample_period", where, positive=True)
    if whole_multiple(period, dt) is None:
        raise r.fail(
            f"{where}sample_period", f"must be a whole multiple of dt = {dt:g} s, got {period:g} s"
        )
    return MeasurementNoise(variance, period)


def parse_cases(r: _Reader, data: dict[str, Any], dt: float) -> tuple[Case, ...]:
    """``[[cases]]``: the cases a file flies, each with its own ``disturbance`` and ``noise``
    or, where it gives none, the file's ``[disturbance]`` and ``[noise]``; one case of those
    when the file lists none. ``data`` is the whole file, ``dt`` its step [s]."""
    base_disturbance = parse_disturbance(r, r.table(data, "disturbance", ""), "disturbance.")
    base_noise = parse_noise(r, r.table(data, "noise", ""), "noise.", dt)
    cases = []
    for k, case in enumerate(r.tables(data, "cases", "")):
        where = f"cases[{k}]."
        r.keys(case, ("name", "disturbance", "noise"), where)
        cases.append(
            Case(
                r.text(case, "name", where),
                parse_disturbance(r, r.table(case, "disturbance", where), f"{where}disturbance.")
                or base_disturbance,
                parse_noise(r, r.table(case, "noise", where), f"{where}noise.", dt) or base_noise,
            )
        )
    return tuple(cases) or (Case(disturbance=base_disturbance, noise=base_noise),)


def _spread_value(r: _Reader, table: dict[str, Any], key: str, where: str) -> FieldSpread:
    value = table[key]
    if isinstance(value, dict):
        r.keys(value, DISTRIBUTIONS, f"{where}{key}.")
        if len(value) != 1:
            raise r.fail(f"{where}{key}", "give one of uniform = SIZE or normal = SD")
        kind = next(iter(value))
        return FieldSpread(r.number(value, kind, f"{where}{key}.", minimum=0.0), kind)
    return FieldSpread(r.number(table, key, where, minimum=0.0))


def parse_montecarlo(r: _Reader, table: dict[str, Any]) -> tuple[Spread, int, int]:
    """``[montecarlo]``: the spread of a campaign's draws, its runs and its chunk size."""
    where = "montecarlo."
    r.keys(table, ("runs", "chunk", "vehicle", "initial", "disturbance", "delay"), where)
    runs = r.integer(
        table, "runs", where, default=1000, minimum=1, maximum=(MAX_RUNS, "the largest campaign")
    )
    chunk = r.integer(table, "chunk", where, default=500, minimum=1)
    if not table.keys() - {"runs", "chunk"}:
        return DEFAULT_SPREAD, runs, chunk
    vehicle_table = r.table(table, "vehicle", where)
    r.keys(vehicle_table, PERTURBABLE, f"{where}vehicle.")
    initial_table = r.table(table, "initial", where)
    r.keys(initial_table, dynamics.STATE_NAMES, f"{where}initial.")
    dist_table = r.table(table, "disturbance", where)
    r.keys(dist_table, ("amplitude_pct", "phase"), f"{where}disturbance.")
    zero = FieldSpread(0.0)
    vehicle = {k: _spread_value(r, vehicle_table, k, f"{where}vehicle.") for k in vehicle_table}
    amplitude = (
        _spread_value(r, dist_table, "amplitude_pct", f"{where}disturbance.")
        if "amplitude_pct" in dist_table
        else zero
    )
    # Spread checks how far a spread may reach; one spread at a time names the key refused.
    parts: dict[str, dict[str, Any]] = {
        f"{where}vehicle.{k}": {"vehicle": {k: v}} for k, v in vehicle.items()
    }
    parts[f"{where}disturbance.amplitude_pct"] = {"amplitude_pct": amplitude}
    for key, part in parts.items():
        try:
            Spread(**part)
        except QuadtrackError as error:
            raise r.fail(key, str(error)) from None
    spread = Spread(
        vehicle=vehicle,
        initial={k: _spread_value(r, initial_table, k, f"{where}initial.") for k in initial_table},
        amplitude_pct=amplitude,
        phase=_spread_value(r, dist_table, "phase", f"{where}disturbance.")
        if "phase" in dist_table
        else zero,
        delay=r.integer(table, "delay", where, default=0, minimum=0),
    )
    return spread, runs, chunk
