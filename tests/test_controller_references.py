"""A user's own controller, named by a reference, in every command (docs/controllers.md).

A scenario's ``controllers`` (and ``--controllers``) take ``path/to/file.py:ATTRIBUTE`` and
``package.module:ATTRIBUTE`` beside the built-in names. Each kind of reference (a compiled law,
a Python controller class with a gains dataclass, a factory, a module's class) must fly exactly
the controller the same code builds by hand, with the file's gains and options, and be ranked,
tuned and replayed in a worker process as a built-in one is.
"""

from __future__ import annotations

import json
import pickle
import textwrap
from pathlib import Path

import numpy as np
import pytest

import quadtrack as qt
from quadtrack import cli, compare, controllers, scenarios, tuning
from quadtrack.controllers.vectorized import NumpyPD
from quadtrack.errors import ConfigurationError, ScenarioError

LAWS = """
from dataclasses import dataclass, field

import numpy as np
from numba import njit

MASS = 0.23  # [kg]: the paper's vehicle, which the scenario flies


@njit
def altitude_hold(t, x, ref, gains, memory):
    u1 = MASS * (9.81 + 4.0 * (ref[9] - x[6]) + 4.0 * (ref[10] - x[7]))
    z = (0.0,) * 12
    return (u1, -0.05 * x[0] - 0.01 * x[1], -0.05 * x[2] - 0.01 * x[3], -0.01 * x[5], 0.0, 0.0), z


@dataclass(frozen=True)
class HoldGains:
    kp: float = 4.0
    kd: float = 4.0


@dataclass
class AltitudeHold:
    gains: HoldGains = field(default_factory=HoldGains)
    sample_rate: float = 100.0
    name: str = "altitude-hold"

    def start(self, params, n_runs):
        self.m, self.g = params.m, params.g

    def __call__(self, t, x, ref):
        k = self.gains
        u = np.zeros((len(x), 4))
        u[:, 0] = self.m * (self.g + k.kp * (ref[9] - x[:, 6]) + k.kd * (ref[10] - x[:, 7]))
        u[:, 1:] = -0.05 * x[:, [0, 2, 4]] - 0.01 * x[:, [1, 3, 5]]
        return u


def slow_hold():
    return AltitudeHold(sample_rate=25.0, name="slow-hold")
"""

