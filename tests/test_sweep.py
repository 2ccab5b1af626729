"""quadtrack sweep: its axes, cells equal to 'quadtrack run' of the file with the key set,
resume, the line figure (one line per controller in its style colour), studies, progress."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from quadtrack import cli, compare, scenarios, sweep
from quadtrack.cli import sweep as sweep_cli
from quadtrack.report import style
from quadtrack.sweep import studies

# A short figure-8 (4 s, 1 s of transient) with sampled control, so measurement_delay applies.
FILE = """name = "short-eight"
duration = 4.0
dt = 0.002
record_every = 5
control_period = 0.01
controllers = ["smc-bs", "lqr"]

[initial]
z = 1.0

[path]
type = "lemniscate"
length = 4.0
width = 2.0
period = 18.0
center = [0.0, 0.0, 1.0]

[tracking]
transient = 1.0
tolerance = 0.05
"""


def _main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        code = cli.main(argv)
    except SystemExit as exit_:
        code = int(exit_.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def scenario_file(tmp_path: Path) -> Path:
    path = tmp_path / "eight.toml"
    path.write_text(FILE, encoding="utf-8")
    return path


def _sweep(file: Path, out: Path, capsys: Any, *sets: str, extra: tuple[str, ...] = ()) -> Any:
    argv = ["sweep", str(file), *(a for s in sets for a in ("--set", s)), "--out", str(out),
            "--json", *extra]  # fmt: skip
    code, printed, err = _main(argv, capsys)
    assert code == 0, err
    return json.loads(printed)


# --- axes --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "values"),
    [
        ("path.period=18,9", (18, 9)),  # TOML integers stay integers
        ("duration=1.5,2", (1.5, 2)),
        ("measurement_delay=0:3:1", (0, 1, 2, 3)),  # STOP included
        ("x=0.1:0.3:0.1", (0.1, 0.2, 0.3)),  # on the grid, rounded: no 0.30000000000000004
        ("x=0:1:0.4", (0.0, 0.4, 0.8)),  # STOP off the grid: not reached
        ("x=3:1:-1", (3, 2, 1)),
        ("x=2:2:1", (2,)),
        ('integrator=rk2,"rk4"', ("rk2", "rk4")),  # a bare word is a string
        ("feedforward=true,false", (True, False)),
        ("path.center=[0, 0, 1],[1, 2, 3]", ([0, 0, 1], [1, 2, 3])),  # commas inside brackets
        ('title="a, b",c', ("a, b", "c")),  # and inside quotes
        ("x=1,5:7:1", (1, 5, 6, 7)),  # values and a range mixed
    ],
)
def test_an_axis_reads_its_values_as_toml_and_ranges_inclusive(
    text: str, values: tuple[Any, ...]
) -> None:
    axis = sweep.Axis.parse(text)
    assert axis.values == values
    assert [type(v) for v in axis.values] == [type(v) for v in values]


def test_a_key_is_set_in_the_document_as_the_file_would_write_it() -> None:
    base = scenarios.load("figure8")
    point = sweep.points(base, [sweep.Axis.parse("path.period=9"),
                                sweep.Axis.parse("vehicle.m=0.3")])[0]  # fmt: skip
    assert point.scenario.reference.path.period == 9.0  # type: ignore[union-attr]
    assert point.scenario.params.m == 0.3
    assert point.scenario.name == "figure8[path.period=9, vehicle.m=0.3]"
    assert base.reference.path.period == 18.0  # type: ignore[union-attr]  # the base is as read
    assert sweep.peak_speed(point.scenario) == pytest.approx(
        point.scenario.reference.path.peak_speed,
        rel=1e-12,  # type: ignore[union-attr]
    )


# --- cells -------------------------------------------------------------------------------------


def test_a_cell_equals_quadtrack_run_of_the_file_with_the_key_set(
    scenario_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    board = _sweep(scenario_file, tmp_path / "sw", capsys, "path.period=18,6",
                   "measurement_delay=0,2")  # fmt: skip
    assert len(board["cells"]) == 2 * 2 * 2
    for cell in board["cells"]:
        period, delay = cell["point"]["path.period"], cell["point"]["measurement_delay"]
        # The same key written into the file by hand, and run by quadtrack run.
        text = FILE.replace("period = 18.0", f"period = {period}").replace(
            "control_period = 0.01", f"control_period = 0.01\nmeasurement_delay = {delay}"
        )
        single = tmp_path / "single.toml"
        single.write_text(text, encoding="utf-8")
        code, printed, err = _main(["run", str(single), "--controllers", cell["controller"],
                                    "--json"], capsys)  # fmt: skip
        assert code == 0, err
        tracking = json.loads(printed)[f"{cell['controller']} | nominal"]["tracking"]
        assert cell["values"]["tracking_rms_m"] == tracking["rms_position_error_m"]
        assert cell["values"]["tracking_max_m"] == tracking["max_position_error_m"]
        assert cell["values"]["tracking_within_pct"] == 100 * tracking["time_within_tolerance"]
    rms = {(c["point"]["path.period"], c["point"]["measurement_delay"], c["controller"]):
           c["values"]["tracking_rms_m"] for c in board["cells"]}  # fmt: skip
    assert len(set(rms.values())) == len(rms)  # every point flew something else
    rows = list(csv.DictReader(io.StringIO((tmp_path / "sw" / "sweep.csv").read_text())))
    assert [float(r["tracking_rms_m"]) for r in rows] == [
        c["values"]["tracking_rms_m"] for c in board["cells"]
    ]


def test_a_sweep_resumes_from_its_cells(
    scenario_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    out = tmp_path / "sw"
    first = _sweep(scenario_file, out, capsys, "path.period=18,9")
    assert (first["cells_run"], first["cells_reused"]) == (4, 0)
    calls: list[str] = []
    real = compare._cell

    def counting(scenario: Any, case: int, controller: str, gains: Any) -> Any:
        calls.append(f"{scenario.name} {controller}")
        return real(scenario, case, controller, gains)

    monkeypatch.setattr(compare, "_cell", counting)
    again = _sweep(scenario_file, out, capsys, "path.period=18,9")
    assert (again["cells_run"], again["cells_reused"], calls) == (0, 4, [])
    assert [c["values"] for c in again["cells"]] == [c["values"] for c in first["cells"]]
    wider = _sweep(scenario_file, out, capsys, "path.period=18,9,6")  # one new point
    assert (wider["cells_run"], wider["cells_reused"]) == (2, 4)
    assert sorted(calls) == ["short-eight[path.period=6] lqr", "short-eight[path.period=6] smc-bs"]


# --- the figure --------------------------------------------------------------------------------


def test_the_figure_has_one_line_per_controller_in_its_colour_and_marks_failures(
    scenario_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    drawn: dict[str, Any] = {}
    real = style.save

    def keep(fig: Any, path: Path, suffixes: tuple[str, ...] = (".png", ".svg")) -> list[Path]:
        axes = [ax for ax in fig.axes if ax.get_visible()]
        drawn[Path(path).name] = {
            "lines": [[(ln.get_label(), ln.get_color(), ln.get_marker(), list(ln.get_xdata()))
                       for ln in ax.get_lines()] for ax in axes],
            "title": fig._suptitle.get_text(),
            "legend over the data": style.legend_overlap(fig),
        }  # fmt: skip
        return real(fig, path, suffixes)

    monkeypatch.setattr(style, "save", keep)
    # At a 1.2 s period the figure-8 needs 4 g sideways: pid leaves the envelope, others fail
    # the tolerance; pd does not fly x and y (listed, not drawn).
    board = _sweep(scenario_file, tmp_path / "sw", capsys, "path.period=18,1.2",
                   extra=("--controllers", "smc-bs,pid,pd"))  # fmt: skip
    status = {(c["point"]["path.period"], c["controller"]): c["status"] for c in board["cells"]}
    assert status[(18, "pd")] == compare.NOT_APPLICABLE
    ended = [k for k, s in status.items() if s not in ("completed", compare.NOT_APPLICABLE)]
    assert ended, status  # the figure has a run that ended early to mark
    figure = drawn["tracking_rms_m"]
    assert "pd does not control x, y" in figure["title"]
    assert all(f["legend over the data"] == 0.0 for f in drawn.values())
    (panel,) = figure["lines"]
    named = [(label, colour) for label, colour, _, _ in panel if not label.startswith("_")]
    assert named == [("smc-bs", style.colour("smc-bs")), ("pid", style.colour("pid"))]
    for period, name in ended:
        crosses = [float(x) for _, colour, marker, xs in panel
                   if marker == "x" and colour == style.colour(name) for x in xs]  # fmt: skip
        assert crosses == [period]  # at the swept value where the run ended
    assert sorted(board["figures"]) == sorted(
        f"figures/{m}.{s}" for m in {k.split(".")[0] for k in drawn} for s in ("png", "svg")
    )


# --- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sets", "words"),
    [
        (["path.speed=1,2"], ["path.speed=1", "unknown key"]),
        (["duration=abc"], ['duration="abc"', "expected a number"]),
        (["measurement_delay=1.5"], ["measurement_delay=1.5", "expected an integer"]),
        (["path.period=18,-1"], ["path.period=-1", "must be > 0"]),
        (["path.period="], ["path.period", "no values"]),
        (["path.period=1:2"], ["path.period", "1:2", "three finite numbers"]),
        (["path.period=9:1:1"], ["path.period", "from START towards STOP"]),
        (["path.period=1:2:0.0001"], ["path.period", "10001 values"]),
        (["path.period=9,9"], ["path.period", "9 is given twice"]),
        (["path.period=9", "path.period=3"], ["path.period", "given twice"]),
        (["duration.x=1"], ["duration.x", "duration is not a table", "a number"]),
        (["path period=1"], ["path period=1", "KEY=VALUES"]),
        ([], ["--set", "speed-paper"]),
    ],
)
def test_bad_sets_exit_2_with_one_line_before_any_cell(
    sets: list[str], words: list[str], scenario_file: Path, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    out = tmp_path / "sw"
    argv = [
        "sweep",
        str(scenario_file),
        *(a for s in sets for a in ("--set", s)),
        "--out",
        str(out),
    ]
    code, _, err = _main(argv, capsys)
    assert code == 2 and err.count("\n") == 1, err
    for word in words:
        assert word in err
    assert not (out / "cells").exists()


# --- studies and progress ----------------------------------------------------------------------


def test_every_study_names_a_scenario_whose_points_load() -> None:
    for name, study in studies.STUDIES.items():
        assert name not in scenarios.BUILTIN  # a built-in name sweeps that scenario
        base = scenarios.load(study.scenario)
        chosen = sweep.points(base, [sweep.Axis.parse(s) for s in study.sets])
        assert chosen and study.against in sweep.AGAINST
        if study.against == "peak-speed":
            assert all(sweep.peak_speed(p.scenario) is not None for p in chosen)


def test_the_progress_bar_counts_cells_read_back_and_only_on_a_terminal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert sweep_cli.cells_bar(quiet=False) is None  # not a terminal
    screen = Terminal()
    monkeypatch.setattr("sys.stderr", screen)
    assert sweep_cli.cells_bar(quiet=True) is None
    clock = iter([0.0, 30.0, 30.0, 30.0])  # the bar starts; a cell computed in 30 s
    monkeypatch.setattr(sweep_cli.time, "perf_counter", lambda: next(clock))
    bar = sweep_cli.cells_bar(quiet=False)
    assert bar is not None
    for done, read_back in ((1, 1), (2, 2), (3, 2)):
        bar(done, 5, read_back)
    shown = screen.getvalue().split("\r")[-1]
    # 2 cells left at the 30 s the one computed cell took (read-back cells cost nothing)
    assert "3/5" in shown and "2 read back, 01:00 left" in shown, shown


def test_the_help_lists_the_studies_without_numpy() -> None:
    probe = (
        "import quadtrack.cli as c, sys, json, contextlib, io\nout = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n    try:\n        c.main(['sweep', '--help'])\n"
        "    except SystemExit:\n        pass\n"
        "print(json.dumps([out.getvalue(), sorted(sys.modules)]))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=120)  # fmt: skip
    text, modules = json.loads(done.stdout.strip().splitlines()[-1])
    assert all(name in text for name in studies.STUDIES)
    assert not {"numpy", "numba"} & set(modules)
