"""quadtrack compare: cells equal 'quadtrack run', resume, the shared tuning budget, ranks;
and what tune exposes per controller (LQR's weights log-uniform, the help's list)."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import pytest

from quadtrack import cli, compare, controllers, scenarios, tuning
from quadtrack.report import leaderboard

# Two short scenarios (position control off: PD has none), two controllers compiled for the
# other tests anyway.
CLIMB = """
name = "climb"
title = "climb 0 -> 1 m"
duration = 1.5
record_every = 10
controllers = ["pd"]
position_control = false
[[reference]]
channel = "z"
segments = [{ start = 0.0, target = 1.0 }]
"""
TILT = """
name = "tilt"
title = "level from a tilt"
duration = 1.5
record_every = 10
controllers = ["pd"]
position_control = false
[initial]
phi = 0.3
theta = -0.2
[[cases]]
name = "calm"
[[cases]]
name = "gusty"
disturbance = { bias = { z = 0.5 } }
"""
TWO = "pd,smc-bs"


@pytest.fixture
def files(tmp_path: Path) -> list[Path]:
    out = []
    for name, text in (("climb", CLIMB), ("tilt", TILT)):
        path = tmp_path / f"{name}.toml"
        path.write_text(text, encoding="utf-8")
        out.append(path)
    return out


def _compare(files: list[Path], out: Path, *extra: str) -> dict[str, Any]:
    argv = ["compare", "--scenarios", ",".join(map(str, files)), "--controllers", TWO,
            "--out", str(out), "--json", *extra]  # fmt: skip
    assert cli.main(argv) == 0
    return dict(json.loads((out / "leaderboard.json").read_text(encoding="utf-8")))


def test_cells_hold_the_metrics_quadtrack_run_prints(
    files: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    board = _compare(files, tmp_path / "cmp")
    capsys.readouterr()
    cells = {(c["scenario"], c["case"], c["controller"]): c for c in board["cells"]}
    assert len(cells) == 2 * 3  # two controllers x (one case + two cases)
    for path in files:
        scenario = scenarios.load(path)
        for name in TWO.split(","):
            text = path.read_text(encoding="utf-8").replace('["pd"]', f'["{name}"]')
            single = path.with_name(f"{path.stem}-{name}.toml")
            single.write_text(text, encoding="utf-8")
            assert cli.main(["run", str(single), "--json"]) == 0
            printed = json.loads(capsys.readouterr().out)
            for case in scenario.cases:
                run = printed[scenarios.run_label(name, case.name)]
                cell = cells[(scenario.name, case.name, name)]
                file = compare.cell_path(tmp_path / "cmp", "default", scenario.name, case.name,
                                         name)  # fmt: skip
                stored = json.loads(file.read_text(encoding="utf-8"))
                assert stored["message"] == run["status"]
                assert stored["signals"] == run["metrics"]
                moved = [m for m in run["metrics"].values() if m.get("moved", True)]
                times = [m["settling_time_s"] for m in moved]
                expect = math.inf if None in times else max(times)
                got = cell["values"]["settling_s"]
                assert (math.inf if got == "inf" else got) == expect
                assert cell["values"]["overshoot_pct"] == max(m["overshoot_pct"] for m in moved)
    for suffix in ("md", "csv", "html", "json"):
        assert (tmp_path / "cmp" / f"leaderboard.{suffix}").stat().st_size > 0
    assert (tmp_path / "cmp" / "ranks.png").stat().st_size > 10_000
    csv_rows = (tmp_path / "cmp" / "leaderboard.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + 6
    # Ranks per metric, per table, from the values as printed (3 significant figures, 0 below
    # the 1e-3 % resolution): the smaller overshoot ranks 1, the other 2; equal ones tie.
    tables: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for c in board["cells"]:
        tables.setdefault((c["scenario"], c["case"]), []).append(c)
        assert c["ranks"]["tracking_rms_m"] is None  # no path: no rank
    assert len(tables) == 3
    for pair in tables.values():
        shown = [float(f"{v:.3g}") if v >= 1e-3 else 0.0
                 for v in (c["values"]["overshoot_pct"] for c in pair)]  # fmt: skip
        ranks = [c["ranks"]["overshoot_pct"] for c in pair]
        done = [c["success"] for c in pair]
        assert any(done)  # SMC-BS settles every one of these
        if done[0] != done[1]:  # the task first, whatever the values
            assert ranks == [1, 2] if done[0] else ranks == [2, 1]
        elif shown[0] == shown[1]:
            assert ranks == [None, None] and all("overshoot_pct" in c["ties"] for c in pair)
        else:
            better = int(shown[1] < shown[0])
            assert ranks[better] == 1 and ranks[1 - better] == 2


def test_a_rerun_computes_only_the_missing_and_the_changed_cells(
    files: list[Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "cmp"
    first = _compare(files, out)
    missing = compare.cell_path(out, "default", "tilt", "gusty", "smc-bs")
    missing.unlink()
    stale = compare.cell_path(out, "default", "climb", "nominal", "pd")
    data = json.loads(stale.read_text(encoding="utf-8"))
    data["identity"]["gains"]["kp_z"] = 99.0  # as if computed with other gains
    stale.write_text(json.dumps(data), encoding="utf-8")
    computed: list[tuple[str, int, str]] = []
    real = compare._cell

    def counting(scenario: Any, case: int, controller: str, gains: Any) -> Any:
        computed.append((scenario.name, case, controller))
        return real(scenario, case, controller, gains)

    monkeypatch.setattr(compare, "_cell", counting)
    again = _compare(files, out)
    assert sorted(computed) == [("climb", 0, "pd"), ("tilt", 1, "smc-bs")]
    assert again["cells_run"] == 2 and again["cells_reused"] == 4
    assert [c["values"] for c in again["cells"]] == [c["values"] for c in first["cells"]]
    assert not list(out.rglob(".*.tmp"))  # atomic writes leave no temporaries


def test_tuned_cells_use_one_budget_for_every_controller(files: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    argv = ("--tuned", "--trials-per-dimension", "1", "--seed", "5")
    board = _compare(files[:1], out, *argv)
    budget = board["tuning_budget"]
    assert budget["trials_per_dimension"] == 1 and budget["seed"] == 5
    assert budget["sampler"] == "tpe" and budget["objective"] == "settling+overshoot"
    assert set(board["tuning"]) == {"climb | pd", "climb | smc-bs"}
    scenario = scenarios.load(files[0])
    for key, entry in board["tuning"].items():
        name = key.split(" | ")[1]
        dimensions = len(tuning.search_space(scenario, name))
        assert entry["dimensions"] == dimensions and entry["trials"] == dimensions
        assert entry["identity"]["budget"] == budget
        # The recorded best value is the objective of the best gains, flown again.
        again = dataclasses.replace(scenario, gains={name: entry["gains"]}).run(name)
        value, _ = tuning.objective_value(again, scenario, name, entry["objective"], ())
        assert value == pytest.approx(entry["best_value"], rel=1e-12)
    kinds = {(c["kind"], c["controller"]) for c in board["cells"]}
    assert kinds == {(k, c) for k in ("default", "tuned") for c in TWO.split(",")}
    tuned = compare.cell_path(out, "tuned", "climb", "nominal", "pd")
    gains = json.loads(tuned.read_text(encoding="utf-8"))["identity"]["gains"]
    assert {k: gains[k] for k in board["tuning"]["climb | pd"]["gains"]} == (
        board["tuning"]["climb | pd"]["gains"]
    )
    md = (out / "leaderboard.md").read_text(encoding="utf-8")
    assert "| climb / pd | 4 | 4 | 5 |" in md  # gains searched, trials, seed per controller
    # The same command again reads the studies' outcome back instead of tuning again.
    assert _compare(files[:1], out, *argv)["cells_run"] == 0


def test_ranks_share_ties_and_skip_cells_without_a_value() -> None:
    got = leaderboard.rank({"a": 1.0, "b": None, "c": math.inf, "d": 1.0004, "e": 0.5})
    assert got == {"a": 2, "b": None, "c": 4, "d": 2, "e": 1}
    assert leaderboard.rank({"a": 90.0, "b": 100.0}, higher_is_better=True) == {"a": 2, "b": 1}
    # Below a metric's resolution a value counts as 0: per unit, not one threshold for all.
    assert leaderboard.rank({"a": 1e-9, "b": 3e-8}) == {"a": 1, "b": 1}
    assert leaderboard.rank({"a": 1e-9, "b": 3e-8}, resolution=1e-9) == {"a": 1, "b": 2}
    assert leaderboard.rank({"a": 2.0004, "b": 2.0}, resolution=1e-3) == {"a": 1, "b": 1}


def test_a_cell_that_failed_the_task_ranks_after_every_cell_that_did_it() -> None:
    values = {"good": 5.0, "better": 3.0, "failed": 0.1, "crashed": None, "lazy": 9.0}
    done = {"good": True, "better": True, "failed": False, "crashed": False, "lazy": False}
    got = leaderboard.rank(values, succeeded=done)
    assert got == {"better": 1, "good": 2, "failed": 3, "lazy": 4, "crashed": 5}
    # Higher is better: the order inside each group turns, the groups do not.
    got = leaderboard.rank(values, higher_is_better=True, succeeded=done)
    assert got == {"good": 1, "better": 2, "lazy": 3, "failed": 4, "crashed": 5}
    # A metric no cell has ranks nobody, even the cell that ended early.
    assert leaderboard.rank({"a": None, "b": None}, succeeded={"a": True, "b": False}) == {
        "a": None,
        "b": None,
    }


PD_ONLY_XY = """
name = "sidestep"
title = "a 0.5 m step in x"
duration = 1.0
record_every = 10
controllers = ["pd"]
[[reference]]
channel = "x"
segments = [{ start = 0.0, target = 0.5 }]
"""


def test_a_controller_without_the_loop_a_scenario_commands_is_not_applicable(
    tmp_path: Path,
) -> None:
    path = tmp_path / "sidestep.toml"
    path.write_text(PD_ONLY_XY, encoding="utf-8")
    scenario = scenarios.load(path)
    assert compare.applicability(scenario, "smc-bs") is None
    assert "pd does not control x" in str(compare.applicability(scenario, "pd"))
    found = compare.compare([scenario], tmp_path / "cmp", controllers_=("pd", "smc-bs"))
    by_name = {c["controller"]: c for c in found.cells}
    assert by_name["pd"]["status"] == compare.NOT_APPLICABLE
    assert not (tmp_path / "cmp" / "cells" / "default" / "sidestep" / "nominal.pd.json").exists()
    rows = {r["controller"]: r for r in leaderboard.rows(found)}
    assert all(v is None for v in rows["pd"]["ranks"].values())
    assert leaderboard.first_places(list(rows.values()), "default")["pd"] == dict.fromkeys(
        compare.METRIC_KEYS, 0
    )
    leaderboard.write(found)
    md = (tmp_path / "cmp" / "leaderboard.md").read_text(encoding="utf-8")
    assert "| pd | not applicable: pd does not control x, which the scenario commands" in md


def test_a_controller_that_does_not_settle_holds_no_first_place(
    files: list[Path], tmp_path: Path
) -> None:
    # The climb is 1.5 s: PD with a tenth of its altitude stiffness does not settle in it,
    # and it also uses less thrust than SMC-BS, which does settle.
    slow = files[0].read_text(encoding="utf-8") + "[gains.pd]\nkp_z = 0.4\nkd_z = 1.3\n"
    path = tmp_path / "slow.toml"
    path.write_text(slow.replace('name = "climb"', 'name = "slow"'), encoding="utf-8")
    found = compare.compare([scenarios.load(path)], tmp_path / "cmp", controllers_=("pd", "smc-bs"))
    rows = {r["controller"]: r for r in leaderboard.rows(found)}
    pd, smc = rows["pd"], rows["smc-bs"]
    assert pd["status"] == "completed" and not pd["success"] and "not settled: z" in pd["failure"]
    assert smc["success"]
    assert pd["values"]["effort_u1"] < smc["values"]["effort_u1"]  # better, yet ranked after
    for key in compare.METRIC_KEYS:
        if smc["ranks"][key] is not None:
            assert pd["ranks"][key] == 2 and smc["ranks"][key] == 1, key
    places = leaderboard.first_places(list(rows.values()), "default")
    assert sum(places["pd"].values()) == 0 and places["smc-bs"]["effort_u1"] == 1


def test_a_cell_that_does_not_complete_keeps_its_row_and_ranks_last(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # PD with an attitude gain far too high for a 0.01 s step diverges.
    text = TILT.replace("duration = 1.5", "duration = 1.0\ndt = 0.01") + (
        "\n[gains.pd]\nkp_att = 40000.0\nkd_att = 4000.0\n"
    )
    path = tmp_path / "wild.toml"
    path.write_text(text, encoding="utf-8")
    found = compare.compare([scenarios.load(path)], tmp_path / "cmp", controllers_=("pd", "smc-bs"))
    rows = leaderboard.rows(found)
    pd_row = next(r for r in rows if r["controller"] == "pd")
    smc_row = next(r for r in rows if r["controller"] == "smc-bs")
    assert pd_row["status"] != "completed" and not pd_row["success"]
    assert all(v is None for v in pd_row["values"].values())
    ranked = [k for k, v in smc_row["ranks"].items() if v is not None]
    assert ranked and all(smc_row["ranks"][k] == 1 and pd_row["ranks"][k] == 2 for k in ranked)
    leaderboard.write(found)
    md = (tmp_path / "cmp" / "leaderboard.md").read_text(encoding="utf-8")
    shown = pd_row["message"].split(" (")[0]
    assert shown.startswith(pd_row["status"].split("_")[0])
    line = next(ln for ln in md.splitlines() if ln.startswith(f"| pd | {shown} |"))
    assert line.count("— (2)") == len([m for m in compare.METRICS if m.key in ranked])


def test_lqr_weights_are_sampled_log_uniform(tmp_path: Path) -> None:
    scenario = dataclasses.replace(scenarios.load("I"), duration=0.5)
    tuning.tune(scenario, "lqr", tmp_path, trials=6, seed=1)
    study = optuna.load_study(study_name=None, storage=f"sqlite:///{tmp_path / 'study.db'}")
    defaults = controllers.LQRGains()
    ratios = []
    for trial in study.trials[1:]:  # trial 0: the enqueued defaults
        for i, weight in enumerate(defaults.q):
            assert trial.distributions[f"q[{i}]"].log
            ratios.append(trial.params[f"q[{i}]"] / weight)
    logs = np.log10(ratios)
    assert logs.max() - logs.min() > 1.5  # over decades: within /16 .. x16
    # Log-uniform about the default: about half below it (uniform on [d/16, 16 d]: 6 %).
    assert 0.25 < np.mean(logs < 0) < 0.75


def test_tune_help_lists_every_controllers_gains(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["tune", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in controllers.REGISTRY:
        assert f"{name}:" in text
        for key in tuning.gain_space(name):
            assert key.split("[")[0] in text, (name, key)
    assert "q[0..11], r[0..3]" in text and "r_literal" not in text
    assert "ki_yaw in [0, 4] (uniform; 0 = off)" in text  # off by default, yet searched


def test_every_gain_field_is_searched_or_a_named_guard() -> None:
    fields_anywhere = set()
    for name, entry in controllers.REGISTRY.items():
        assert entry.gains is not None, name  # every built-in controller has gains
        searched = {key.split("[")[0] for key in tuning.gain_space(name)}
        for f in dataclasses.fields(entry.gains):
            fields_anywhere.add(f.name)
            named = (
                f.name in tuning.GUARDS
                or f.name in tuning.VARIANT_ONLY
                or f.metadata.get("tune", True) is False
            )
            assert (f.name in searched) != named, (name, f.name)  # exactly one of the two
    assert fields_anywhere >= tuning.GUARDS  # no guard names a field nobody has


def test_an_option_that_is_off_at_zero_is_searched_from_zero(tmp_path: Path) -> None:
    space = tuning.gain_space("smc-bs")
    assert space["integral_z"] == (0.0, 4.0) and space["integral_xy"] == (0.0, 2.0)
    scenario = dataclasses.replace(scenarios.load("I"), duration=0.5)
    tuning.tune(scenario, "smc-bs", tmp_path, trials=4, seed=2)
    study = optuna.load_study(study_name=None, storage=f"sqlite:///{tmp_path / 'study.db'}")
    assert study.trials[0].params["integral_z"] == 0.0  # the defaults, enqueued: off
    drawn = [t.params["integral_z"] for t in study.trials[1:]]
    assert not study.trials[1].distributions["integral_z"].log and max(drawn) > 0.0


def test_gain_space_follows_the_dataclass_field_metadata(monkeypatch: pytest.MonkeyPatch) -> None:
    @dataclasses.dataclass(frozen=True)
    class Gains:
        k: float = 2.0
        exponent: float = dataclasses.field(default=1.5, metadata={"tune": (1.05, 1.95)})
        mode_gain: float = dataclasses.field(default=3.0, metadata={"tune": False})
        order: int = 3

    monkeypatch.setitem(controllers.REGISTRY, "fake", controllers.Entry("fake", object, Gains))
    assert tuning.gain_space("fake") == {"k": (0.5, 8.0), "exponent": (1.05, 1.95)}
    assert "fake: k (each default /4 .. x4); exponent in [1.05, 1.95]" in tuning.describe_spaces()


@pytest.mark.parametrize(
    ("argv", "absent"),
    [(["--help"], {"numpy", "numba"}), (["compare", "--help"], {"numpy", "numba"}),
     (["tune", "--help"], {"numba", "optuna", "matplotlib"})],
)  # fmt: skip
def test_help_stays_light(argv: list[str], absent: set[str]) -> None:
    probe = (
        f"import quadtrack.cli as c, sys, json\ntry:\n    c.main({argv!r})\n"
        "except SystemExit:\n    pass\nprint(json.dumps(sorted(sys.modules)))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=120)  # fmt: skip
    assert not set(json.loads(done.stdout.strip().splitlines()[-1])) & absent


def test_montecarlo_cells_report_the_campaign_success_rate_and_p95(
    files: list[Path], tmp_path: Path
) -> None:
    from quadtrack import montecarlo

    longer = tmp_path / "longer.toml"  # long enough for z to settle at the nominal vehicle
    longer.write_text(CLIMB.replace("duration = 1.5", "duration = 4.0"), encoding="utf-8")
    board = _compare([longer], tmp_path / "cmp", "--montecarlo", "12")
    assert board["montecarlo_runs"] == 12
    scenario = scenarios.load(longer)
    for name in TWO.split(","):
        alone = montecarlo.run_campaign(
            scenario, tmp_path / f"mc-{name}", n=12, controllers=(name,)
        )
        expect = alone.summary[scenarios.run_label(name, "nominal")]
        cell = next(c for c in board["cells"] if c["controller"] == name)
        assert cell["values"]["mc_success_pct"] == pytest.approx(100 * expect["success_rate"])
        # z is the one signal that moves: the cell's settling time is z's, and its 95th
        # percentile is "not settled" when more than 5 % of the runs miss the band (PD has no
        # integral action: a perturbed mass leaves z off), else within z's spread.
        p95 = cell["values"]["mc_settling_p95_s"]
        if expect["success_rate"] < 0.95:
            assert p95 == "inf"
        else:
            z = expect["metrics"]["z_settling_time_s"]
            assert z["median"] <= p95 <= z["max"]
        assert cell["ranks"]["mc_success_pct"] in (1, 2)


def test_a_controller_with_nothing_to_tune_runs_its_defaults_in_the_tuned_table(
    files: list[Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = tuning.search_space

    def nothing_for_pd(scenario: Any, controller: str) -> Any:
        if controller == "pd":
            raise tuning.ConfigurationError("pd has no scalar gains to tune")
        return real(scenario, controller)

    monkeypatch.setattr(tuning, "search_space", nothing_for_pd)
    board = _compare(files[:1], tmp_path / "cmp", "--tuned", "--trials-per-dimension", "1")
    assert board["tuning"]["climb | pd"]["trials"] == 0
    scenario = scenarios.load(files[0])
    assert board["tuning"]["climb | smc-bs"]["trials"] == len(real(scenario, "smc-bs"))
    pd = {c["kind"]: c["values"] for c in board["cells"] if c["controller"] == "pd"}
    assert pd["tuned"] == pd["default"]


HELIX = """
name = "short-helix"
title = "a short helix"
duration = 3.0
record_every = 10
controllers = ["CTRL"]
[initial]
z = 1.0
[path]
type = "helix"
radius = 1.0
angular_rate = 0.5
climb_rate = 0.1
center = [-1.0, 0.0, 1.0]
[tracking]
transient = 1.0
tolerance = 0.05
"""


def test_a_path_scenario_has_the_tracking_metrics_quadtrack_run_prints(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "helix.toml"
    path.write_text(HELIX.replace('["CTRL"]', '["smc-bs"]'), encoding="utf-8")
    board = _compare([path], tmp_path / "cmp")
    capsys.readouterr()
    for name in TWO.split(","):
        single = tmp_path / f"helix-{name}.toml"
        single.write_text(HELIX.replace("CTRL", name), encoding="utf-8")
        assert cli.main(["run", str(single), "--json"]) == 0
        run = json.loads(capsys.readouterr().out)[scenarios.run_label(name, "nominal")]
        file = compare.cell_path(tmp_path / "cmp", "default", "short-helix", "nominal", name)
        cell = next(c for c in board["cells"] if c["controller"] == name)
        if name == "pd":  # no x/y loop: not applicable to a path, not run
            assert cell["status"] == compare.NOT_APPLICABLE and not file.exists()
            continue
        stored = json.loads(file.read_text(encoding="utf-8"))
        assert stored["message"] == run["status"] and "tracking" in run
        assert stored["tracking"] == run["tracking"] and stored["signals"] is None
        values = cell["values"]
        assert values["tracking_rms_m"] == run["tracking"]["rms_position_error_m"]
        assert values["tracking_max_m"] == run["tracking"]["max_position_error_m"]
        assert values["settling_s"] is None and values["overshoot_pct"] is None
    assert board["scenarios"][0]["tracking"] is True


@pytest.mark.slow
def test_sigkill_midway_then_rerun_keeps_every_finished_cell(tmp_path: Path) -> None:
    import time

    paths = []
    for k in range(6):  # 20 s runs, enough cells: the kill lands between two of them
        path = tmp_path / f"s{k}.toml"
        path.write_text(CLIMB.replace('"climb"', f'"s{k}"').replace("1.5", "20.0"), "utf-8")
        paths.append(path)
    # The loops compiled here first, without a deadline (see the tuning's kill test).
    compare.compare([scenarios.load(paths[0])], tmp_path / "warm", controllers_=("pd", "smc-bs"))
    out = tmp_path / "cmp"
    names = ",".join(map(str, paths))
    argv = [sys.executable, "-m", "quadtrack.cli", "compare", "--scenarios", names,
            "--controllers", TWO, "--out", str(out), "--json"]  # fmt: skip
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=stderr)
    deadline = time.monotonic() + 120
    cells = out.glob("cells/*/*/*.json")
    while time.monotonic() < deadline and len(list(cells)) < 3 and proc.poll() is None:
        time.sleep(0.05)
        cells = out.glob("cells/*/*/*.json")
    proc.kill()  # SIGKILL; nothing if it has already exited
    proc.wait()
    before = {p: p.read_bytes() for p in out.glob("cells/*/*/*.json")}
    assert 3 <= len(before) < 12, f"the kill must land midway; the child said:\n{log.read_text()}"
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    board = json.loads(done.stdout)
    assert board["cells_reused"] == len(before) and board["cells_run"] == 12 - len(before)
    assert all(p.read_bytes() == data for p, data in before.items())


def test_montecarlo_on_a_path_reports_the_campaign_success_and_the_rms_p95(
    tmp_path: Path,
) -> None:
    from quadtrack import montecarlo

    path = tmp_path / "helix.toml"
    path.write_text(HELIX.replace("CTRL", "smc-bs"), encoding="utf-8")
    scenario = scenarios.load(path)
    found = compare.compare([scenario], tmp_path / "cmp", controllers_=("smc-bs",), montecarlo=6)
    cell = found.cells[0]
    alone = montecarlo.run_campaign(scenario, tmp_path / "mc", n=6, controllers=("smc-bs",))
    expect = alone.summary[scenarios.run_label("smc-bs", "nominal")]
    assert cell["montecarlo"]["success_rate"] == expect["success_rate"]
    assert cell["values"]["mc_settling_p95_s"] is None
    # The 95th percentile of the six runs' RMS errors, an observed value (inverted CDF).
    rows = montecarlo.read_rows(tmp_path / "mc")
    rms = rows.column("tracking_rms_position_error_m").to_numpy(zero_copy_only=False)
    assert expect["status"]["completed"] == 6 and np.isfinite(rms.astype(float)).all()
    p95 = compare.number(cell["values"]["mc_tracking_p95_m"])
    assert p95 == float(np.sort(rms.astype(float))[math.ceil(0.95 * 6) - 1])
