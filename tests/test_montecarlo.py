"""Monte Carlo campaigns: draws keyed by (seed, run), chunk-independent rows, resume, Dask."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import quadtrack as qt
from quadtrack import montecarlo, scenarios
from quadtrack.errors import ParameterError
from quadtrack.metrics import (
    batch_effort,
    batch_step_metrics,
    control_effort,
    integral_errors,
    step_info,
)
from quadtrack.plants import LAG_STABILITY
from quadtrack.randomize import (
    DEFAULT_SPREAD,
    VEHICLE_FIELDS,
    FieldSpread,
    Spread,
    check_reach,
    perturb,
    perturb_runs,
)

# Scenario I shortened to 2 s, with a disturbance and noise so that every draw is exercised.
SHORT = """
name = "short"
duration = 2.0
dt = 0.001
record_every = 10
controllers = ["lqr"]
seed = 7
[ground]
enabled = false  # it regulates to z = 0 and passes below, as Scenario I does
[initial]
phi = -0.3
x = 0.5
z = 0.5
[noise]
sample_period = 0.001
variance = { phi = 1e-6 }
[disturbance]
sinusoids = [{ channel = "z", amplitude = 0.5, omega = 2.0 }]
[montecarlo]
runs = 120
chunk = 40
[montecarlo.vehicle]
m = 10
Ix = { normal = 5 }
[montecarlo.initial]
psi = 0.2
[montecarlo.disturbance]
amplitude_pct = 30
phase = 3.14
"""


@pytest.fixture(scope="module")
def short_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("mc") / "short.toml"
    path.write_text(SHORT, encoding="utf-8")
    return path


def _rows(directory: Path) -> dict[str, np.ndarray]:
    table = montecarlo.read_rows(directory).sort_by("run")
    return {n: table.column(n).to_numpy(zero_copy_only=False) for n in table.column_names}


def _assert_same_rows(expected: dict[str, np.ndarray], got: dict[str, np.ndarray]) -> None:
    for name in expected:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)


def test_draws_depend_only_on_seed_and_run() -> None:
    p = qt.QuadrotorParams.preset("paper")
    x0 = np.zeros(12)
    a = perturb(DEFAULT_SPREAD, 3, 17, p, x0, None)
    b = perturb(DEFAULT_SPREAD, 3, 17, p, x0, None)
    c = perturb(DEFAULT_SPREAD, 3, 18, p, x0, None)
    assert a[0] == b[0] and a[0] != c[0]
    # Adding a spread on another quantity leaves this one's draw unchanged (fixed slots).
    only_m = Spread(vehicle={"m": FieldSpread(10.0)})
    more = Spread(vehicle={"m": FieldSpread(10.0), "Iz": FieldSpread(5.0)},
                  initial={"phi": FieldSpread(0.1)})  # fmt: skip
    assert perturb(only_m, 3, 17, p, x0, None)[0].m == perturb(more, 3, 17, p, x0, None)[0].m
    # Uniform +-10 %: every draw inside the band, and the band is used (not a constant).
    masses = np.array([perturb(only_m, 0, k, p, x0, None)[0].m for k in range(2000)])
    assert np.all(np.abs(masses / p.m - 1.0) <= 0.1) and masses.std() / p.m > 0.05


def test_normal_spread_is_a_truncated_normal() -> None:
    spread = FieldSpread(10.0, "normal")
    x = spread.sample(np.random.default_rng(1).random(200_000)) / 10.0
    # Inside the bounds, none on them (clipping put 0.27 % of the draws exactly at +-3 s.d.).
    assert np.all(np.abs(x) < 3.0) and np.count_nonzero(np.abs(x) > 2.999) < 20
    # The truncated normal's mass within 1 s.d.: erf(1/sqrt 2) / erf(3/sqrt 2) = 0.68453.
    within = math.erf(1 / math.sqrt(2)) / math.erf(3 / math.sqrt(2))
    assert abs(np.mean(np.abs(x) < 1.0) - within) < 0.004
    # Its variance: 1 - 2 * 3 phi(3) / (2 Phi(3) - 1) = 0.97333.
    phi3 = math.exp(-4.5) / math.sqrt(2 * math.pi)
    assert abs(x.var() - (1 - 6 * phi3 / math.erf(3 / math.sqrt(2)))) < 0.01
    assert spread.sample(np.array([0.5]))[0] == 0.0
    with pytest.raises(qt.errors.ParameterError, match="below 100"):
        Spread(vehicle={"m": FieldSpread(40.0, "normal")})


def test_a_chunk_draws_what_its_runs_draw_alone() -> None:
    p = qt.QuadrotorParams.preset("paper")
    x0 = np.zeros(12)
    spread = Spread(vehicle={"m": FieldSpread(10.0), "Ix": FieldSpread(5.0, "normal")},
                    initial={"phi": FieldSpread(0.1)})  # fmt: skip
    chunk = perturb_runs(spread, 7, range(40, 72), p, x0, None)
    for k in (40, 41, 55, 71):
        alone = perturb(spread, 7, k, p, x0, None)
        assert chunk[k - 40][0] == alone[0]
        assert np.array_equal(chunk[k - 40][1], alone[1])


def test_batch_metrics_equal_step_info_run_by_run() -> None:
    t = np.linspace(0.0, 5.0, 501)
    rng = np.random.default_rng(1)
    wn, zeta = rng.uniform(1.0, 4.0, 20), rng.uniform(0.2, 1.2, 20)
    y = np.array([1.0 - np.exp(-z * w * t) * np.cos(w * np.sqrt(abs(1 - z * z)) * t)
                  for w, z in zip(wn, zeta, strict=True)])  # fmt: skip
    start, target = np.zeros(20), np.ones(20)
    # As the engine records it: one column of a (runs, samples, states) array, read in place.
    recorded = np.zeros((20, t.size, 3))
    recorded[:, :, 1] = y
    got = batch_step_metrics(t, recorded[:, :, 1], start, target)
    for k in range(20):
        info = step_info(t, y[k], y_initial=0.0, y_final=1.0)
        errors = integral_errors(t, y[k] - 1.0)
        assert got["settled"][k] == info.settled
        if info.settled:
            assert got["settling_time_s"][k] == info.settling_time_s
        assert got["overshoot_pct"][k] == pytest.approx(info.overshoot_pct, abs=1e-12)
        assert got["iae"][k] == pytest.approx(errors["iae"], rel=1e-13)
        assert got["max_abs_error"][k] == errors["max_abs"]
    assert not got["settled"].all() and got["settled"].any()  # both kinds are exercised


def test_batch_effort_equals_control_effort_run_by_run() -> None:
    t = np.linspace(0.0, 2.0, 201)
    rng = np.random.default_rng(2)
    recorded = rng.normal(size=(5, t.size, 6))  # as recorded: 6 command columns, 4 inputs
    got = batch_effort(t, recorded[:, :, :4])
    for k in range(5):
        np.testing.assert_allclose(got[k], control_effort(t, recorded[k, :, :4]), rtol=1e-13)
    # u = t on [0, 2]: the trapezoid of t^2 is 8/3 plus h^2 T / 6 = 8/3 + 1e-4 / 3.
    ramp = np.broadcast_to(t[None, :, None], (1, t.size, 1))
    assert batch_effort(t, ramp)[0, 0] == pytest.approx(8.0 / 3.0 + 1e-4 / 3.0, rel=1e-12)


def test_run_k_is_identical_alone_in_a_batch_and_chunked(short_file: Path, tmp_path: Path) -> None:
    scenario = scenarios.load(short_file)
    montecarlo.run_campaign(scenario, tmp_path / "by40", n=120, chunk=40)
    montecarlo.run_campaign(scenario, tmp_path / "by100", n=120, chunk=100)
    montecarlo.run_campaign(scenario, tmp_path / "by7", n=120, chunk=7, threads=1)
    a, b, c = (_rows(tmp_path / d) for d in ("by40", "by100", "by7"))
    _assert_same_rows(a, b)
    _assert_same_rows(a, c)
    for k in (0, 57, 119):
        _, row = montecarlo.replay(scenario, "lqr", k)
        for name, value in row.items():
            expected = a[name][k]
            if value is None:
                assert expected is None or np.isnan(expected), name
            else:
                assert value == expected, name
    # The campaign varies what it says it varies.
    assert np.unique(a["m"]).size == 120 and np.unique(a["x0_psi"]).size == 120
    assert set(a["status"]) == {"completed"}


def test_a_folder_refuses_a_different_campaign(short_file: Path, tmp_path: Path) -> None:
    scenario = scenarios.load(short_file)
    montecarlo.run_campaign(scenario, tmp_path / "c", n=40, chunk=40)
    with pytest.raises(qt.errors.ConfigurationError, match=r"different campaign.*seed"):
        montecarlo.run_campaign(scenario, tmp_path / "c", n=40, chunk=40, seed=8)
    again = montecarlo.run_campaign(scenario, tmp_path / "c", n=40, chunk=40)
    assert again.chunks_run == 0 and again.chunks_reused == 1


def _start_campaign(
    scenario_file: Path, out: Path, chunks_before: int
) -> tuple[list[str], subprocess.Popen[str]]:
    """Start a 600-run campaign in a subprocess; return once ``chunks_before`` chunks exist.

    The loops are compiled here first, without a deadline: on a cold cache, with other test
    workers compiling beside it, the child's first chunk could wait minutes for them.
    """
    montecarlo.run_campaign(scenarios.load(scenario_file), out.with_name("warm"), n=40, chunk=40)
    args = [sys.executable, "-m", "quadtrack.cli", "montecarlo", str(scenario_file), "-n", "600",
            "--chunk", "40", "--out", str(out), "--json"]  # fmt: skip

    # A shell's background job starts with SIGINT ignored, and Python then never turns it into
    # KeyboardInterrupt: give the campaign the default disposition, as a terminal would.
    def interruptible() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)  # fmt: skip
    deadline = time.monotonic() + 120
    while (
        time.monotonic() < deadline
        and len(list(out.glob("chunks/*.parquet"))) < chunks_before
        and proc.poll() is None
    ):
        time.sleep(0.05)
    return args, proc


@pytest.mark.slow
def test_sigkill_midway_then_rerun_loses_no_finished_chunk(
    short_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    args, proc = _start_campaign(short_file, out, 3)
    chunks = out / "chunks"
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()
    before = {p.name: p.stat().st_mtime_ns for p in chunks.glob("*.parquet")}
    assert 3 <= len(before) < 15, "the kill must land midway"
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    after = {p.name: p.stat().st_mtime_ns for p in chunks.glob("*.parquet")}
    assert len(after) == 15
    assert all(after[name] == stamp for name, stamp in before.items())  # not redone
    fresh = tmp_path / "fresh"
    montecarlo.run_campaign(scenarios.load(short_file), fresh, n=600, chunk=40)
    _assert_same_rows(_rows(fresh), _rows(out))


@pytest.mark.slow
def test_dask_cluster_gives_the_local_rows(short_file: Path, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    scenario = scenarios.load(short_file)
    montecarlo.run_campaign(scenario, tmp_path / "local", n=80, chunk=40)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 host="127.0.0.1", dashboard_address=None) as cluster,
    ):  # fmt: skip
        montecarlo.run_campaign(
            scenario, tmp_path / "dask", n=80, chunk=40, scheduler=cluster.scheduler_address
        )
    _assert_same_rows(_rows(tmp_path / "local"), _rows(tmp_path / "dask"))


def test_summary_counts_statuses_and_never_holds_nan(short_file: Path, tmp_path: Path) -> None:
    scenario = scenarios.load(short_file)
    campaign = montecarlo.run_campaign(scenario, tmp_path / "s", n=40, chunk=40)
    entry = campaign.summary["lqr | nominal"]
    assert sum(entry["status"].values()) == 40
    text = (tmp_path / "s" / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert (tmp_path / "s" / "settling.png").is_file()
    md = (tmp_path / "s" / "summary.md").read_text()
    assert all(f"- {w['text']}" in md for w in entry["worst"]) and "None" not in md
    table = pq.read_table(next((tmp_path / "s" / "chunks").glob("*.parquet")))
    assert table.num_rows == 40


@pytest.mark.slow
def test_ctrl_c_keeps_finished_chunks_and_says_how_to_resume(
    short_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "interrupted"
    _, proc = _start_campaign(short_file, out, 2)
    chunks = out / "chunks"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "run the same command again to resume" in err and "Traceback" not in err
    kept = list(chunks.glob("*.parquet"))
    assert 2 <= len(kept) < 15
    for path in kept:  # every kept chunk is whole and readable
        assert pq.read_table(path).num_rows == 40


def _rows_table(
    controller: str, z_final: np.ndarray, masses: np.ndarray, diverged: int | None = None
) -> pa.Table:
    """Campaign rows where every signal settles but z, whose final error is ``z_final``: it
    misses its 2 cm band where ``|z_final| > 0.02``; run ``diverged`` ended at t = 1.25 s."""
    n = z_final.size
    done = np.ones(n, bool)
    if diverged is not None:
        done[diverged] = False
    nan = np.full(n, np.nan)
    columns: dict[str, pa.Array] = {
        "run": pa.array(np.arange(n)),
        "controller": pa.array([controller] * n),
        "case": pa.array(["nominal"] * n),
        "status": pa.array(["completed" if d else "diverged" for d in done]),
        "t_end": pa.array(np.where(done, 10.0, 1.25)),
        "events": pa.array(np.zeros(n, np.int64)),
    }
    for name in VEHICLE_FIELDS:
        columns[name] = pa.array(masses if name == "m" else np.ones(n))
    for name in qt.dynamics.STATE_NAMES:
        columns[f"x0_{name}"] = pa.array(np.zeros(n))
    for quantity in ("roll", "pitch", "yaw", "x", "y", "z"):
        final = np.where(done, z_final if quantity == "z" else 0.0, nan)
        settled = done & ((np.abs(final) <= 0.02) if quantity == "z" else True)
        values = {
            "settling_time_s": np.where(settled, 2.0, nan),
            "overshoot_pct": np.where(done, 0.0, nan),
            "iae": np.where(done, 0.1, nan),
            "max_abs_error": np.where(done, 1.0, nan),
            "final_error": final,
        }
        for metric, v in values.items():
            columns[f"{quantity}_{metric}"] = pa.array(v, mask=~np.isfinite(v))
    return pa.table(columns)


def test_summary_names_a_steady_offset_under_mass_error_from_the_numbers() -> None:
    masses = np.random.default_rng(3).uniform(0.207, 0.253, 200)
    offset = -2.0 * (masses - 0.23)  # heavier vehicles settle lower, up to 4.6 cm
    scattered = np.random.default_rng(4).normal(0.0, 0.03, 200)  # no cause among the draws
    table = pa.concat_tables([
        _rows_table("smc-bs", offset, masses, diverged=7),
        _rows_table("lqr", scattered, masses),
    ])  # fmt: skip
    summary = montecarlo.summarize(table)
    smc, lqr = summary["smc-bs | nominal"], summary["lqr | nominal"]
    [finding] = smc["systematic"]
    missed = np.abs(np.delete(offset, 7)) > 0.02
    assert finding["signal"] == "z" and finding["driver"]["quantity"] == "m"
    assert finding["driver"]["correlation"] == pytest.approx(-1.0)
    assert finding["unsettled_share"] == pytest.approx(missed.mean())
    assert finding["text"].startswith(
        f"z misses its settling band in {100 * missed.mean():.0f} % of the completed runs, "
        f"ending {np.delete(offset, 7)[missed].min():+.3g} to"
    )
    assert (
        "falls as the drawn m grows (correlation -1.00): an offset caused by the m error"
        in (finding["text"])
    )
    [other] = lqr["systematic"]
    assert other["driver"] is None and "no drawn quantity explains" in other["text"]
    # The worst runs say what failed: the diverged run first, then the runs z missed.
    assert smc["worst"][0]["text"] == "run 7: diverged at t = 1.25 s"
    worst = smc["worst"][1]
    assert worst["unsettled"] == {"z": offset[worst["run"]]}
    assert worst["text"] == (
        f"run {worst['run']}: completed; not settled: z (final error {offset[worst['run']]:+.3g} m)"
    )
    assert "None" not in str([w["text"] for w in smc["worst"]])


def test_summary_finds_nothing_systematic_in_a_few_misses() -> None:
    masses = np.random.default_rng(5).uniform(0.207, 0.253, 200)
    final = np.where(np.arange(200) % 25 == 0, 0.03, 0.0)  # 4 % of runs miss z
    entry = montecarlo.summarize(_rows_table("pid", final, masses))["pid | nominal"]
    assert entry["systematic"] == [] and entry["success_rate"] == pytest.approx(0.96)
    assert [w["run"] for w in entry["worst"]] == [0, 25, 50, 75, 100]  # the misses first
    assert entry["worst"][0]["text"] == "run 0: completed; not settled: z (final error +0.03 m)"


MOTORS = """
name = "motors"
duration = 1.0
dt = 0.001
record_every = 10
control_period = 0.002
measurement_delay = 1
plant = "rigid-body"
controllers = ["pid"]
seed = 3
[ground]
enabled = false  # it regulates to z = 0: a draw may pass below
[vehicle]
preset = "paper"
tau_m = 0.02
[initial]
z = 0.5
[montecarlo]
runs = 32
chunk = 16
delay = 1
[montecarlo.vehicle]
tau_m = 30
omega_max = 10
m = 5
"""


def test_motor_lag_and_delay_spread_per_run(tmp_path: Path) -> None:
    path = tmp_path / "motors.toml"
    path.write_text(MOTORS, encoding="utf-8")
    scenario = scenarios.load(path)
    montecarlo.run_campaign(scenario, tmp_path / "out", n=32, chunk=16)
    rows = _rows(tmp_path / "out")
    assert np.unique(rows["tau_m"]).size == 32
    assert np.all(np.abs(rows["tau_m"] / 0.02 - 1.0) <= 0.3)
    assert np.all(np.isnan(rows["omega_max"]))  # no rotor limit: nothing to spread
    assert set(rows["measurement_delay"]) == {0, 1, 2}
    assert set(rows["status"]) == {"completed"}
    for k in (0, 21):
        result, row = montecarlo.replay(scenario, "pid", k)
        assert row["tau_m"] == rows["tau_m"][k]
        assert row["measurement_delay"] == rows["measurement_delay"][k]
        assert result.metadata["measurement_delay"] == rows["measurement_delay"][k]


def test_motor_spreads_leave_earlier_draws_unchanged() -> None:
    p = qt.QuadrotorParams.preset("paper", tau_m=0.02, omega_max=900.0)
    x0 = np.zeros(12)
    only_m = Spread(vehicle={"m": FieldSpread(10.0)})
    motors = Spread(vehicle={"m": FieldSpread(10.0), "tau_m": FieldSpread(20.0),
                             "omega_max": FieldSpread(5.0)}, delay=2)  # fmt: skip
    for k in (0, 5, 99):
        plain, moved = perturb(only_m, 3, k, p, x0, None)[0], perturb(motors, 3, k, p, x0, None)[0]
        assert plain.m == moved.m
        assert moved.tau_m != p.tau_m and moved.omega_max != p.omega_max


# Spreads at their extremes, checked before a campaign starts: a value just inside the bound
# passes, one just beyond is refused naming the key. Uniform spreads reach +-size, normal ones
# +-3 SD (their truncation).
def _reach(spread: Spread, params: qt.QuadrotorParams, **timing: object) -> None:
    settings: dict[str, object] = {
        "plant": "rigid-body", "dt": 1e-3, "integrator": "rk4", "initial_state": np.zeros(12),
        "measurement_delay": 0, "control_samples": 0,
    }  # fmt: skip
    check_reach(spread, params, **{**settings, **timing})  # type: ignore[arg-type]


def test_the_lowest_motor_lag_drawn_is_checked_against_the_step() -> None:
    # dt < 2.7853 tau_m at tau_m (1 - reach): reach < 1 - 1e-3 / (2.7853 * 4e-4) = 10.24 %.
    lagged = qt.QuadrotorParams.preset("paper", tau_m=4e-4)
    limit = 1.0 - 1e-3 / (LAG_STABILITY["rk4"] * 4e-4)
    assert limit == pytest.approx(0.1024, abs=1e-4)
    for spread in (
        FieldSpread(100 * limit - 0.01),
        FieldSpread((100 * limit - 0.01) / 3, "normal"),
    ):
        _reach(Spread(vehicle={"tau_m": spread}), lagged)
    for spread in (
        FieldSpread(100 * limit + 0.01),
        FieldSpread((100 * limit + 0.01) / 3, "normal"),
    ):
        with pytest.raises(
            ParameterError, match=r"^montecarlo\.vehicle\.tau_m: the spread reaches"
        ):
            _reach(Spread(vehicle={"tau_m": spread}), lagged)
    _reach(Spread(vehicle={"tau_m": FieldSpread(60.0)}), lagged, plant="euler", dt=1e-3)


def test_the_extreme_vehicles_drawn_must_hover() -> None:
    # omega_max = 150 rad/s hovers m up to (150 / 134.18)^2 = 1.2498 times Table 1's.
    limited = qt.QuadrotorParams.preset("paper", omega_max=150.0)
    grow = (150.0 / limited.hover_rotor_speed) ** 2 - 1.0
    _reach(Spread(vehicle={"m": FieldSpread(100 * grow - 0.01)}), limited)
    with pytest.raises(ParameterError, match=r"^montecarlo\.vehicle: the draw at the spreads' "
                       r"extremes \(m \+25 %\) cannot hover: omega_max must be >"):  # fmt: skip
        _reach(Spread(vehicle={"m": FieldSpread(25.0)}), limited)
    # b down and omega_max down push the same way, m down does not.
    with pytest.raises(ParameterError, match=r"\(m \+10 %, b -10 %, omega_max -3 %\)"):
        _reach(Spread(vehicle={"m": FieldSpread(10.0), "b": FieldSpread(10.0),
                               "omega_max": FieldSpread(1.0, "normal")}), limited)  # fmt: skip
    floor = qt.QuadrotorParams.preset("paper", omega_min=120.0)  # the light end climbs away
    shrink = 1.0 - (120.0 / floor.hover_rotor_speed) ** 2
    _reach(Spread(vehicle={"m": FieldSpread(100 * shrink - 0.01)}), floor)
    with pytest.raises(ParameterError, match=r"\(m -21 %\) cannot hover: omega_min must be <"):
        _reach(Spread(vehicle={"m": FieldSpread(21.0)}), floor)
    _reach(Spread(vehicle={"m": FieldSpread(90.0)}), qt.QuadrotorParams.preset("paper"))


def test_the_longest_delay_and_the_largest_pitch_drawn_are_checked() -> None:
    p = qt.QuadrotorParams.preset("paper")
    _reach(Spread(delay=19), p, measurement_delay=2, control_samples=21)
    with pytest.raises(
        ParameterError,
        match=r"^montecarlo\.delay: must keep measurement_delay "
        r"\+ delay at most 21 \(the control periods of the run\), got 2 \+ 20",
    ):
        _reach(Spread(delay=20), p, measurement_delay=2, control_samples=21)  # fmt: skip
    with pytest.raises(ParameterError, match=r"^montecarlo\.delay: counts control periods"):
        _reach(Spread(delay=1), p)
    x0 = np.zeros(12)
    x0[2] = -0.5  # theta [rad]
    _reach(Spread(initial={"theta": FieldSpread(1.07)}), p, initial_state=x0)
    with pytest.raises(ParameterError, match=r"^montecarlo\.initial\.theta: the spread reaches "
                       r"a pitch of 1\.571 rad"):  # fmt: skip
        _reach(Spread(initial={"theta": FieldSpread(1.071)}), p, initial_state=x0)
    _reach(Spread(initial={"theta": FieldSpread(1.071)}), p, initial_state=x0, plant="euler")


def test_no_draw_reaches_beyond_the_reach_checked() -> None:
    ends = np.array([0.0, 1e-300, 0.5, 1.0 - 2**-53])  # Generator.random() lies in [0, 1)
    for spread in (FieldSpread(20.0), FieldSpread(20.0, "normal")):
        # To rounding: the normal's inverse ndtri(ndtr(-3)) is -3 - 4e-16, one ulp beyond.
        assert np.all(np.abs(spread.sample(ends)) <= np.nextafter(spread.reach, np.inf))
        assert np.abs(spread.sample(ends[:1]))[0] == pytest.approx(spread.reach, rel=1e-15)


def test_a_campaign_on_the_default_spreads_is_checked_before_it_starts(tmp_path: Path) -> None:
    # No [montecarlo] spreads: the file loads, and the campaign, whose default +-10 % on m and
    # b hovers up to 148.3 rad/s, is refused before it writes anything.
    path = tmp_path / "tight.toml"
    path.write_text(
        'name = "tight"\nduration = 1.0\n[vehicle]\npreset = "paper"\nomega_max = 145.0\n'
    )
    scenario = scenarios.load(path)
    with pytest.raises(ParameterError, match=r"\(m \+10 %, b -10 %\) cannot hover: .* 148\.3 "
                       r"rad/s, got 145 rad/s: .* \(the default spreads: the scenario gives "
                       r"no \[montecarlo\] spreads\)$"):  # fmt: skip
        montecarlo.run_campaign(scenario, tmp_path / "out", n=16)
    assert not (tmp_path / "out").exists()
    with pytest.raises(ParameterError, match="the default spreads"):
        montecarlo.replay(scenario, "smc-bs", 0)