SCENARIO = """
name = "hold"
duration = 2.0
dt = 0.001
record_every = 10
controllers = ["laws.py:AltitudeHold", "laws.py:altitude_hold", "laws.py:slow_hold", "pd"]

[initial]
z = -0.5

[[reference]]
channel = "z"
initial = 0.0

[gains.altitude-hold]
kp = 6.0

[options.altitude-hold]
sample_rate = 50.0
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the user's controllers and a scenario naming them."""
    path = tmp_path_factory.mktemp("user")
    (path / "laws.py").write_text(textwrap.dedent(LAWS), encoding="utf-8")
    (path / "hold.toml").write_text(SCENARIO, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def scenario(folder: Path) -> scenarios.Scenario:
    return scenarios.load(folder / "hold.toml")


def _arguments(scenario: scenarios.Scenario) -> dict[str, object]:
    return {"params": scenario.params, "initial_state": scenario.initial_state,
            "reference": scenario.reference, **scenario.timing()}  # fmt: skip


def test_references_are_named_by_the_controllers_own_names(scenario: scenarios.Scenario) -> None:
    assert scenario.controllers == ("altitude-hold", "altitude_hold", "slow-hold", "pd")
    assert set(scenario.custom) == {"altitude-hold", "altitude_hold", "slow-hold"}
    assert scenario.entry("altitude-hold").python and not scenario.entry("altitude_hold").python


def test_a_python_class_flies_with_the_files_gains_and_options(
    scenario: scenarios.Scenario,
) -> None:
    ran = scenario.run("altitude-hold")
    cls = type(scenario.controller("altitude-hold"))
    by_hand = cls(gains=type(cls().gains)(kp=6.0), sample_rate=50.0)
    direct = qt.simulate(by_hand, **_arguments(scenario))  # type: ignore[arg-type]
    np.testing.assert_array_equal(ran.state, direct.state)
    np.testing.assert_array_equal(ran.inputs, direct.inputs)
    assert ran.metadata["sample_rate"] == 50.0
    # The file's kp differs from the default: a run at the default gains is another run.
    default = qt.simulate(cls(sample_rate=50.0), **_arguments(scenario))  # type: ignore[arg-type]
    assert np.max(np.abs(default.state - ran.state)) > 1e-3


def test_a_compiled_law_flies_as_simulate_flies_it(scenario: scenarios.Scenario) -> None:
    assert scenario.params.m == 0.23  # the law's MASS
    ran = scenario.run("altitude_hold")
    law = scenario.controller("altitude_hold").law  # type: ignore[attr-defined]
    direct = qt.simulate(law, **_arguments(scenario))  # type: ignore[arg-type]
    np.testing.assert_array_equal(ran.state, direct.state)
    assert ran.statuses() == [qt.Status.COMPLETED]
    assert abs(ran.state[-1, 6]) < 0.05  # it did climb to the reference


def test_a_factory_is_called_for_its_controller(scenario: scenarios.Scenario) -> None:
    made = scenario.controller("slow-hold")
    assert (made.name, made.sample_rate) == ("slow-hold", 25.0)  # type: ignore[attr-defined]


def test_a_module_reference_equals_the_class_itself() -> None:
    i = scenarios.load("I")
    adopted, names = i.adopting(["quadtrack.controllers.vectorized:NumpyPD"])
    assert names == ("numpy-pd",)
    ran = adopted.run("numpy-pd")
    direct = qt.simulate(NumpyPD(), **_arguments(i))  # type: ignore[arg-type]
    np.testing.assert_array_equal(ran.state, direct.state)


def test_run_prints_every_controller_and_the_python_ones_compute_time(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["run", str(folder / "hold.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {f"{n} | nominal" for n in ("altitude-hold", "altitude_hold",
                                                      "slow-hold", "pd")}  # fmt: skip
    compute = report["altitude-hold | nominal"]["compute"]
    assert compute["calls"] == 101 and compute["period_s"] == 0.02  # 2 s at 50 Hz, and the end
    assert 0.0 < compute["median_s"] <= compute["p99_s"] <= compute["max_s"]
    assert "compute" not in report["pd | nominal"]


def test_controllers_from_the_working_directory(
    folder: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(folder)
    argv = ["run", "I", "--controllers", "laws.py:slow_hold,lqr", "--json"]
    assert cli.main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert list(report) == ["slow-hold | nominal", "lqr | nominal"]


def test_compare_ranks_them_beside_the_built_in_ones(
    scenario: scenarios.Scenario, tmp_path: Path
) -> None:
    found = compare.compare([scenario], tmp_path, controllers_=("altitude-hold", "pd"))
    cells = {c["controller"]: c for c in found.cells}
    assert set(cells) == {"altitude-hold", "pd"}
    assert cells["altitude-hold"]["identity"]["gains"] == {"kp": 6.0, "kd": 4.0}
    values = cells["altitude-hold"]["values"]
    assert values["compute_median_ms"] > 0.0 and values["compute_max_pct"] > 0.0
    assert cells["pd"]["values"]["compute_median_ms"] is None
    from quadtrack.report import ranking

    rows = {r["controller"]: r for r in ranking.rows(found)}
    assert rows["altitude-hold"]["ranks"]["settling_s"] in (1, 2)
    assert rows["altitude-hold"]["ranks"]["compute_median_ms"] is None  # shown, never ranked


def test_their_gains_are_tunable(scenario: scenarios.Scenario) -> None:
    space = tuning.search_space(scenario, "altitude-hold")
    assert space == {"kp": (6.0 / 4, 6.0 * 4), "kd": (1.0, 16.0)}
    with pytest.raises(ConfigurationError, match="no scalar gains to tune"):
        tuning.search_space(scenario, "altitude_hold")  # a law keeps its own constants


def test_an_entry_is_found_again_in_a_worker_process(scenario: scenarios.Scenario) -> None:
    entry = scenario.entry("altitude-hold")
    again = pickle.loads(pickle.dumps(entry))
    assert again.reference == entry.reference and again.options == entry.options
    assert again.make({"kp": 2.0}).gains.kp == 2.0


def test_the_mpcs_take_options_and_weights_from_a_file(tmp_path: Path) -> None:
    text = SCENARIO.split("controllers")[0] + textwrap.dedent("""
        controllers = ["mpc"]

        [[reference]]
        channel = "z"
        initial = 0.0

        [gains.mpc]
        q = [2.0, 1, 2, 1, 2, 1, 2, 1, 2, 1, 2, 1]

        [options.mpc]
        horizon = 8
        """)
    path = tmp_path / "mpc.toml"
    path.write_text(text, encoding="utf-8")
    made = scenarios.load(path).controller("mpc")
    assert made.options.horizon == 8  # type: ignore[attr-defined]
    assert made.options.weights.q[:2] == (2.0, 1.0)  # type: ignore[attr-defined]
    path.write_text(text.replace("horizon = 8", "horizon = 0"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"options\.mpc\.horizon: must be an integer >= 1"):
        scenarios.load(path)


def test_every_registered_controller_builds_by_name() -> None:
    for name, entry in controllers.REGISTRY.items():
        made = controllers.make(name)
        assert made.name == name and entry.name == name


def test_where_a_python_controller_cannot_fly_it_is_listed_not_run() -> None:
    """Scenario IV's disturbance acts only in the compiled loop: a Python controller there is
    not applicable (one line why), a compiled law is."""
    iv = scenarios.load("IV")
    assert any(c.disturbance is not None for c in iv.cases)
    reason = compare.applicability(iv, "mpc")
    assert reason is not None and "disturbances" in reason and "Python" in reason
    assert compare.applicability(iv, "lqr") is None
    assert compare.applicability(scenarios.load("I"), "mpc") is None
