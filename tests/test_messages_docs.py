"""Every message listed in docs/errors.md is the message quadtrack prints.

The doc's tables list messages as templates: capitals stand for what the message fills in
(``KEY``, ``X``, ``N``, ``TYPE VALUE`` …) and ``…`` for the rest of a list or explanation.
Each template here has a trigger (a scenario file, a command line or a Python call); the test
checks that the doc lists exactly the templates that have a trigger and that each trigger's
message matches its template in full.
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numba import njit

import quadtrack as qt
from quadtrack import _extras, cli, controllers, flatness, interop, sweep, vehicles
from quadtrack.controllers import PD, ZERO_MEMORY
from quadtrack.controllers.mpc import LinearMPC, MPCOptions
from quadtrack.controllers.vectorized import NumpyPD
from quadtrack.disturbances import Disturbance, Sinusoid
from quadtrack.engine.stepper import RateLoop
from quadtrack.errors import QuadtrackError
from quadtrack.references import Lemniscate, Waypoints, Yaw
from quadtrack.wind import Dryden, Gust, Wind
from test_bad_inputs import BASE, RIGID, mutate

DOC = Path(__file__).resolve().parents[1] / "docs" / "errors.md"
PLACEHOLDERS = ("FILE", "KEY", "X", "N", "TYPE", "VALUE", "DIR", "NAME", "GAIN", "FIELD",
                "MODULE", "URL", "CMD", "ADDRESS")  # fmt: skip
SECTIONS = ("Scenario files", "Command-line arguments", "Python API")
FORMS = "path/to/file.py:ATTRIBUTE or package.module:ATTRIBUTE"  # a controller reference's

# Scenario files: a mutation of test_bad_inputs.BASE (see its ``mutate``).
REFERENCE = BASE[BASE.index("[[reference]]") :].rstrip("\n")  # its reference entry, to replace
_WAYPOINTS = '[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [1, 0, 0], '  # + the last point
_CIRCLE = '[path]\ntype = "circle"\nradius = 1.0\nangular_rate = 1.0'
FILE_TRIGGERS = {
    "TOML syntax error: … (at line N, column N)": "+duration = = 3",
    "KEY: unknown key (did you mean 'X'?); allowed: …": "@durration = 1",
    "KEY: unknown key; allowed: …": "@colour = 1",
    "options.NAME.X: unknown key; NAME takes no options": "+[options.pd]\nhorizon = 3",
    "KEY: missing (a number is required)": "~target = 1.0, ~",
    "KEY: missing (a string is required)": "+[[cases]]\nnoise = {}",
    "KEY: expected a number, got TYPE VALUE": '@duration = "1"',
    "KEY: expected an integer, got TYPE VALUE": "@record_every = 1.5",
    "KEY: expected a string, got TYPE VALUE": "@name = 3",
    "KEY: expected true or false, got TYPE VALUE": '@position_control = "yes"',
    "KEY: expected a table, got TYPE VALUE": "@gains = 3",
    "KEY: expected an array of tables, got TYPE VALUE": "@cases = 3",
    "KEY: expected a finite number, got VALUE": "@dt = nan",
    "KEY: must be > 0, got VALUE": "@duration = -1.0",
    "vehicle: a table without a preset gives every field; missing … (or name a preset: …)":
        '~preset = "paper"~m = 0.5',
    "KEY: must be >= N, got VALUE": "+[noise]\nsample_period = 0.001\nvariance = { phi = -1.0 }",
    "KEY: must be a whole multiple of dt = … s, got … s": "@duration = 1.0005",
    "duration: N steps of dt=… s is more than 5e7; raise dt": "@duration = 1e7",
    "duration: one run would record N GiB (N samples); raise record_every or dt (limit N GiB)":
        "~duration = 0.2\ndt = 0.001\nrecord_every = 10~duration = 40000.0\ndt = 0.001",
    "controllers: expected a non-empty array of controller names, got TYPE VALUE":
        "@controllers = []",
    "controllers: unknown controller 'X'; allowed: smc-bs, lqr, backstepping, pid, pd, sta-smc, "
    f"ntsmc, geometric, mpc, mpc-path, nmpc, or your own as {FORMS}": '@controllers = ["pd2"]',
    f"controllers: controller 'X': not a built-in name, and not a reference of the form {FORMS}":
        '@controllers = ["laws.py:"]',
    "controllers: controller 'X': no file …": '@controllers = ["missing.py:law"]',
    "controllers: controller 'X': no module 'X' (a file needs its .py)":
        '@controllers = ["no_such_module_here:law"]',
    "controllers: controller 'X': MODULE has no attribute 'X'; it defines: …":
        '@controllers = ["quadtrack.wind:nothing"]',
    "controllers: controller 'X': X (TYPE) is not a control law, a controller class or a "
    "function returning a controller (docs/controllers.md)":
        '@controllers = ["quadtrack.codes:BLOCK"]',
    "controllers: controller 'X': X is not a controller; it needs bind(params, variant) (a "
    "compiled law's) or sample_rate, start(params, n_runs) and __call__(t, x, ref) (a Python "
    "controller): docs/controllers.md": '@controllers = ["quadtrack.wind:Wind"]',
    "controllers: controller 'X': calling it without arguments raised …":
        '@controllers = ["quadtrack.params:QuadrotorParams"]',
    "controllers: controller 'X' is named 'X', as a built-in one is; give it a name of its own":
        '@controllers = ["quadtrack.controllers:PD"]',
    "KEY: got 'X'; allowed: …": '@integrator = "rk5"',
    "reference[N].channel: 'X' is given twice": '+[[reference]]\nchannel = "z"\ninitial = 1.0',
    "reference: Reference.segments['X'][N] starts at … s, before the previous transition ends "
    "at … s": '~segments = [{ start = 0.0, target = 1.0, duration = 0.1, shape = "ramp" }]'
              "~segments = [{ start = 1.0, target = 1.0 }, { start = 0.5, target = 2.0 }]",
    "KEY: must be > 0 for a X, got 0.0": "~duration = 0.1~duration = 0.0",
    "vehicle.omega_min: must be < omega_max, got … >= …":
        "[vehicle]omega_min = 500.0\nomega_max = 100.0",
    "gains.NAME: expected a table of gain = value, got TYPE VALUE": "+[gains]\npd = 3",
    "gains.NAME.GAIN: must …": "+[gains.pd]\nkp_att = -1.0",
    "options.NAME: expected a table of option = value, got TYPE VALUE": "+[options]\nsmc-bs = 3",
    "options.NAME.KEY: must be one of …, got 'X'": '+[options.smc-bs]\nlaw = "exact"',
    "montecarlo.vehicle.FIELD: the spread of FIELD reaches N %, which can make it <= 0; keep "
    "it below 100 % (below 33.3 % for a normal spread)": "+[montecarlo.vehicle]\nm = 100",
    "montecarlo.vehicle.FIELD: give one of uniform = SIZE or normal = SD":
        "+[montecarlo.vehicle]\nIx = { normal = 4, uniform = 2 }",
    "montecarlo.disturbance.amplitude_pct: the amplitude spread reaches N %; keep it below "
    "100 %": "+[montecarlo.disturbance]\namplitude_pct = 150",
    "tune.NAME: expected a table of gain = [low, high], got TYPE VALUE": "+[tune]\npd = 3",
    "tune.NAME.GAIN: expected [low, high], got VALUE": "+[tune.pd]\nkp_att = 5.0",
    "tune.NAME.GAIN: low must be < high, got [N, N]": "+[tune.pd]\nkp_att = [5.0, 1.0]",
    "path: a scenario has either [path] or [[reference]] entries, not both":
        '+[path]\ntype = "circle"\nradius = 1.0\nangular_rate = 1.0',
    "path: give exactly one of times and max_speed for waypoints":
        f'~{REFERENCE}~[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [1, 0, 0]]',
    "path: Waypoints.points[N] repeats points[N]":
        f'~{REFERENCE}~[path]\ntype = "waypoints"\npoints = [[0, 0, 0], [0, 0, 0]]\n'
        "max_speed = 1.0",
    # Paths that cannot be solved accurately or flown.
    "path: Waypoints.times: the shortest leg (times[N] to times[N], X s) is less than 1/100 of "
    "the longest (X s); space the times more evenly":
        f"~{REFERENCE}~{_WAYPOINTS}[2, 0, 0]]\ntimes = [0.0, 1e-6, 1.0]",
    "path: Waypoints.points: the shortest leg (points[N] to points[N], X m) is less than 1/100 "
    "of the longest (X m); with max_speed the leg times follow the lengths: drop a waypoint or "
    "give times": f"~{REFERENCE}~{_WAYPOINTS}[1.001, 0, 0]]\nmax_speed = 1.0",
    "path: Waypoints.times: leg times[N] to times[N] lasts X s; each leg lasts 0.001 s to 1e+06 "
    "s": f"~{REFERENCE}~{_WAYPOINTS}[2, 0, 0]]\ntimes = [0.0, 2e6, 4e6]",
    "path: Waypoints.max_speed = X m/s: leg points[N] to points[N] lasts X s; each leg lasts "
    "0.001 s to 1e+06 s": f"~{REFERENCE}~{_WAYPOINTS}[2, 0, 0]]\nmax_speed = 1e300",
    "path.takeoff.duration: must be in [0.001, 1e+06] s, got VALUE":
        f"~{REFERENCE}~{_CIRCLE}\ntakeoff = {{ duration = 1e-80 }}",
    "path: the take-off needs downward thrust at t = X s (vertical acceleration plus drag X "
    "m/s^2 <= -g = X m/s^2); lengthen it":
        f"~{REFERENCE}~{_CIRCLE}\ntakeoff = {{ duration = 0.5, start = [1.0, 0.0, 5.0] }}",
    "path: the path needs downward thrust at t = X s (vertical acceleration plus drag X m/s^2 "
    "<= -g = X m/s^2); slow it down":
        f'~{REFERENCE}~[path]\ntype = "lemniscate"\nlength = 1.0\nwidth = 4.0\nperiod = 2.0\n'
        "tilt = 1.5707963",
    "KEY: expected an array of N finite numbers, got TYPE VALUE":
        f'~{REFERENCE}~[path]\ntype = "circle"\nradius = 1.0\nangular_rate = 1.0\ncenter = [0, 0]',
    "tracking.transient: must be shorter than the duration (… s), got … s":
        "+[tracking]\ntransient = 5.0",
}  # fmt: skip
# Values beyond the machine's integers or the vehicle's rotors, and spreads at their extremes.
FILE_TRIGGERS.update({
    "KEY: must be <= N (…), got VALUE": f"@record_every = {10**30}",
    "vehicle.FIELD: must be … the hover rotor speed sqrt(m g / (4 b)) = N rad/s, got N rad/s: …":
        "[vehicle]omega_max = 100.0",
    "vehicle.tau_m: tau_m = N s is too short for dt = N s: X is stable on the motor lag only for "
    "dt < N tau_m; lower dt, or set tau_m = 0 for instant rotors":
        RIGID + 'integrator = "euler"\n\n[vehicle]\npreset = "paper"\ntau_m = 5e-4',
    "vehicle.Jr: must be <= N min(Ix, Iy) = N kg m^2 (a rotor is a small part of the body), got N "
    "kg m^2, N times the body's": "[vehicle]Jr = 0.01",
    "vehicle.FIELD: must leave a drag time constant X/(FIELD l) longer than the attitude time "
    "scale sqrt(min(Ix, Iy) / (l m g)) = N s, got FIELD = N …: X/(FIELD l) = N s":
        "[vehicle]K1 = 1.0",
    "vehicle.FIELD: must leave a drag time constant m/(4 FIELD Omega_hover) longer than the "
    "attitude time scale sqrt(min(Ix, Iy) / (l m g)) = N s at the hover rotor speed Omega_hover "
    "= N rad/s, got FIELD = N N s^2/m: m/(4 FIELD Omega_hover) = N s": "[vehicle]k_d = 0.01",
    "montecarlo.vehicle.tau_m: the spread reaches tau_m = N s (-N % of N s), too short for dt = "
    "N s: X is stable on the motor lag only for dt < N tau_m; narrow the spread or lower dt":
        RIGID + "[montecarlo.vehicle]\ntau_m = 60\n\n[vehicle]\npreset = 'paper'\ntau_m = 4e-4",
    "montecarlo.vehicle: the draw at the spreads' extremes (…) cannot hover: FIELD must be … the "
    "hover rotor speed sqrt(m g / (4 b)) = N rad/s, got N rad/s: …":
        '~preset = "paper"~preset = "paper"\nomega_max = 150.0\n\n[montecarlo.vehicle]\nm = 30',
    "montecarlo.delay: counts control periods: it needs control_period (sampled control)":
        "+[montecarlo]\ndelay = 1",
    "montecarlo.delay: must keep measurement_delay + delay at most N (the control periods of the "
    "run), got N + N": "~seed = 1~seed = 1\ncontrol_period = 0.01\n[montecarlo]\ndelay = 50",
    "montecarlo.initial.theta: the spread reaches a pitch of N rad in magnitude, at or beyond "
    "pi/2, where the rigid-body plant's ZYX Euler angles are singular; keep abs(theta) + spread "
    "< pi/2": RIGID + "[montecarlo.initial]\ntheta = 1.6\n",
    "tracking: sets the tracking metrics of a [path], and this scenario has none (its "
    "[[reference]] steps have the step metrics): remove [tracking], or fly a [path]":
        "+[tracking]\ntolerance = 0.2",
    "wind.gust[N].start: must be before the run's end (N s), got N s":
        "+[[wind.gust]]\nstart = 5.0\nrise = 0.1\npeak = [1.0, 0.0, 0.0]",
    "wind.gust[N]: give its rise time (rise [s]) or length [m], one":
        "+[[wind.gust]]\nstart = 0.0\npeak = [1.0, 0.0, 0.0]",
    "wind.gust[N].length: a length needs a mean wind (wind.steady) to pass it: give rise":
        "+[[wind.gust]]\nstart = 0.0\nlength = 3.0\npeak = [1.0, 0.0, 0.0]",
    "wind.dryden: give intensity or w20 (the wind speed at 6 m), not both":
        '+[wind.dryden]\nintensity = "light"\nw20 = 3.0',
    "wind.dryden: turbulence needs a mean wind or an airspeed: its time scales are L / V; give "
    "wind.steady or wind.dryden.airspeed (> 0)": '+[wind.dryden]\nintensity = "light"',
    "wind.dryden.height: must be <= 304.8 m (1000 ft, the low-altitude forms' limit), got VALUE":
        "+[wind]\nsteady = [2.0, 0.0, 0.0]\n[wind.dryden]\nheight = 400.0",
})  # fmt: skip

# Command lines, run in a folder holding notes.toml (text), runs.npz (results), broken.npz
# (damaged results) and camp/ (another campaign's folder).
ARG_TRIGGERS = {
    "quadtrack: error: argument COMMAND: invalid choice: … (see quadtrack --help)": ["fly"],
    "quadtrack: error: unrecognized arguments: X (see quadtrack --help)": ["run", "I", "--jsn"],
    "quadtrack CMD: error: argument -n: invalid int value: 'X' (see quadtrack CMD --help)":
        ["montecarlo", "I", "-n", "many"],
    "quadtrack CMD: error: argument --objective: invalid choice: 'X' (choose from …) (see "
    "quadtrack CMD --help)": ["tune", "I", "--controller", "pd", "--objective", "fast"],
    "quadtrack CMD: error: the following arguments are required: … (see quadtrack CMD --help)":
        ["export", "runs.npz"],
    "FILE: no such scenario file (built-in names: I, II, III, IV, helix, figure8, figure8-fast, "
    "waypoints)": ["run", "missing.toml"],
    "unknown built-in scenario 'X'; allowed: I, II, III, IV, helix, figure8, figure8-fast, "
    "waypoints": ["run", "V"],
    "objective 'tracking' needs a scenario with a [path]; 'X' has step references (allowed: …)":
        ["tune", "I", "--controller", "pd", "--objective", "tracking"],
    "scenario 'X' flies a path: tune it on the tracking objective (--objective tracking), not "
    "'X'": ["tune", "helix", "--controller", "pd", "--objective", "settling"],
    "NAME must be an integer >= N, got VALUE": ["montecarlo", "I", "-n", "0"],
    "runs must be <= 1e+08, got N": ["montecarlo", "I", "-n", "1000000000"],
    "unknown controller 'X'; allowed: smc-bs, lqr, backstepping, pid, pd, sta-smc, ntsmc,"
    f" geometric, mpc, mpc-path, nmpc, or your own as {FORMS}":
        ["montecarlo", "I", "--controllers", "pd2"],
    "--controllers: give at least one controller name":
        ["compare", "--scenarios", "I", "--controllers", ","],
    "--scenarios: give at least one scenario": ["compare", "--scenarios", ","],
    "--scenarios: two scenarios are named 'X'; give each file its own name":
        ["compare", "--scenarios", "I,I", "--out", "cmp"],
    "seed: the samplers take an integer in [0, 4294967295], got VALUE":
        ["tune", "I", "--controller", "pd", "--seed", str(10**30)],
    "--trials-per-dimension: the tuning budget applies to --tuned only; add --tuned":
        ["compare", "--trials-per-dimension", "5"],
    "a chunk of N runs would record N GiB; use a smaller --chunk (limit 4 GiB)":
        ["montecarlo", "I", "-n", "100000", "--chunk", "100000"],
    "DIR holds a different campaign (… differ); choose another --out, or delete the folder to "
    "start over": ["montecarlo", "I", "-n", "16", "--out", "camp", "--json"],
    "--storage URL: cannot open the study (…)":
        ["tune", "I", "--controller", "pd", "--storage", "nosuch://x"],
    "--scheduler ADDRESS: cannot connect (…)":
        ["montecarlo", "I", "-n", "16", "--scheduler", "tcp://127.0.0.1:9", "--json"],
    "MODULE is needed for this command: pip install 'quadtrack[NAME]'":
        ["montecarlo", "I", "-n", "16", "--json"],
    "--nmpc: nmpc needs CasADi: pip install 'quadtrack[nmpc]'": ["reproduce", "--nmpc"],
    "--out DIR: cannot write there (…)": ["demo", "--out", "notes.toml/out"],
    "FILE: no such results file": ["plot", "missing.npz"],
    "FILE: not a quadtrack results file (…)": ["plot", "notes.toml"],
    "FILE: not a readable quadtrack results file (…)": ["export", "broken.npz", "--csv", "csv"],
    "--out FILE: an animation is written as .gif (or .mp4 where ffmpeg is installed), got 'X'":
        ["animate", "runs.npz", "--out", "flight.avi"],
    "--out FILE: ffmpeg is not installed, so no .mp4; write a .gif, or install ffmpeg":
        ["animate", "runs.npz", "--out", "flight.mp4"],
    "--run X: no such run in FILE; runs: …":
        ["animate", "runs.npz", "--out", "f.gif", "--run", "x"],
    "speed must be a finite number > 0, got VALUE":
        ["animate", "runs.npz", "--out", "f.gif", "--speed", "0"],
    "the animation would have N frames, more than N; raise --speed or lower --fps":
        ["animate", "runs.npz", "--out", "f.gif", "--fps", "400000"],
}  # fmt: skip
ARG_TRIGGERS.update({
    "--mc-run must be < 1e+08 (a campaign has at most that many runs), got N":
        ["run", "I", "--mc-run", "100000000"],
})  # fmt: skip

ARG_TRIGGERS.update({
    "--set X: expected KEY=VALUES, a dotted scenario key and its values (V1,V2,… or "
    "START:STOP:STEP)": ["sweep", "figure8", "--set", "path period=1"],
    "--set KEY: no values; give V1,V2,… or START:STOP:STEP":
        ["sweep", "figure8", "--set", "path.period=,"],
    "--set KEY: the range START:STOP:STEP takes three finite numbers, got 'X'":
        ["sweep", "figure8", "--set", "path.period=1:2"],
    "--set KEY: the range 'X' must step from START towards STOP":
        ["sweep", "figure8", "--set", "path.period=9:3:1"],
    "--set KEY: the range 'X' has N values, more than 1000; take a larger step":
        ["sweep", "figure8", "--set", "path.period=1:2:1e-4"],
    "--set KEY: VALUE is given twice": ["sweep", "figure8", "--set", "path.period=9,9"],
    "--set KEY: given twice; give each key once, its values in one list":
        ["sweep", "figure8", "--set", "path.period=9", "--set", "path.period=6"],
    "--set KEY: X is not a table in the scenario (it is …)":
        ["sweep", "figure8", "--set", "duration.x=1"],
    "--set KEY=VALUE: FILE: …": ["sweep", "figure8", "--set", "path.speed=1,2"],
    "--set: the sweep has N points (the product of the --set lists), more than 1000":
        ["sweep", "figure8", "--set", "path.period=1:999:1", "--set", "duration=5,10"],
    "--set: give at least one KEY=VALUES to sweep, or name a study: …": ["sweep", "figure8"],
    "--set: X is a study, which sets its own keys; sweep its scenario instead: quadtrack sweep "
    "NAME --set …": ["sweep", "speed-paper", "--set", "duration=5"],
    "--against peak-speed: scenario 'X' flies no [path], so it has no peak speed; plot against "
    "the swept value": ["sweep", "I", "--set", "duration=5", "--against", "peak-speed"],
})  # fmt: skip


def _two_structures() -> None:
    calm, gusty = Disturbance(), Disturbance(sinusoids=(Sinusoid("z", 1.0, 2.0),))
    qt.simulate(PD(), duration=0.01, disturbance=[calm, gusty])


def _falling() -> object:
    falling = np.zeros((1, 5, 3))
    falling[0, 2, 2] = -9.8  # p̈ = −g e3 at rest: no thrust at all
    return flatness.attitude(falling, np.zeros((1, 3)), qt.QuadrotorParams.preset("paper"))


def _downward_thrust() -> object:
    sinking = np.zeros((1, 5, 3))
    sinking[0, 2, 2] = -12.0  # p̈ below −g at rest: the thrust would have to point down
    return flatness.attitude(sinking, np.zeros((1, 3)), qt.QuadrotorParams.preset("paper"))


def _stopped_rotor() -> object:
    path = qt.Trajectory(Lemniscate(4.0, 2.0, 4.5), Yaw("velocity"))
    t = np.arange(0.0, 4.0, 5e-4)
    p = path.position(t)
    return flatness.nominal(p, path.yaw.evaluate(t, p), qt.QuadrotorParams.preset("paper"))


def _ended_early() -> object:
    x0 = np.zeros(12)
    x0[0] = 1.2  # beyond the 60 degree envelope below: the run ends at once
    run = qt.simulate(PD(), initial_state=x0, duration=1.0, envelope_deg=60.0)
    return qt.tracking_metrics(run, 0.0)


def _gym() -> Any:
    """quadtrack.gym, where gymnasium is installed (the test skips otherwise)."""
    pytest.importorskip("gymnasium")
    import quadtrack.gym

    return quadtrack.gym


class _ThreeCommands(NumpyPD):
    """A vectorised controller that returns three commands per run, not four."""

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return super().__call__(t, x, ref)[:, :3]


def _without_control() -> object:
    real = _extras.importlib.import_module

    def refuse_control(name: str) -> Any:
        if name == "control" or name.startswith("control."):
            raise ImportError(name)
        return real(name)

    with pytest.MonkeyPatch.context() as patch:  # as if the control extra were not installed
        patch.setattr(_extras.importlib, "import_module", refuse_control)
        return interop.linearize(qt.QuadrotorParams.preset("paper"))


def _default_spreads_cannot_hover() -> object:
    from quadtrack import montecarlo, scenarios

    # Loads (no spreads of its own); the default +-10 % on m and b hovers up to 148.3 rad/s.
    vehicle = {"preset": "paper", "omega_max": 145.0}
    tight = scenarios.parse({"name": "t", "duration": 1.0, "vehicle": vehicle}, "t")
    with tempfile.TemporaryDirectory() as folder:
        return montecarlo.run_campaign(tight, Path(folder) / "campaign", n=16)


def _mpc_wrong_batch() -> object:
    mpc = LinearMPC()
    mpc.start(qt.QuadrotorParams.preset("paper"), 2)
    return mpc(0.0, np.zeros((3, 12)), np.zeros(18))


def _user_file(source: str) -> Path:
    """A user's controller file (in a folder of its own) with ``source``."""
    path = Path(tempfile.mkdtemp()) / "laws.py"
    path.write_text(source, encoding="utf-8")
    return path


