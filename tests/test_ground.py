"""The ground: a crash at the free fall's time and speed, a slow touch rests, no ground changes
nothing, batches equal their runs, and a scenario's ``[ground]`` is checked key by key."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pyarrow as pa
import pytest

import quadtrack as qt
from conftest import zero_law
from quadtrack import codes, montecarlo, scenarios
from quadtrack.errors import ParameterError, ScenarioError
from quadtrack.ground import Ground
from quadtrack.montecarlo_summary import summarize
from quadtrack.report.introduction import ground_sentence
from quadtrack.report.mismatch import STATUS_WORDS

DT = 1e-3
# No drag: the fall is g alone, so its time and speed have closed forms.
FRICTIONLESS = qt.QuadrotorParams.preset("paper", K1=0.0, K2=0.0, K3=0.0, K4=0.0, K5=0.0, K6=0.0)


def _at(z: float, dz: float = 0.0, dx: float = 0.0) -> np.ndarray:
    x0 = np.zeros(12)
    x0[6], x0[7], x0[9] = z, dz, dx
    return x0


def _fly(stepper: qt.Stepper, thrust: float, steps: int) -> None:
    """``steps`` integration steps of every vehicle at collective thrust ``thrust`` [N]."""
    command = np.zeros((stepper.n_vehicles, 4))
    command[:, 0] = thrust
    for _ in range(steps):
        stepper.step(command, 1)


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_a_free_fall_crashes_at_its_analytic_time_and_speed(plant: str) -> None:
    # Dropped from h with no thrust: z = h - g t^2 / 2, so it reaches the ground at
    # t = sqrt(2 h / g) at sqrt(2 g h). The run ends at its last state above the ground: within
    # one step before the touchdown, its speed within g dt below the touchdown's.
    h, g = 1.0, FRICTIONLESS.g
    s = qt.Stepper(1, params=FRICTIONLESS, plant=plant, dt=DT, initial_state=_at(h),
                   ground=Ground())  # fmt: skip
    _fly(s, 0.0, 600)
    assert s.status[0] == codes.CRASHED
    t_touch, v_touch = math.sqrt(2.0 * h / g), math.sqrt(2.0 * g * h)
    assert t_touch - DT <= s.time[0] <= t_touch
    assert s.state[0, 6] > 0.0
    assert v_touch - g * DT <= -s.state[0, 7] <= v_touch
    np.testing.assert_allclose(-s.state[0, 7], g * s.time[0], rtol=1e-12)  # no drag: v = g t


@pytest.mark.parametrize("control_period", [None, 0.01])
def test_simulate_ends_a_free_fall_as_a_crash_at_its_analytic_time(
    control_period: float | None,
) -> None:
    # The same drop through simulate's own loop, with the zero-input law, continuous and
    # sampled: its end at the last state above the ground, within one step of sqrt(2 h / g).
    h, g = 2.0, FRICTIONLESS.g
    r = qt.simulate(zero_law, params=FRICTIONLESS, initial_state=_at(h), duration=1.0,
                    control_period=control_period, ground=Ground())  # fmt: skip
    assert r.statuses() == [qt.Status.CRASHED]
    assert math.sqrt(2.0 * h / g) - DT <= r.t_end <= math.sqrt(2.0 * h / g)
    assert r.t[-1] == r.t_end and r.state[-1, 6] == r.final_state[6] > 0.0
    speed = math.sqrt(2.0 * g * h)
    assert f"at {-r.final_state[7]:.3g} m/s" in r.message() and speed - g * DT < -r.final_state[7]


@pytest.mark.parametrize("plant", ["euler", "rigid-body"])
def test_a_slow_touch_rests_on_the_ground_and_lifts_off_with_thrust(plant: str) -> None:
    # At 0.9 m g the vehicle sinks at 0.1 g: from 5 cm it touches at sqrt(2 0.1 g 0.05) =
    # 0.31 m/s, under the safe 0.5 m/s, and rests; from 20 cm at 0.63 m/s it crashes.
    p = FRICTIONLESS
    s = qt.Stepper(2, params=p, plant=plant, dt=DT, initial_state=np.stack([_at(0.05), _at(0.2)]),
                   ground=Ground(height=0.0, safe_speed=0.5))  # fmt: skip
    _fly(s, 0.9 * p.m * p.g, 1000)
    assert list(s.status) == [codes.RUNNING, codes.CRASHED]
    assert s.state[0, 6] == 0.0 and s.state[0, 7] == 0.0  # on the ground, still
    assert s.time[0] == pytest.approx(1.0)  # and its run goes on
    assert 0.2 - 0.5 * 0.1 * p.g * s.time[1] ** 2 > 0.0  # ended at its last state above
    _fly(s, 1.1 * p.m * p.g, 100)
    # Off the ground from rest at 0.1 g: z = 0.1 g t^2 / 2 (RK4 integrates it exactly).
    assert s.state[0, 6] == pytest.approx(0.5 * 0.1 * p.g * 0.1**2, rel=1e-9)


def test_a_touch_sliding_faster_than_the_safe_speed_crashes() -> None:
    # On the ground at 0.9 m g, the vehicle touches at every step; the speed that counts is
    # the velocity's length, so sliding at 1 m/s is a crash and at 0.3 m/s is not.
    p = FRICTIONLESS
    s = qt.Stepper(2, params=p, dt=DT, initial_state=np.stack([_at(0.0, dx=1.0), _at(0.0, dx=0.3)]),
                   ground=Ground())  # fmt: skip
    _fly(s, 0.9 * p.m * p.g, 200)
    assert list(s.status) == [codes.CRASHED, codes.RUNNING]
    assert s.time[0] == 0.0  # the first step's end state was below the ground, too fast
    assert s.state[1, 6] == 0.0 and s.state[1, 9] == 0.3  # sliding, frictionless
    assert s.state[1, 8] == pytest.approx(0.3 * 0.2)


def _scenario_i(ground: Ground | None) -> scenarios.Scenario:
    return dataclasses.replace(scenarios.load("I"), ground=ground)


def test_scenario_i_lqr_crashes_with_a_ground_and_says_when_and_how_fast() -> None:
    r = _scenario_i(Ground()).run("lqr")
    assert r.statuses() == [qt.Status.CRASHED]
    assert r.t_end == pytest.approx(1.118)
    speed = math.hypot(r.final_state[7], r.final_state[9], r.final_state[11])
    assert r.message().startswith(
        f"crashed into the ground after t = 1.118 s at {speed:.3g} m/s (safe: 0.5 m/s); its "
        "last state above the ground: phi="
    )
    assert 0.5 < speed < 1.0 and 0.0 < r.final_state[6] < 2.0 * speed * DT
    assert r.metadata["ground"] == {"height": 0.0, "safe_speed": 0.5}
    assert set(STATUS_WORDS) == set(qt.Status)  # every status has its words in the report


# Scenario I's LQR run at its deepest recorded point (t = 1.68 s), 1.6 mm below z = 0, as the
# engine computed it before it had a ground (float.hex of eq. (5)'s 12 states).
SCENARIO_I_LQR_AT_1_68 = (
    "-0x1.94762420af4b4p-4", "0x1.f30921310a67dp-4", "0x1.7bfbaaefd48f3p-5",
    "-0x1.3971613925145p-4", "0x1.34a35f8ae44a7p-5", "-0x1.860e7a2b1b694p-7",
    "-0x1.9df0004be2eb4p-10", "0x1.b9fb059798492p-16", "-0x1.1bd18044f19eep-6",
    "-0x1.8f688e4c3e12ap-4", "0x1.4ee2aef1201b6p-11", "-0x1.ef9c2091652e8p-3",
)  # fmt: skip


def test_no_ground_is_the_engine_without_one() -> None:
    off = _scenario_i(None).run("lqr")
    assert off.metadata["ground"] is None and off.statuses() == [qt.Status.COMPLETED]
    # Bit for bit on the machine that recorded them; the tolerance is another CPU's rounding
    # over 1,680 steps (numba compiles for the host: fused multiply-adds where it has them),
    # relative to the state's scale (0.1), far below the 1.6 mm a ground at z = 0 would move.
    before = [float.fromhex(v) for v in SCENARIO_I_LQR_AT_1_68]
    np.testing.assert_allclose(off.state[168], before, rtol=1e-12, atol=1e-13)
    # A ground the run never reaches changes no bit either.
    deep = _scenario_i(Ground(height=-10.0)).run("lqr")
    assert np.array_equal(deep.state, off.state) and np.array_equal(deep.inputs, off.inputs)


def test_a_batch_with_a_ground_equals_its_runs_one_by_one() -> None:
    # Scenario I's campaign draws: some crash, some complete; each run replayed alone ends as
    # it does in the batch, bit for bit.
    scenario = _scenario_i(Ground())
    batch, _ = montecarlo.simulate_runs(scenario, "lqr", 0, 0, range(16), 1)
    assert {qt.Status.CRASHED, qt.Status.COMPLETED} <= set(batch.statuses())
    for status in (codes.CRASHED, codes.COMPLETED):
        k = int(np.argmax(batch.status == status))
        alone, _ = montecarlo.replay(scenario, "lqr", k, seed=0)
        one = batch.run(k)
        assert alone.status == one.status == status and alone.t_end == one.t_end
        assert np.array_equal(alone.state, one.state)
        assert np.array_equal(alone.final_state, one.final_state)


def test_a_campaign_counts_a_crash_as_a_failure() -> None:
    scenario = _scenario_i(Ground())
    result, drawn = montecarlo.simulate_runs(scenario, "lqr", 0, 0, range(16), 1)
    starts = np.stack([x for _, x, _ in drawn])
    columns = montecarlo.metric_columns(result, starts, [p for p, _, _ in drawn])
    crashed = columns["status"] == "crashed"
    assert crashed.any() and not crashed.all()
    table = pa.table({"controller": ["lqr"] * 16, "case": ["nominal"] * 16,
                      "run": np.arange(16), **columns})  # fmt: skip
    entry = summarize(table)["lqr | nominal"]
    assert entry["status"]["crashed"] == int(crashed.sum())
    assert entry["success_rate"] <= 1.0 - crashed.mean()


def _parse(ground: str) -> scenarios.Scenario:
    return scenarios.parse(tomllib.loads(f'name = "t"\nduration = 1.0\n{ground}'), "t.toml")


def test_a_scenario_has_the_ground_unless_it_says_otherwise() -> None:
    assert _parse("").ground == Ground(0.0, 0.5)
    assert _parse("[ground]\nheight = -2.0\nsafe_speed = 0\n").ground == Ground(-2.0, 0.0)
    assert _parse("[ground]\nenabled = false\n").ground is None
    assert _parse("").timing()["ground"] == Ground()
    for name in ("I", "II", "III", "IV"):  # the paper's: its model has no ground
        assert scenarios.load(name).ground is None, name
    for name in ("figure8", "figure8-fast", "helix", "waypoints"):
        assert scenarios.load(name).ground == Ground(), name


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("[ground]\nsafe_speed = -0.5", "t.toml: ground.safe_speed: must be >= 0, got -0.5"),
        ('[ground]\nheight = "low"', "t.toml: ground.height: expected a number, got str 'low'"),
        ('[ground]\nenabled = "no"', "t.toml: ground.enabled: expected true or false, got str"),
        ("[ground]\nhieght = 1.0", "t.toml: ground.hieght: unknown key (did you mean 'height'?)"),
        ("ground = 0.0", "t.toml: ground: expected a table, got float 0.0"),
        ("[ground]\nheight = inf", "t.toml: ground.height: expected a finite number, got inf"),
    ],
)
def test_a_bad_ground_table_is_refused_in_one_line(table: str, message: str) -> None:
    with pytest.raises(ScenarioError) as error:
        _parse(table)
    assert str(error.value).startswith(message) and "\n" not in str(error.value)


def test_a_bad_ground_is_refused_in_one_line() -> None:
    with pytest.raises(ParameterError, match=r"^Ground.safe_speed must be >= 0, got -1.0$"):
        Ground(safe_speed=-1.0)
    with pytest.raises(ParameterError, match=r"^Ground.height must be finite, got nan$"):
        Ground(height=math.nan)
    with pytest.raises(TypeError, match=r"^ground must be a Ground or None \(no ground\), got"):
        qt.Stepper(1, ground=0.0)  # type: ignore[arg-type]


def test_the_report_says_what_the_papers_scenarios_fly_over() -> None:
    paper = {name: scenarios.load(name) for name in ("I", "II", "III", "IV")}
    assert ground_sentence(paper).startswith("The ground is off in all four scenarios, as in")
    paper["II"] = dataclasses.replace(paper["II"], ground=Ground(0.5, 0.25))
    assert ground_sentence(paper) == (
        "The ground is off in Scenario I, III, IV, as in the paper, whose model has none: a run "
        "may pass below z = 0 and fly on. Scenario II flies over the ground at z = 0.5 m: "
        "touching it faster than 0.25 m/s ends a run as crashed."
    )


def test_quadtrack_run_says_what_the_runs_fly_over(capsys: pytest.CaptureFixture[str]) -> None:
    from quadtrack.cli import main

    assert main(["run", "I", "--controllers", "smc-bs"]) == 0
    assert "no ground (the file turns it off)" in capsys.readouterr().out.splitlines()
    assert Ground(-1.0, 0.25).describe() == (
        "ground at z = -1 m; a touch faster than 0.25 m/s is a crash"
    )
