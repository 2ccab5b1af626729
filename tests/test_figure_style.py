"""One figure style: a controller's colour in every figure, legends off the data, labels inside.

The figures are drawn from hand-made runs and inspected before they are written: the
legend's and each axes' bounding boxes (Matplotlib's window extents after a draw), the
colour of each controller's lines.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import matplotlib.colors
import matplotlib.pyplot as plt
import numpy as np
import pyarrow as pa
import pytest

from quadtrack.engine.result import SimResult, Status
from quadtrack.params import QuadrotorParams
from quadtrack.report import animation, figures, paths, style

# A legend may cover at most this fraction of any axes' area (a corner of a frame or a tick).
OVERLAP = 0.01
PAPER = QuadrotorParams.preset("paper", omega_max=300.0)


def run(controller: str, t: np.ndarray, phase: float = 0.0) -> SimResult:
    """A helix-like single run of ``controller`` whose rotors sit at their upper limit for
    the first second (the applied thrust is then below the command)."""
    n = t.size
    state = np.zeros((n, 12))
    state[:, 8] = np.cos(0.5 * t + phase)
    state[:, 10] = np.sin(0.5 * t + phase)
    state[:, 6] = 1.0 + 0.1 * t
    state[:, 0] = 0.1 * np.exp(-t) * np.sin(3 * t + phase)
    state[:, 2] = -0.1 * np.exp(-t)
    reference = np.zeros((n, 6, 3))
    reference[:, 4, 0], reference[:, 5, 0], reference[:, 3, 0] = (
        np.cos(0.5 * t),
        np.sin(0.5 * t),
        1.0 + 0.1 * t,
    )
    reference[:, 4, 1], reference[:, 5, 1] = -0.5 * np.sin(0.5 * t), 0.5 * np.cos(0.5 * t)
    speeds = np.full((n, 4), 200.0)
    speeds[t < 1.0] = 300.0
    inputs = np.asarray(figures.applied_inputs(_with(speeds), PAPER))
    inputs[t < 1.0, 0] *= 1.5  # the command the saturated rotors did not deliver
    return SimResult(
        t=t, state=state, inputs=inputs, rotor_speeds=speeds, memory=np.zeros((n, 12)),
        reference=reference, status=np.array(int(Status.COMPLETED)), t_end=np.array(t[-1]),
        final_state=state[-1], envelope=np.pi / 2, events=np.array(0),
        event_time=np.full(3, np.nan), event_state=np.full((3, 12), np.nan),
        metadata={"controller": controller},
    )  # fmt: skip


def _with(speeds: np.ndarray) -> Any:
    class Speeds:
        rotor_speeds = speeds

    return Speeds()


T = np.round(np.arange(0.0, 10.0 + 1e-9, 0.01), 12)
NAMES = ("smc-bs", "lqr", "geometric", "my-law")


@pytest.fixture
def results() -> dict[str, SimResult]:
    return {f"{n} | nominal": run(n, T, 0.1 * k) for k, n in enumerate(NAMES)}


@pytest.fixture
def kept(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    """Every figure a plotting function would write, kept open for the test, nothing
    written; closed afterwards."""
    figures_: list[Any] = []

    def keep(fig: Any, path: Path, suffixes: tuple[str, ...] = (".png",)) -> list[Path]:
        figures_.append(fig)
        return [Path(path).with_suffix(s) for s in suffixes]

    monkeypatch.setattr(style, "save", keep)
    yield figures_
    for fig in figures_:
        plt.close(fig)


def table() -> pa.Table:
    """A Monte Carlo table: two controllers, a trimodal settling time, unsettled and failed
    runs."""
    rng = np.random.default_rng(0)
    rows: dict[str, list[Any]] = {"controller": [], "case": [], "run": [], "status": []}
    for s in ("roll", "pitch", "yaw", "x", "y", "z"):
        rows[f"{s}_settling_time_s"] = []
        rows[f"{s}_overshoot_pct"] = []
    for controller in ("smc-bs", "lqr"):
        for k in range(300):
            rows["controller"].append(controller)
            rows["case"].append("nominal")
            rows["run"].append(k)
            rows["status"].append("diverged" if k % 50 == 0 else "completed")
            for s in ("roll", "pitch", "yaw", "x", "y", "z"):
                mode = (1.0, 3.0, 6.0)[k % 3]
                ts = None if k % 25 == 0 else mode + 0.1 * rng.standard_normal()
                rows[f"{s}_settling_time_s"].append(ts)
                rows[f"{s}_overshoot_pct"].append(0.0 if s != "yaw" else None)
    return pa.table(rows)


def kinds(results: dict[str, SimResult], tmp: Path) -> dict[str, Callable[[], Any]]:
    """Every figure kind quadtrack draws, from ``results``."""
    shading = {
        label: {"rotor saturated": r.t < 1.0, "tilt clamp": (r.t > 2.0) & (r.t < 2.5)}
        for label, r in results.items()
    }
    commanded = {label: {0: 0.05 * np.sin(r.t)} for label, r in results.items()}
    one = "smc-bs | nominal"
    cases = {"without disturbance": results[one], "with disturbance": run("smc-bs", T, 0.3)}
    values = np.array([5.0, 4.0, 150.0, np.inf, 3.0, 3.5, 2.9, 120.0])
    notes = ["", "", "penalised", "failed", "", "", "", "penalised"]
    return {
        "responses": lambda: figures.plot_responses(
            results,
            tmp / "r",
            title="Scenario",
            commanded=commanded,
            shading=shading,
            untracked=(0, 2),
        ),
        "inputs": lambda: figures.plot_inputs(
            results, tmp / "i", title="inputs", shading=shading, params=PAPER
        ),
        "difference": lambda: figures.plot_difference(
            cases,
            tmp / "d",
            baseline="without disturbance",
            signals=figures.SIGNALS[:3],
            bands={0: 0.01, 2: 0.01, 4: 0.01},
            after={0: 1.0, 2: 1.0, 4: 1.0},
        ),
        "series": lambda: figures.plot_series(
            T,
            {c: {"roll": r.state[:, 1], "z": r.state[:, 7]} for c, r in cases.items()},
            tmp / "s",
            units={"roll": "rad/s", "z": "m/s"},
            controller="smc-bs",
        ),
        "distributions": lambda: figures.plot_distributions(table(), tmp / "mc"),
        "history": lambda: figures.plot_history(
            values, tmp / "h", ylabel="settling", title="tune", notes=notes
        ),
        "path3d": lambda: paths.plot_path_3d(results, tmp / "p3"),
        "path_views": lambda: paths.plot_path_views(results, tmp / "pv"),
        "position_error": lambda: paths.plot_position_error(results, tmp / "pe"),
    }


@pytest.mark.parametrize(
    "kind",
    ["responses", "inputs", "difference", "series", "distributions", "history", "path3d",
     "path_views", "position_error"],
)  # fmt: skip
def test_the_legend_covers_no_data(
    kind: str, results: dict[str, SimResult], kept: list[Any], tmp_path: Path
) -> None:
    kinds(results, tmp_path)[kind]()
    (fig,) = kept
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    assert len(legends) == 1, f"{kind}: {len(legends)} legends"
    _, labels = style.collect(fig)
    shown = [t.get_text() for t in legends[0].get_texts()]
    assert len(shown) == len(set(shown)), f"{kind}: an item listed twice: {shown}"
    assert set(labels) <= set(shown), f"{kind}: labelled lines missing from the legend"
    assert style.legend_overlap(fig) <= OVERLAP, f"{kind}: legend over the data"
    # Everything drawn (titles, axis and tick labels, the legend) lies inside the figure.
    assert inside(fig), f"{kind}: something drawn outside the figure"


def inside(fig: Any) -> bool:
    """Whether every artist ``fig`` draws lies within its frame (its tight box, to 1 px)."""
    fig.canvas.draw()
    box, frame = fig.get_tightbbox(fig.canvas.get_renderer()), fig.bbox
    box = box.transformed(fig.dpi_scale_trans)  # inches -> pixels
    return bool(
        box.x0 >= frame.x0 - 1 and box.x1 <= frame.x1 + 1
        and box.y0 >= frame.y0 - 1 and box.y1 <= frame.y1 + 1
    )  # fmt: skip


def _line_colours(fig: Any) -> dict[str, set[str]]:
    """The colours of the lines of each controller (by label prefix) in ``fig``."""
    out: dict[str, set[str]] = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            label = line.get_label()
            name = style.controller_of(label).split(" (")[0]  # "lqr (nominal)": Monte Carlo
            if name in NAMES:
                out.setdefault(name, set()).add(matplotlib.colors.to_hex(line.get_color()))
    return out


def test_a_controller_has_one_colour_in_every_figure_of_a_run(
    results: dict[str, SimResult], kept: list[Any], tmp_path: Path
) -> None:
    draw = kinds(results, tmp_path)
    for kind in ("responses", "inputs", "path3d", "path_views", "position_error",
                 "distributions"):  # fmt: skip
        draw[kind]()
    seen: dict[str, set[str]] = {}
    for fig in kept:
        for name, found in _line_colours(fig).items():
            seen.setdefault(name, set()).update(found)
    assert set(seen) == set(NAMES)
    for name, found in seen.items():
        assert found == {style.colour(name)}, f"{name} drawn in {sorted(found)}"
    assert len({style.colour(n) for n in NAMES}) == len(NAMES)


def test_the_reference_is_nobodys_colour_and_drawn_over_the_runs(
    results: dict[str, SimResult], kept: list[Any], tmp_path: Path
) -> None:
    kinds(results, tmp_path)["responses"]()
    ax = kept[0].axes[3]  # x: a tracked signal
    reference = next(line for line in ax.get_lines() if line.get_label() == "reference")
    runs = [line for line in ax.get_lines() if style.controller_of(line.get_label()) in NAMES]
    assert reference.get_zorder() > max(line.get_zorder() for line in runs)
    black = matplotlib.colors.to_hex(reference.get_color())
    assert black not in {*style.COLOURS.values(), *style.SPARE_COLOURS}


def test_events_are_bars_in_a_strip_not_bands_over_the_data(
    results: dict[str, SimResult], kept: list[Any], tmp_path: Path
) -> None:
    kinds(results, tmp_path)["responses"]()
    fig = kept[0]
    panels = [ax for ax in fig.axes if ax.get_ylabel()]
    assert panels and all(not ax.patches for ax in panels)  # no band across a panel
    strips = [child for ax in panels for child in ax.child_axes if child.collections]
    assert len(strips) == len(figures.SIGNALS)
    rows = [t.get_text() for t in strips[0].get_yticklabels()]
    assert rows == [f"{n} | nominal" for n in reversed(NAMES)]  # one row per run, top first


def test_inputs_draw_the_applied_input_and_the_command_dashed_where_they_differ(
    results: dict[str, SimResult], kept: list[Any], tmp_path: Path
) -> None:
    kinds(results, tmp_path)["inputs"]()
    ax = next(a for a in kept[0].axes if a.get_ylabel().startswith("U1"))
    assert ax.get_ylabel() == "U1 thrust applied [N]"
    r = results["smc-bs | nominal"]
    lines = [line for line in ax.get_lines() if line.get_color() == style.colour("smc-bs")]
    applied = next(line for line in lines if line.get_label() == "smc-bs | nominal")
    np.testing.assert_allclose(applied.get_ydata(), PAPER.b * (r.rotor_speeds**2).sum(axis=1))
    command = next(line for line in lines if line.get_linestyle() != "-")
    np.testing.assert_array_equal(command.get_ydata(), r.inputs[:, 0])
    figures.plot_inputs(results, tmp_path / "unknown")  # no vehicle: the command, said so
    ax = next(a for a in kept[1].axes if a.get_ylabel().startswith("U1"))
    assert ax.get_ylabel() == "U1 thrust command [N]"


def test_a_user_controller_colour_depends_on_its_name_alone() -> None:
    assert style.colour("smc-bs") == style.COLOURS["smc-bs"]
    assert figures.colour("smc-bs", 3) == style.colour("smc-bs")
    users = [f"mine-{k}" for k in range(12)]
    here = {n: style.colour(n) for n in users}
    assert set(here.values()) <= set(style.SPARE_COLOURS)
    # The same in a fresh process (str hash is salted per process; the colour must not be).
    code = (
        "from quadtrack.report import style\n"
        "print(','.join(style.colour(f'mine-{k}') for k in range(12)))"
    )
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert other.stdout.strip().split(",") == [here[n] for n in users]
    # In one figure no two names share a colour, whatever the order they come in.
    forward, backward = style.colours(users), style.colours(reversed(users))
    assert forward == backward and len(set(forward.values())) == len(users)
    assert not set(forward.values()) & set(style.COLOURS.values())


def test_the_animation_draws_the_vehicle_to_scale_and_keeps_its_labels_in_the_frame(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    seen: list[Any] = []
    real = animation._freeze_background

    def inspect(fig: Any, ax: Any, static: list[Any]) -> None:
        seen.append([t.get_text() for t in fig.findobj(matplotlib.text.Text)])
        assert inside(fig), "a label outside the frame"
        assert style.legend_overlap(fig) <= OVERLAP
        real(fig, ax, static)

    monkeypatch.setattr(animation, "_freeze_background", inspect)
    short = run("smc-bs", T[:51])
    long_title = (  # as `quadtrack animate` titles a helix run
        "Helix: radius 1 m at 0.5 rad/s, climbing 0.1 m/s, from hover on the path (coupled "
        "model, euler plant)\nsmc-bs | nominal"
    )
    animation.animate(short, tmp_path / "a.gif", fps=5, arm_length=0.046, title=long_title)
    assert any("arm 46 mm" in text for text in seen[0])
    animation.animate(short, tmp_path / "b.gif", fps=5)  # nothing recorded: says so
    assert any("vehicle not recorded" in text for text in seen[1])
    small = dataclasses.replace(
        short, metadata={**short.metadata, "params": dataclasses.asdict(PAPER) | {"l": 0.092}}
    )
    animation.animate(small, tmp_path / "c.gif", fps=5)  # the recorded vehicle's arms
    assert any("arm 92 mm" in text for text in seen[2])
    frame = animation.body_frame(np.zeros(3), (0.0, 0.0, 0.0), 0.046)
    np.testing.assert_allclose(np.linalg.norm(frame.arm_tips, axis=1), 0.046)


def test_saved_runs_of_a_built_in_scenario_are_titled_with_its_title() -> None:
    from quadtrack import scenarios

    three = scenarios.load("III")
    runs = {"pid | nominal": three.run("pid")}
    assert scenarios.match_builtin(runs) is not None
    assert scenarios.match_builtin(runs).name == "III"  # type: ignore[union-attr]
    title = figures.figure_title(runs, scenarios.match_builtin(runs), "runs.npz")
    assert title == f"{three.title} (coupled model, euler plant)"
    # PID flies x and y: in a step scenario its position loop sets roll and pitch.
    assert figures.untracked_signals(runs, three) == (0, 2)
    helix = scenarios.load("helix")  # on a path the channels hold the attitude it needs
    assert figures.untracked_signals(runs, helix) == ()
    assert figures.untracked_signals(runs, None) == ()
    moved = dataclasses.replace(runs["pid | nominal"], state=runs["pid | nominal"].state + 1e-3)
    assert scenarios.match_builtin({"pid | nominal": moved}) is None  # another start: not III
    assert figures.figure_title({"x": moved}, None, "runs.npz").startswith("runs.npz")


def test_the_tuning_history_marks_failed_and_penalised_trials_on_whole_trial_numbers(
    kept: list[Any], tmp_path: Path
) -> None:
    values = np.array([5.0, 4.0, 150.0, np.inf, 3.0, 3.5, 2.9, 120.0])
    notes = ["", "", "penalised", "failed", "", "", "", "penalised"]
    figures.plot_history(values, tmp_path / "h", ylabel="settling", title="t", notes=notes)
    (ax,) = kept[0].axes
    lines = {line.get_label().split(" (")[0]: line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["penalised"].get_xdata(), [2, 7])
    np.testing.assert_array_equal(lines["failed"].get_xdata(), [3])
    np.testing.assert_array_equal(lines["trial"].get_xdata(), [0, 1, 4, 5, 6])
    best = lines["best so far"].get_ydata()
    np.testing.assert_array_equal(best, [5.0, 4.0, 4.0, 4.0, 3.0, 3.0, 2.9, 2.9])
    # Three trials: Matplotlib's default ticks would be 0, 0.25, 0.5, …
    figures.plot_history(values[:3], tmp_path / "h3", ylabel="settling", title="t")
    (ax,) = kept[1].axes
    kept[1].canvas.draw()
    ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks), ticks