def _import_raises() -> object:
    path = _user_file('raise RuntimeError("broken")')
    return controllers.resolve(f"{path}:law")


def _nameless() -> object:
    source = (
        "class Nameless:\n    sample_rate = 50.0\n    def start(self, p, n): pass\n"
        "    def __call__(self, t, x, r): pass\n"
    )
    return controllers.resolve(f"{_user_file(source)}:Nameless")


def _named_twice() -> object:
    source = (
        "from quadtrack.controllers.vectorized import NumpyPD\nclass Mine(NumpyPD):\n    pass\n"
    )
    mine = f"{_user_file(source)}:Mine"
    return qt.scenarios.load("I").adopting(["quadtrack.controllers.vectorized:NumpyPD", mine])


def _gains_for_a_law() -> object:
    law = "def law(t, x, ref, gains, memory):\n    return (0.0,) * 6, (0.0,) * 12\n"
    return controllers.make(f"{_user_file(law)}:law", {"kp": 1.0})


@njit
def _three_inputs(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return (gains[0], 0.0, 0.0), ZERO_MEMORY


def _needs_two_gains(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    return gains[0], gains[1], 0.0, 0.0


@njit
def _late_short_rate(t, x, ref, gains, memory):  # type: ignore[no-untyped-def]
    rate = ZERO_MEMORY if t < 1.0 else (0.0,) * 11  # right where the check calls it, at t = 0
    return (gains[0], 0.0, 0.0, 0.0, 0.0, 0.0), rate


PYTHON_TRIGGERS: dict[str, Callable[[], object]] = {
    "simulate.dt must be > 0, got VALUE": lambda: qt.simulate(PD(), dt=0.0),
    "duration must be a whole multiple of dt=… s, got … s":
        lambda: qt.simulate(PD(), duration=1.0005),
    "n_runs must be an integer >= 1, got VALUE": lambda: qt.simulate(PD(), n_runs=0),
    "this job would record N GiB (N runs x N samples); raise record_every or split the batch "
    "(limit N GiB)": lambda: qt.simulate(PD(), duration=1000.0, n_runs=1000),
    "unknown model variant 'X'; allowed: coupled, paper-literal":
        lambda: qt.simulate(PD(), variant="literal"),
    "initial_state must have shape (12,) or (n_runs, 12), got shape …":
        lambda: qt.simulate(PD(), initial_state=np.zeros(3)),
    "initial_state has N rows for n_runs=N":
        lambda: qt.simulate(PD(), initial_state=np.zeros((3, 12)), n_runs=2),
    "disturbance[N] must have sinusoids on the same channels and frequencies as "
    "disturbance[0]; only amplitudes, phases and biases may differ between runs": _two_structures,
    "QuadrotorParams.FIELD must be > 0, got VALUE":
        lambda: qt.QuadrotorParams.preset("paper", m=-1.0),
    "reference must be a Reference or a Trajectory, got TYPE":
        lambda: qt.simulate(PD(), reference=3),  # type: ignore[arg-type]
    "Waypoints takes exactly one of times and max_speed":
        lambda: Waypoints([[0, 0, 0], [1, 0, 0]]),
    "the path needs zero thrust (free fall) at some time; slow it down": _falling,
    "the path needs downward thrust at sample N (vertical acceleration plus drag X m/s^2 <= -g "
    "= X m/s^2); slow it down": _downward_thrust,
    "the path needs a rotor to (nearly) stop at sample N, where its inputs are not unique; slow "
    "it down or turn less sharply": _stopped_rotor,
    "transient_s must be in [0, …) s (the run's length), got VALUE":
        lambda: qt.tracking_metrics(qt.simulate(PD(), duration=0.5), 3.0),
    "tracking metrics need a completed run; this one ended early": _ended_early,
}  # fmt: skip
PYTHON_TRIGGERS.update({
    "MPCOptions.FIELD must be an integer >= 1, got VALUE": lambda: MPCOptions(horizon=0),
    "MPCOptions.max_tilt_deg must be < 90, got VALUE": lambda: MPCOptions(max_tilt_deg=95.0),
    "MPCOptions.weights must be an LQRGains, got TYPE":
        lambda: MPCOptions(weights=3),  # type: ignore[arg-type]
    "LinearMPC.start(params, n_runs) must be called first":
        lambda: LinearMPC()(0.0, np.zeros((1, 12)), np.zeros(18)),
    "x must have shape (N, 12), got shape …": _mpc_wrong_batch,
    "wind[N] must be a Wind, got TYPE":
        lambda: qt.simulate(PD(), duration=0.1, wind=[Wind(), 3], n_runs=2),  # type: ignore[list-item]
    "wind.gust[N].start must be before the run's end (N s), got N s":
        lambda: qt.simulate(PD(), duration=0.1, wind=Wind(gusts=(Gust(0.2, 0.1, (1, 0, 0)),))),
    "NAME.FIELD must be 3 numbers [x, y, z], got VALUE": lambda: Wind(steady=(1.0, 2.0)),  # type: ignore[arg-type]
    "ground must be a Ground or None (no ground), got TYPE":
        lambda: qt.simulate(PD(), duration=0.1, ground=0.0),  # type: ignore[arg-type]
    "Ground.height must be finite, got VALUE": lambda: qt.Ground(height=float("inf")),
    "Ground.safe_speed must be >= 0, got VALUE": lambda: qt.Ground(safe_speed=-0.5),
    "wind.dryden: turbulence needs a mean wind or an airspeed: its time scales are L / V; give "
    "wind.steady or wind.dryden.airspeed (> 0)":
        lambda: qt.simulate(PD(), duration=0.1, wind=Wind(dryden=Dryden.low_altitude(5.0, 6.0))),
    "wind.dryden.sample_period must be the same for every run of a batch, got …":
        lambda: qt.simulate(PD(), duration=0.1, wind=[
            Wind((1, 0, 0), dryden=Dryden((1, 1, 1), (5, 5, 5), sample_period=p))
            for p in (0.01, 0.02)]),
    "QuadrotorParams.FIELD must be … the hover rotor speed sqrt(m g / (4 b)) = N rad/s, got N "
    "rad/s: …": lambda: qt.QuadrotorParams.preset("paper", omega_max=100.0),
    "NAME must be <= N (the engine counts in 64-bit integers), got VALUE":
        lambda: qt.simulate(PD(), record_every=10**30),
    "tau_m = N s is too short for dt = N s: X is stable on the motor lag only for dt < N tau_m; …":
        lambda: qt.simulate(PD(), params=qt.QuadrotorParams.preset("paper", tau_m=5e-4),
                            plant="rigid-body", integrator="euler"),
    "initial_state: theta must be within (-90, 90) deg on the rigid-body plant":
        lambda: qt.simulate(PD(), plant="rigid-body", initial_state=np.eye(12)[2] * 2.0),
    "tau_m = N s needs plant 'rigid-body': the euler plant is the paper's model, with instant "
    "rotors (tau_m = 0)": lambda: qt.simulate(PD(), params=qt.QuadrotorParams.preset(
        "paper", tau_m=0.02)),
    "tau_m: either every vehicle of a batch has a motor lag or none has":
        lambda: qt.simulate(PD(), plant="rigid-body", params=[
            qt.QuadrotorParams.preset("paper", tau_m=0.02), qt.QuadrotorParams.preset("paper")]),
    "measurement_delay must be at most N (the control periods of the run), got N":
        lambda: qt.simulate(PD(), duration=0.1, control_period=0.01, measurement_delay=50),
    "measurement_delay needs sampled control: set control_period (the delay counts control "
    "periods)": lambda: qt.simulate(PD(), measurement_delay=1),
    "montecarlo.vehicle: the draw at the spreads' extremes (…) cannot hover: … (the default "
    "spreads: the scenario gives no [montecarlo] spreads)": _default_spreads_cannot_hover,
    "unknown plant 'X'; allowed: euler, rigid-body":
        lambda: interop.to_nlsys(qt.QuadrotorParams.preset("paper"), plant="quaternion"),
    "variant 'X' is a variant of the euler plant; the rigid-body plant takes variant 'coupled'":
        lambda: interop.to_nlsys(qt.QuadrotorParams.preset("paper"), "rigid-body",
                                 variant="paper-literal"),
    "params must be a QuadrotorParams, got TYPE":
        lambda: interop.to_nlsys("paper"),  # type: ignore[arg-type]
    "at: unknown operating point VALUE; allowed: hover":
        lambda: interop.linearize(qt.QuadrotorParams.preset("paper"), at="trim"),
    "MODULE is needed for this command: pip install 'quadtrack[NAME]'": _without_control,
    "QuadrotorParams.FIELD must be >= 0, got VALUE":
        lambda: qt.QuadrotorParams.preset("paper", Jr=-1.0),
    "QuadrotorParams.Jr must be <= N min(Ix, Iy) = N kg m^2 (a rotor is a small part of the "
    "body), got N kg m^2, N times the body's":
        lambda: qt.QuadrotorParams.preset("crazyflie-2.1", Jr=6e-5),
    "QuadrotorParams.FIELD must leave a drag time constant X/(FIELD l) longer than the attitude "
    "time scale sqrt(min(Ix, Iy) / (l m g)) = N s, got FIELD = N …: X/(FIELD l) = N s":
        lambda: qt.QuadrotorParams.preset("crazyflie-2.1", K5=20.0),
    "QuadrotorParams.FIELD must leave a drag time constant m/(4 FIELD Omega_hover) longer than "
    "the attitude time scale sqrt(min(Ix, Iy) / (l m g)) = N s at the hover rotor speed "
    "Omega_hover = N rad/s, got FIELD = N N s^2/m: m/(4 FIELD Omega_hover) = N s":
        lambda: qt.QuadrotorParams.preset("crazyflie-2.1", k_z=1e-3),
    "vehicle: a table without a preset gives every field; missing … (or name a preset: …)":
        lambda: vehicles.vehicle_from_table({"m": 0.027}),
    "unknown vehicle field 'X'; allowed: preset, …":
        lambda: vehicles.vehicle_from_table({"mass": 0.027}),
    "unknown vehicle preset 'X'; allowed: …": lambda: qt.QuadrotorParams.preset("crazyflie"),
})  # fmt: skip
_PAPER = qt.QuadrotorParams.preset("paper")
_TURBULENT = Wind((3.0, 0.0, 0.0), dryden=Dryden.low_altitude(2.0, 4.0))
PYTHON_TRIGGERS.update({
    "--set: give at least one KEY=VALUES to sweep":
        lambda: sweep.points(qt.scenarios.load("figure8"), []),
    "--against: got 'X'; allowed: value, peak-speed":
        lambda: sweep.run("figure8", [sweep.Axis("duration", (5.0,))], "never", against="time"),
    "Stepper: NAME must be an integer >= N, got VALUE": lambda: qt.Stepper(0),
    "unknown command level 'X'; allowed: inputs, rotor-speeds, ctbr":
        lambda: qt.Stepper(2, command="attitude"),
    "Stepper.step: commands must have shape (N, 4), got …":
        lambda: qt.Stepper(2).step(np.zeros((2, 3))),
    "Stepper.reset: mask must be booleans of shape (N,), got …":
        lambda: qt.Stepper(2).reset(np.ones(2)),
    "Stepper.reset: states must have shape (12,), (N, 12) or (N, 12), got …":
        lambda: qt.Stepper(2).reset(states=np.zeros(6)),
    "Stepper.reset: states must be finite":
        lambda: qt.Stepper(2).reset(states=np.full(12, np.nan)),
    "Stepper.set_vehicles: this stepper shares one vehicle's coefficients; build it with "
    "own_vehicles=True": lambda: qt.Stepper(2).set_vehicles(np.ones(2, bool), _PAPER),
    "Stepper.set_vehicles: mask must be booleans of shape (N,), got …":
        lambda: qt.Stepper(2, own_vehicles=True).set_vehicles(np.ones(2), _PAPER),
    "Stepper.set_vehicles: params must be one vehicle or N (one per selected vehicle), got N":
        lambda: qt.Stepper(2, own_vehicles=True).set_vehicles(np.ones(2, bool), [_PAPER]),
    "Stepper.reset: runs must be N integers >= 0 (one per vehicle reset), got …":
        lambda: qt.Stepper(2).reset(runs=[-1, 0]),
    "Stepper: the wind's turbulence and a disturbance's sines are tabulated ahead: give "
    "horizon= [s], how long a vehicle flies after a reset": lambda: qt.Stepper(2, wind=_TURBULENT),
    "Stepper.step: vehicle N would fly past horizon=… s after its reset (it is at … s); reset "
    "it, or build the stepper with a longer horizon":
        lambda: qt.Stepper(2, wind=_TURBULENT, horizon=0.1).step(np.zeros((2, 4)), 200),
    "RateLoop.FIELD must be > 0, got VALUE": lambda: RateLoop(k_yaw=0.0),
    "unknown action 'X'; allowed: ctbr, rotor-speeds":
        lambda: _gym().QuadrotorVectorEnv(action="inputs"),
    "a controller flies an environment made with action='rotor-speeds', got action='X'":
        lambda: _gym().ControllerPolicy(_gym().QuadrotorVectorEnv(2)),
    "a controller flies a task that holds its target (hover, recover): a path's target moves "
    "per environment": lambda: _gym().ControllerPolicy(
        _gym().QuadrotorVectorEnv(2, task="track", action="rotor-speeds")
    ),
    "the controller must be a Python controller sampled at the environment's N Hz, got VALUE":
        lambda: _gym().ControllerPolicy(_gym().QuadrotorVectorEnv(2, action="rotor-speeds"), "lqr"),
    "unknown task 'X'; allowed: hover, recover, track":
        lambda: _gym().QuadrotorVectorEnv(task="land"),
    "path: scenario 'X' has per-channel segments, not a path; Track-v0 follows a path (…)":
        lambda: _gym().QuadrotorVectorEnv(task="track", path="I"),
    "control_rate: 1 / N Hz must be a whole multiple of dt=… s":
        lambda: _gym().QuadrotorVectorEnv(control_rate=300.0),
    "ActionScale.FIELD must be > 0, got VALUE": lambda: _gym().ActionScale(max_rate_yaw=-1.0),
    "actions must have shape (N, 4), got …":
        lambda: _gym().QuadrotorVectorEnv(2).step(np.zeros((2, 3))),
    "controller 'X': importing FILE raised …": _import_raises,
    "controller 'X': TYPE has no name; give it name: str": _nameless,
    "controllers 'X' and 'X' are both named 'X'; give each a name of its own": _named_twice,
    "controller 'NAME' has no gains dataclass; it takes no gains": _gains_for_a_law,
    "randomize: expected a quadtrack.randomize.Spread, 'montecarlo' or a scenario's name or "
    "file, got TYPE VALUE": lambda: _gym().QuadrotorVectorEnv(randomize=0.1),
    "wind must be a quadtrack.wind.Wind, got VALUE": lambda: _gym().QuadrotorVectorEnv(wind=3.0),
    "controller 'NAME': sample_rate must be a number > 0 [Hz], got VALUE":
        lambda: qt.simulate(NumpyPD(sample_rate=-1.0)),
    "control_period=… s contradicts the controller's sample_rate … Hz; leave control_period out":
        lambda: qt.simulate(NumpyPD(), control_period=0.02),
    "gains= is not available with a vectorised Python controller":
        lambda: qt.simulate(NumpyPD(), gains=(1.0,)),
    "variant 'X' needs a compiled law (its thrust direction commands); a vectorised Python "
    "controller flies variant 'coupled'": lambda: qt.simulate(NumpyPD(), variant="paper-literal"),
    "controller 'NAME' returned commands of shape … at t = … s; expected (N, 4) (U1..U4 per run)":
        lambda: qt.simulate(_ThreeCommands()),
    "law 'NAME' returned … as its …; the law contract (docs/controllers.md#writing-your-own) is …":
        lambda: qt.simulate(_three_inputs, gains=(1.0,)),
    "law 'NAME' raised … when called with gains of length N at t = 0 s on the first run's "
    "initial state (the law contract: docs/controllers.md#writing-your-own)":
        lambda: qt.simulate(_needs_two_gains, gains=(1.0,)),
    "law 'NAME' does not compile with numba: …":
        lambda: qt.simulate(_late_short_rate, gains=(1.0,), duration=0.01),
})  # fmt: skip


def documented(section: str) -> list[str]:
    """The message column of a section's table in docs/errors.md."""
    text = DOC.read_text(encoding="utf-8").split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `(.+?)` \|", text, flags=re.M)


def pattern(template: str) -> re.Pattern[str]:
    """The regular expression of a template: placeholders and ``…`` match any text."""
    escaped = re.escape(template).replace("…", ".+?")
    for name in PLACEHOLDERS:
        escaped = re.sub(rf"\b{name}\b", ".+?", escaped)
    return re.compile(escaped)


@pytest.mark.parametrize(
    ("section", "triggers"),
    [("Scenario files", FILE_TRIGGERS), ("Command-line arguments", ARG_TRIGGERS),
     ("Python API", PYTHON_TRIGGERS)],
)  # fmt: skip
def test_the_doc_lists_exactly_the_triggered_messages(
    section: str, triggers: dict[str, Any]
) -> None:
    listed = documented(section)
    assert len(listed) == len(set(listed)), "a message is listed twice"
    assert set(listed) == set(triggers)


def _error_line(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    try:
        code = cli.main(argv)
    except SystemExit as exit_:  # argparse's own refusals
        code = int(exit_.code or 0)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    return err.rstrip("\n")


@pytest.mark.parametrize("template", list(FILE_TRIGGERS))
def test_scenario_file_messages_are_printed_as_documented(
    template: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(mutate(FILE_TRIGGERS[template]), encoding="utf-8")
    line = _error_line(["run", str(path)], capsys)
    assert pattern(f"quadtrack: error: {path}: {template}").fullmatch(line), line


@pytest.mark.parametrize("template", list(ARG_TRIGGERS))
def test_command_line_messages_are_printed_as_documented(
    template: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    Path("notes.toml").write_text("not results\n", encoding="utf-8")
    qt.save_results("runs.npz", {"pd | nominal": qt.simulate(PD(), duration=0.01)})
    capsys.readouterr()  # the setup's own output (a first compile says so on stderr)
    np.savez("broken.npz", __meta__=np.frombuffer(b"{broken", dtype=np.uint8))
    Path("camp").mkdir()
    Path("camp/campaign.json").write_text(json.dumps({"format": "other"}), encoding="utf-8")
    if template.startswith("MODULE"):  # as if the mc extra were not installed
        real = _extras.importlib.import_module

        def without_pyarrow(name: str) -> Any:
            if name.startswith("pyarrow"):
                raise ImportError(name)
            return real(name)

        monkeypatch.setattr(_extras.importlib, "import_module", without_pyarrow)
    if "CasADi" in template:  # as if the nmpc extra were not installed
        monkeypatch.setitem(sys.modules, "casadi", None)
    if "ffmpeg" in template:  # as if ffmpeg were not installed
        from matplotlib import animation

        monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    line = _error_line(ARG_TRIGGERS[template], capsys)
    full = template if template.startswith("quadtrack") else f"quadtrack: error: {template}"
    assert pattern(full).fullmatch(line), line


@pytest.mark.parametrize("template", list(PYTHON_TRIGGERS))
def test_python_messages_are_raised_as_documented(template: str) -> None:
    with pytest.raises(QuadtrackError) as raised:
        PYTHON_TRIGGERS[template]()
    assert pattern(template).fullmatch(str(raised.value)), str(raised.value)


def test_the_example_of_the_scenario_section(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    example = "my.toml: vehicle.m: must be > 0, got -1.0"
    assert f"`{example}`" in DOC.read_text(encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    Path("my.toml").write_text(
        'name = "my"\nduration = 1.0\n[vehicle]\npreset = "paper"\nm = -1.0\n'
    )
    assert _error_line(["run", "my.toml"], capsys) == f"quadtrack: error: {example}"
