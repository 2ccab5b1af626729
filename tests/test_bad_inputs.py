"""Table-driven bad inputs: each gets exit code 2 and one line naming what is wrong.

Every case is a scenario file (a valid base with one mutation) or a command line. The CLI
runs in-process; each case asserts the exit code, that stderr is a single line, that it names
the offending key (or argument), and that no traceback is printed. The number of cases is
printed at the end of the test run (``conftest.py``).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from quadtrack import cli, scenarios
from quadtrack.controllers import PD
from quadtrack.engine.simulate import simulate
from quadtrack.engine.tableau import scheme
from quadtrack.errors import ParameterError
from quadtrack.params import QuadrotorParams
from quadtrack.plants import LAG_STABILITY, check_motors
from quadtrack.storage import save

BASE = """\
name = "base"
duration = 0.2
dt = 0.001
record_every = 10
controllers = ["pd"]
position_control = false
seed = 1

[vehicle]
preset = "paper"

[initial]
phi = 0.1

[[reference]]
channel = "z"
segments = [{ start = 0.0, target = 1.0, duration = 0.1, shape = "ramp" }]
"""

# (case id, text appended to or replacing part of BASE, fragment the message must contain)
FILE_CASES: list[tuple[str, str, str]] = []


def _top(key: str, value: str, expect: str) -> None:
    FILE_CASES.append((f"top-{key}={value}", f"@{key} = {value}", expect))


for key in ("duration", "dt"):
    for value in ('"1"', "true", "[1]", "nan", "inf", "-inf", "-1.0", "0.0"):
        _top(key, value, key)
for value in ('"10"', "1.5", "0", "-3", "true"):
    _top("record_every", value, "record_every")
for value in ('"1"', "-1", "1.5", "false"):
    _top("seed", value, "seed")
for value in ("0.0", "-0.01", "nan", '"fast"', "0.0015"):
    _top("control_period", value, "control_period")
for value in ('"lqr"', "[]", '["mpd"]', "[1]", '["pd", "smcbs"]'):
    _top("controllers", value, "controllers")
for value in ('"yes"', "1"):
    _top("position_control", value, "position_control")
for value in ('"rk5"', '"RK4"', "4"):
    _top("integrator", value, "integrator")
for value in ('"literal"', '"Coupled"'):
    _top("variant", value, "variant")
for value in ('"rigid"', '"Euler"', "1"):
    _top("plant", value, "plant")
for value in ("-1", "1.5", '"2"'):
    _top("measurement_delay", value, "measurement_delay")
_top("measurement_delay", "2", "measurement_delay: counts control periods: it needs control_period")
FILE_CASES += [
    ("rigid-literal", '@plant = "rigid-body"\nvariant = "paper-literal"',
     "variant: variant 'paper-literal' is a variant of the euler plant"),
    ("lag-on-euler", "[vehicle]tau_m = 0.02", "vehicle.tau_m: tau_m = 0.02 s needs plant"),
    ("lag-too-fast", '~seed = 1\n\n[vehicle]\npreset = "paper"~seed = 1\nplant = "rigid-body"'
     '\n\n[vehicle]\npreset = "paper"\ntau_m = 1e-4',
     "vehicle.tau_m: tau_m = 0.0001 s is too short for dt = 0.001 s"),
    ("delay-too-long", "@control_period = 0.01\nmeasurement_delay = 30",
     "measurement_delay: must be at most 21"),
    ("mc-delay-sampled", "+[montecarlo]\ndelay = 1", "montecarlo.delay: counts control periods"),
    ("mc-delay-negative", "~seed = 1~seed = 1\ncontrol_period = 0.01\n[montecarlo]\ndelay = -1",
     "montecarlo.delay"),
    ("mc-motor-100", "+[montecarlo.vehicle]\ntau_m = 100",
     "montecarlo.vehicle.tau_m: the spread of tau_m reaches 100 %"),
]  # fmt: skip
_top("name", "3", "name")
_top("duration", "1.0005", "whole multiple")
_top("duration", "1e7", "duration")
_top("record_every", "[10]", "record_every: expected an integer, got list [10]")
_top("position_control", "[true]", "position_control: expected true or false, got list [True]")
for typo, expect in (("durration", "did you mean 'duration'"), ("dtt", "did you mean 'dt'"),
                     ("controller", "did you mean 'controllers'"), ("sead", "did you mean 'seed'"),
                     ("refrence", "refrence")):  # fmt: skip
    FILE_CASES.append((f"unknown-top-{typo}", f"@{typo} = 1", expect))

for name in QuadrotorParams.__dataclass_fields__:
    if name in ("omega_min", "omega_max"):
        continue
    for value in ("-1.0", "0.0", '"heavy"', "nan"):
        if (
            name in ("tau_m", "Jr", "K1", "K2", "K3", "K4", "K5", "K6", "k_d", "k_z")
            and value == "0.0"
        ):
            continue  # instant rotors, no gyroscopic torque, no drag, no rotor drag: idealisations
        FILE_CASES.append(
            (f"vehicle-{name}={value}", f"[vehicle]{name} = {value}", f"vehicle.{name}")
        )
FILE_CASES += [
    ("vehicle-preset", '[vehicle]preset = "dji"', "preset"),
    ("vehicle-typo", "[vehicle]Izz = 1.0", "did you mean 'Iz'"),
    (
        "vehicle-omega-order",
        "[vehicle]omega_min = 500.0\nomega_max = 100.0",
        "vehicle.omega_min: must be < omega_max",
    ),
    ("vehicle-mass", "[vehicle]m = -1.0", ": vehicle.m: must be > 0, got -1.0"),
]
for state in ("phi", "dz", "x", "psi"):
    for value in ('"a"', "nan", "inf", "true"):
        FILE_CASES.append((f"initial-{state}={value}", f"[initial]{state} = {value}", state))
FILE_CASES.append(("initial-typo", "[initial]roll = 0.1", "initial.roll"))

FILE_CASES += [
    ("ref-channel", '~channel = "z"~channel = "altitude"', "channel"),
    ("ref-shape", '~shape = "ramp"~shape = "spline"', "shape"),
    ("ref-start-negative", "~start = 0.0~start = -1.0", "start"),
    ("ref-duration-negative", "~duration = 0.1~duration = -0.1", "duration"),
    ("ref-target-text", "~target = 1.0~target = \"up\"", "target"),
    ("ref-missing-target", "~target = 1.0, ~", "target"),
    ("ref-typo", "~shape = \"ramp\"~shap = \"ramp\"", "did you mean 'shape'"),
    ("ref-duplicate", '+[[reference]]\nchannel = "z"\ninitial = 1.0', "given twice"),
    ("ref-order", '~segments = [{ start = 0.0, target = 1.0, duration = 0.1, shape = "ramp" }]'
     '~segments = [{ start = 1.0, target = 1.0 }, { start = 0.5, target = 2.0 }]', "reference"),
    ("ref-segments-type", '~segments = [{ start = 0.0, target = 1.0, duration = 0.1, '
     'shape = "ramp" }]~segments = 3', "segments"),
]  # fmt: skip

FILE_CASES += [
    ("dist-channel", '+[disturbance]\nsinusoids = [{ channel = "w", amplitude = 1.0, '
     'omega = 2.0 }]', "channel"),
    ("dist-amplitude", '+[disturbance]\nsinusoids = [{ channel = "z", amplitude = "big", '
     'omega = 2.0 }]', "amplitude"),
    ("dist-omega-nan", '+[disturbance]\nsinusoids = [{ channel = "z", amplitude = 1.0, '
     "omega = nan }]", "omega"),
    ("dist-missing-omega", '+[disturbance]\nsinusoids = [{ channel = "z", amplitude = 1.0 }]',
     "omega"),
    ("dist-bias-channel", "+[disturbance]\nbias = { w = 1.0 }", "bias.w"),
    ("dist-typo", "+[disturbance]\nbiass = { z = 1.0 }", "did you mean 'bias'"),
    ("noise-variance-negative", "+[noise]\nsample_period = 0.001\nvariance = { phi = -1.0 }",
     "variance.phi"),
    ("noise-state", "+[noise]\nsample_period = 0.001\nvariance = { roll = 1.0 }",
     "variance.roll"),
    ("noise-period-zero", "+[noise]\nsample_period = 0.0\nvariance = { phi = 1.0 }",
     "sample_period"),
    ("noise-period-fraction", "+[noise]\nsample_period = 0.0015\nvariance = { phi = 1.0 }",
     "sample_period"),
    ("cases-missing-name", "+[[cases]]\nnoise = { sample_period = 0.001, variance = {} }",
     "cases[0].name"),
    ("cases-typo", '+[[cases]]\nname = "a"\nnoize = {}', "did you mean 'noise'"),
    ("cases-noise-period", '+[[cases]]\nname = "a"\nnoise = { sample_period = 0.0015, '
     "variance = { phi = 1.0 } }", "cases[0].noise.sample_period: must be a whole multiple"),
    ("cases-not-tables", "@cases = 3", "cases: expected an array of tables, got int 3"),
]  # fmt: skip

FILE_CASES += [
    ("gains-controller", "+[gains.mpc]\nk = 1.0", "gains.mpc"),
    ("gains-unknown", "+[gains.pd]\nkp = 1.0", "gains.pd.kp"),
    ("gains-negative", "+[gains.pd]\nkp_att = -1.0", "gains.pd.kp_att: must be > 0"),
    ("gains-zero", "+[gains.pd]\nkd_z = 0.0", "gains.pd.kd_z: must be > 0"),
    ("gains-text", '+[gains.pd]\nkp_z = "high"', "gains.pd.kp_z: must be a real number"),
    ("gains-smc-switching", '+[gains.smc-bs]\nswitching = "tanh"',
     "gains.smc-bs.switching: must be one of sat, sign, got 'tanh'"),
    ("gains-smc-tilt", "+[gains.smc-bs]\nmax_tilt_deg = 95.0", "gains.smc-bs.max_tilt_deg"),
    ("gains-lqr-entry", "+[gains.lqr]\nr = [1.0, 1.0, -1.0, 1.0]", "gains.lqr.r[2]: must be > 0"),
    ("gains-not-table", "@gains = 3", "gains"),
    ("gains-controller-not-table", "+[gains]\npd = 3",
     "gains.pd: expected a table of gain = value, got int 3"),
    ("options-controller", "+[options.mpc]\nx = 1", "options.mpc"),
    ("options-unknown", "+[options.pd]\nhorizon = 3", "options.pd.horizon: unknown key"),
    ("options-unknown-smc", "+[options.smc-bs]\nhorizon = 3",
     "options.smc-bs.horizon: unknown key; allowed: feedforward, law, position_control"),
    ("options-not-table", "+[options]\nsmc-bs = 3",
     "options.smc-bs: expected a table of option = value, got int 3"),
    ("options-flag-type", "+[options.lqr]\nposition_control = 3",
     "options.lqr.position_control: expected true or false, got int 3"),
    ("options-law-type", "+[options.smc-bs]\nlaw = 1",
     "options.smc-bs.law: expected a string, got int 1"),
    ("options-law", '+[options.smc-bs]\nlaw = "exact"',
     "options.smc-bs.law: must be one of derived, paper, got 'exact'"),
    ("mc-runs", "+[montecarlo]\nruns = 0", "montecarlo.runs"),
    ("mc-chunk", "+[montecarlo]\nchunk = -1", "montecarlo.chunk"),
    ("mc-typo", "+[montecarlo]\nrun = 10", "did you mean 'runs'"),
    ("mc-vehicle-field", "+[montecarlo.vehicle]\nJr = 10", "montecarlo.vehicle.Jr"),
    ("mc-vehicle-negative", "+[montecarlo.vehicle]\nm = -5", "montecarlo.vehicle.m"),
    ("mc-vehicle-100", "+[montecarlo.vehicle]\nm = 100",
     "montecarlo.vehicle.m: the spread of m reaches 100 %"),
    ("mc-normal-wide", "+[montecarlo.vehicle]\nIx = { normal = 40 }",
     "montecarlo.vehicle.Ix: the spread of Ix reaches 120 %"),
    ("mc-distribution", "+[montecarlo.vehicle]\nIx = { gamma = 4 }", "gamma"),
    ("mc-two-distributions", "+[montecarlo.vehicle]\nIx = { normal = 4, uniform = 2 }",
     "montecarlo.vehicle.Ix: give one of"),
    ("mc-initial-state", "+[montecarlo.initial]\nroll = 0.1", "montecarlo.initial.roll"),
    ("mc-dist-key", "+[montecarlo.disturbance]\namplitude = 10", "montecarlo.disturbance"),
    ("mc-amplitude-100", "+[montecarlo.disturbance]\namplitude_pct = 150",
     "montecarlo.disturbance.amplitude_pct: the amplitude spread reaches 150 %"),
    ("ref-ramp-without-duration", "~duration = 0.1~duration = 0.0",
     "reference[0].segments[0].duration: must be > 0 for a ramp, got 0.0"),
    ("tune-controller", "+[tune.mpc]\nk = [1, 2]", "tune.mpc"),
    ("tune-gain", "+[tune.pd]\nkp = [1, 2]", "tune.pd.kp"),
    ("tune-order", "+[tune.pd]\nkp_att = [5.0, 1.0]", "tune.pd.kp_att"),
    ("tune-shape", "+[tune.pd]\nkp_att = 5.0", "tune.pd.kp_att"),
    ("tune-negative", "+[tune.pd]\nkp_att = [-1.0, 2.0]", "tune.pd.kp_att"),
    ("tune-three", "+[tune.pd]\nkp_att = [1.0, 2.0, 3.0]", "tune.pd.kp_att"),
    ("toml-syntax", "+duration = = 3", "line"),
    ("toml-duplicate-key", "~seed = 1~seed = 1\\nseed = 2", "TOML"),
    ("toml-unclosed", '+title = "open', "TOML"),
]  # fmt: skip

# Values no machine type or no vehicle can take, refused at load: integers beyond 64 bits,
# rotor limits without room to hover, a motor lag at the integrator's stability bound, Monte
# Carlo spreads whose extreme draws could not run, and [tracking] without a [path].
HUGE = 10**30
RIGID = '~seed = 1\n\n[vehicle]\npreset = "paper"~seed = 1\nplant = "rigid-body"\n'
PAPER_HOVER = 134.2  # sqrt(m g / (4 b)) of Table 1 [rad/s], to the message's 4 digits
FILE_CASES += [
    ("int-record-every", f"@record_every = {HUGE}",
     f"record_every: must be <= {2**63 - 1} (the largest 64-bit integer), got {HUGE}"),
    ("int-seed", f"@seed = {HUGE}", f"seed: must be <= {2**63 - 1}"),
    ("int-delay", f"@control_period = 0.01\nmeasurement_delay = {2**63}",
     f"measurement_delay: must be <= {2**63 - 1}"),
    ("int-mc-chunk", f"+[montecarlo]\nchunk = {HUGE}", "montecarlo.chunk: must be <= "),
    ("int-mc-runs", "+[montecarlo]\nruns = 100000001",
     "montecarlo.runs: must be <= 100000000 (the largest campaign), got 100000001"),
    ("int-mc-delay", f"~seed = 1~seed = 1\ncontrol_period = 0.01\n[montecarlo]\ndelay = {HUGE}",
     "montecarlo.delay: must be <= "),
    ("hover-omega-max", "[vehicle]omega_max = 100.0",
     f"vehicle.omega_max: must be > the hover rotor speed sqrt(m g / (4 b)) = {PAPER_HOVER} "
     "rad/s, got 100 rad/s: the rotors' most thrust 4 b omega_max^2 = 1.252 N does not exceed "
     "m g = 2.254 N"),
    ("hover-omega-min", "[vehicle]omega_min = 150.0",
     f"vehicle.omega_min: must be < the hover rotor speed sqrt(m g / (4 b)) = {PAPER_HOVER} "
     "rad/s, got 150 rad/s"),
    ("hover-heavy", "[vehicle]m = 0.4\nomega_max = 150.0",
     "vehicle.omega_max: must be > the hover rotor speed sqrt(m g / (4 b)) = 176.9 rad/s"),
    ("lag-euler-at-bound",
     RIGID + 'integrator = "euler"\n\n[vehicle]\npreset = "paper"\ntau_m = 5e-4',
     "vehicle.tau_m: tau_m = 0.0005 s is too short for dt = 0.001 s: euler is stable on the "
     "motor lag only for dt < 2 tau_m"),
    ("mc-lag-extreme",
     RIGID + "[montecarlo.vehicle]\ntau_m = 60\n\n[vehicle]\npreset = 'paper'\ntau_m = 4e-4",
     "montecarlo.vehicle.tau_m: the spread reaches tau_m = 0.00016 s (-60 % of 0.0004 s), too "
     "short for dt = 0.001 s: rk4 is stable on the motor lag only for dt < 2.785 tau_m"),
    ("mc-lag-normal", RIGID + "[montecarlo.vehicle]\ntau_m = { normal = 20 }\n\n[vehicle]\n"
     "preset = 'paper'\ntau_m = 4e-4",
     "montecarlo.vehicle.tau_m: the spread reaches tau_m = 0.00016 s (-60 %"),
    ("mc-delay-extreme", "~seed = 1~seed = 1\ncontrol_period = 0.01\n[montecarlo]\ndelay = 50",
     "montecarlo.delay: must keep measurement_delay + delay at most 21 (the control periods of "
     "the run), got 0 + 50"),
    ("mc-hover-heavy", '~preset = "paper"~preset = "paper"\nomega_max = 150.0\n\n'
     "[montecarlo.vehicle]\nm = 10\nomega_max = { normal = 3 }",
     "montecarlo.vehicle: the draw at the spreads' extremes (m +10 %, omega_max -9 %) cannot "
     "hover: omega_max must be > the hover rotor speed sqrt(m g / (4 b)) = 140.7 rad/s, got "
     "136.5 rad/s"),
    ("mc-hover-light", '~preset = "paper"~preset = "paper"\nomega_min = 120.0\n\n'
     "[montecarlo.vehicle]\nm = 30",
     "montecarlo.vehicle: the draw at the spreads' extremes (m -30 %) cannot hover: omega_min "
     "must be < the hover rotor speed sqrt(m g / (4 b)) = 112.3 rad/s, got 120 rad/s"),
    ("mc-theta-extreme", RIGID + "[montecarlo.initial]\ntheta = { normal = 0.6 }\n",
     "montecarlo.initial.theta: the spread reaches a pitch of 1.8 rad in magnitude"),
    ("tracking-without-path", "+[tracking]\ntolerance = 0.2",
     "tracking: sets the tracking metrics of a [path], and this scenario has none"),
]  # fmt: skip


def mutate(mutation: str) -> str:
    """``@key = v``: replace a top-level key; ``+text``: append; ``[table]k = v``: set in a
    table; ``~old~new``: replace text."""
    if mutation.startswith("@"):
        key = mutation[1:].split("=", 1)[0].strip()
        lines = [ln for ln in BASE.splitlines() if not ln.startswith(f"{key} =")]
        return "\n".join([mutation[1:], *lines]) + "\n"
    if mutation.startswith("+"):
        return BASE + mutation[1:] + "\n"
    if mutation.startswith("~"):
        _, old, new = mutation.split("~")
        assert old in BASE, old
        return BASE.replace(old, new, 1)
    table, body = mutation[1:].split("]", 1)
    key = body.split("=", 1)[0].strip()
    head = f"[{table}]\n"
    if head in BASE:
        before, after = BASE.split(head, 1)
        kept = [ln for ln in after.split("\n\n", 1)[0].splitlines() if not ln.startswith(key)]
        rest = after.split("\n\n", 1)[1] if "\n\n" in after else ""
        return before + head + "\n".join([*kept, body]) + "\n\n" + rest
    return BASE + f"\n{head}{body}\n"


ARG_CASES: list[tuple[str, list[str], str]] = [
    ("no-such-file", ["run", "missing.toml"], "missing.toml"),
    ("no-such-builtin", ["show", "V"], "unknown built-in scenario 'V'; allowed: I, II, III, IV"),
    ("run-no-such-builtin", ["run", "V"], "unknown built-in scenario 'V'; allowed: I, II, III, IV"),
    ("unknown-command", ["fly"], "fly"),
    ("run-mc-negative", ["run", "I", "--mc-run", "-1"], "--mc-run"),
    ("run-mc-text", ["run", "I", "--mc-run", "first"], "--mc-run"),
    ("mc-n-zero", ["montecarlo", "I", "-n", "0"], "runs"),
    ("mc-n-negative", ["montecarlo", "I", "-n", "-5"], "runs"),
    ("mc-n-text", ["montecarlo", "I", "-n", "many"], "-n"),
    ("mc-chunk-zero", ["montecarlo", "I", "--chunk", "0"], "chunk"),
    ("mc-seed-negative", ["montecarlo", "I", "--seed", "-1"], "seed"),
    ("mc-controller", ["montecarlo", "I", "--controllers", "mpd"], "mpd"),
    ("mc-huge", ["montecarlo", "I", "-n", "1000000000"], "runs"),
    ("mc-huge-chunk", ["montecarlo", "I", "-n", "100000", "--chunk", "100000"], "chunk"),
    ("tune-controller", ["tune", "I", "--controller", "mpd"], "mpd"),
    ("tune-no-controller", ["tune", "I"], "--controller"),
    ("tune-trials", ["tune", "I", "--controller", "pd", "--trials", "0"], "trials"),
    ("tune-objective", ["tune", "I", "--controller", "pd", "--objective", "fast"], "objective"),
    ("tune-sampler", ["tune", "I", "--controller", "pd", "--sampler", "grid"], "sampler"),
    ("tune-constraint", ["tune", "I", "--controller", "pd", "--constraint", "x"], "constraint"),
    ("tune-storage", ["tune", "I", "--controller", "pd", "--storage", "nosuch://x"], "storage"),
    (
        "mc-scheduler",
        ["montecarlo", "I", "-n", "16", "--scheduler", "tcp://127.0.0.1:9"],
        "--scheduler",
    ),
    ("plot-missing", ["plot", "missing.npz"], "missing.npz"),
    ("plot-not-results", ["plot", "notes.toml"], "notes.toml: not a quadtrack results file"),
    ("plot-out", ["plot", "runs.npz", "--out", "notes.toml/x"], "--out notes.toml/x: cannot write"),
    ("export-missing", ["export", "missing.npz", "--csv", "csv"], "missing.npz: no such results"),
    ("export-not-results", ["export", "notes.toml", "--csv", "csv"], "not a quadtrack results"),
    ("export-no-csv", ["export", "runs.npz"], "--csv"),
    ("export-csv-out", ["export", "runs.npz", "--csv", "notes.toml"], "--csv notes.toml: cannot"),
    ("run-flag", ["run", "I", "--jsn"], "--jsn"),
    ("run-plant", ["run", "I", "--plant", "rigid"], "unknown plant 'rigid'; allowed: euler, rigid"),
    ("demo-out", ["demo", "--out", "notes.toml/x"], "--out notes.toml/x: cannot write there"),
    ("reproduce-out", ["reproduce", "--out", "notes.toml"], "--out notes.toml: cannot write"),
    ("mc-out", ["montecarlo", "I", "--out", "notes.toml/x"], "--out notes.toml/x: cannot"),
    ("tune-out", ["tune", "I", "--controller", "pd", "--out", "notes.toml/x"], "--out notes"),
    ("run-save", ["run", "I", "--save", "notes.toml/runs.npz"], "--save notes.toml/runs.npz"),
    ("animate-missing", ["animate", "missing.npz", "--out", "f.gif"], "missing.npz: no such"),
    ("animate-no-out", ["animate", "runs.npz"], "--out"),
    ("animate-suffix", ["animate", "runs.npz", "--out", "f.png"], "--out f.png: an animation"),
    ("animate-run", ["animate", "runs.npz", "--out", "f.gif", "--run", "pid"], "--run pid: no"),
    ("animate-fps", ["animate", "runs.npz", "--out", "f.gif", "--fps", "0"], "fps must be"),
    ("animate-fps-text", ["animate", "runs.npz", "--out", "f.gif", "--fps", "fast"], "--fps"),
    ("animate-speed", ["animate", "runs.npz", "--out", "f.gif", "--speed", "-1"], "speed must"),
    ("animate-speed-nan", ["animate", "runs.npz", "--out", "f.gif", "--speed", "nan"], "speed"),
    ("animate-out", ["animate", "runs.npz", "--out", "notes.toml/f.gif"], "--out notes.toml/f"),
    ("compare-scenario", ["compare", "--scenarios", "I,V"], "unknown built-in scenario 'V'"),
    ("compare-file", ["compare", "--scenarios", "missing.toml"], "missing.toml: no such"),
    ("compare-no-scenario", ["compare", "--scenarios", ","], "--scenarios"),
    ("compare-twice", ["compare", "--scenarios", "I,I"], "two scenarios are named 'I'"),
    ("compare-controller", ["compare", "--controllers", "smc-bs,mpd"], "unknown controller 'mpd'"),
    ("compare-no-controller", ["compare", "--controllers", ","], "--controllers"),
    ("compare-mc-zero", ["compare", "--montecarlo", "0"], "montecarlo must be an integer >= 1"),
    ("compare-mc-negative", ["compare", "--montecarlo", "-3"], "montecarlo"),
    ("compare-mc-text", ["compare", "--montecarlo", "many"], "--montecarlo"),
    (
        "compare-trials-zero",
        ["compare", "--tuned", "--trials-per-dimension", "0"],
        "trials_per_dimension must be",
    ),
    (
        "compare-trials-untuned",
        ["compare", "--trials-per-dimension", "5"],
        "--trials-per-dimension: the tuning budget",
    ),
    ("compare-objective", ["compare", "--tuned", "--objective", "fast"], "--objective"),
    ("compare-out", ["compare", "--out", "notes.toml/x"], "--out notes.toml/x: cannot write"),
]


def _check(code: int, err: str, expect: str) -> None:
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert expect in lines[0], lines[0]


@pytest.mark.parametrize(("mutation", "expect"), [c[1:] for c in FILE_CASES],
                         ids=[c[0] for c in FILE_CASES])  # fmt: skip
def test_bad_scenario_file(mutation: str, expect: str, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "bad.toml"
    path.write_text(mutate(mutation), encoding="utf-8")
    code = cli.main(["run", str(path)])
    err = capsys.readouterr().err
    _check(code, err, expect)
    assert str(path) in err  # the file is named


@pytest.mark.parametrize(("argv", "expect"), [c[1:] for c in ARG_CASES],
                         ids=[c[0] for c in ARG_CASES])  # fmt: skip
def test_bad_command_line(  # type: ignore[no-untyped-def]
    argv: list[str], expect: str, tmp_path: Path, capsys, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("notes.toml").write_text("not results\n", encoding="utf-8")  # a file, not a folder
    if "runs.npz" in argv:
        save("runs.npz", {"pd | nominal": simulate(PD(), duration=0.01)})
        capsys.readouterr()  # the setup's own output (a first compile says so on stderr)
    try:
        code = cli.main(argv)
    except SystemExit as exit_:  # argparse's own refusals
        code = int(exit_.code or 0)
    _check(code, capsys.readouterr().err, expect)


def test_the_base_file_is_valid(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "base.toml"
    path.write_text(BASE, encoding="utf-8")
    assert cli.main(["run", str(path)]) == 0, capsys.readouterr().err


def test_every_table_edit_changes_the_file() -> None:
    for _, mutation, _ in FILE_CASES:
        assert mutate(mutation) != BASE, mutation


N_BAD_INPUTS = len(FILE_CASES) + len(ARG_CASES)


@pytest.mark.parametrize("name", sorted(LAG_STABILITY))
def test_the_motor_lag_bound_is_the_end_of_the_stability_region(name: str) -> None:
    """The bound is where the scheme's stability function on the lag's decay, from its own
    Butcher tableau (``R(z) = 1 + z b (I - z A)^-1 1``, independent of the constant), reaches
    ``|R| = 1``: below 1 everywhere short of it, above 1 beyond it."""
    tableau = scheme(name)

    def gain(x: float) -> float:  # |R(-x)|, x = dt / tau_m
        ones = np.ones(tableau.b.size)
        return float(
            abs(1.0 - x * tableau.b @ np.linalg.solve(np.eye(ones.size) + x * tableau.a, ones))
        )

    bound = LAG_STABILITY[name]
    assert gain(bound) == pytest.approx(1.0, abs=1e-12)
    assert max(gain(x) for x in np.linspace(1e-3, 1.0 - 1e-6, 2000) * bound) < 1.0
    assert gain(bound * (1.0 + 1e-6)) > 1.0


@pytest.mark.parametrize("name", sorted(LAG_STABILITY))
def test_a_motor_lag_at_the_bound_is_refused_and_one_just_inside_it_accepted(name: str) -> None:
    dt = 1e-3
    at_bound = dt / LAG_STABILITY[name]
    if LAG_STABILITY[name] * at_bound < dt:  # rounding put the product below dt: step back up
        at_bound = math.nextafter(at_bound, 1.0)
    assert LAG_STABILITY[name] * at_bound >= dt
    for tau in (at_bound, at_bound * (1.0 - 1e-9)):
        with pytest.raises(ParameterError, match="stable on the motor lag only for dt < "):
            check_motors("rigid-body", [QuadrotorParams.preset("paper", tau_m=tau)], dt, name)
    check_motors("rigid-body", [QuadrotorParams.preset("paper", tau_m=at_bound * (1 + 1e-9))],
                 dt, name)  # fmt: skip


def test_a_file_just_inside_the_motor_lag_bound_loads() -> None:
    inside = mutate(
        RIGID + 'integrator = "euler"\n\n[vehicle]\npreset = "paper"\ntau_m = 5.0001e-4'
    )
    assert scenarios.parse(tomllib.loads(inside), "inside.toml").params.tau_m == 5.0001e-4


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"record_every": 2**63}, f"record_every must be <= {2**63 - 1} (the engine counts in "
         f"64-bit integers), got {2**63}"),
        ({"first_run": 10**30}, f"first_run must be <= {2**63 - 1}"),
        ({"seed": -1}, "seed must be an integer >= 0, got -1"),
        ({"seed": 2**64}, f"seed must be <= {2**63 - 1}"),
    ],
)  # fmt: skip
def test_simulate_refuses_counts_beyond_its_integers(change: dict[str, int], message: str) -> None:
    with pytest.raises(ParameterError) as refused:
        simulate(PD(), duration=0.01, **change)  # type: ignore[arg-type]
    assert str(refused.value) == message or str(refused.value).startswith(message)


def test_simulate_takes_the_largest_counts() -> None:
    # One sample (t = 0) every 2^63 - 1 steps: the final state is still the run's end.
    run = simulate(PD(), duration=0.01, record_every=2**63 - 1, seed=np.int64(3))
    assert run.t.tolist() == [0.0] and run.t_end == pytest.approx(0.01)
    assert run.final_state.shape == (12,) and run.metadata["seed"] == 3
    assert type(run.metadata["seed"]) is int
