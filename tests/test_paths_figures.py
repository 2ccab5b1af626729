"""Path figures and the flight animation: data drawn, scales, geometry, frames, commands."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import quadtrack as qt
from quadtrack import cli
from quadtrack.engine.result import SimResult, Status
from quadtrack.report import animation, paths


def fake(
    t: np.ndarray,
    p: np.ndarray,
    ref: np.ndarray,
    *,
    status: Status = Status.COMPLETED,
    controller: str = "smc-bs",
    angles: np.ndarray | None = None,
) -> SimResult:
    """A single run flying positions ``p`` (n, 3: x, y, z) against reference ``ref``."""
    n = t.size
    state = np.zeros((n, 12))
    state[:, 8], state[:, 10], state[:, 6] = p.T
    if angles is not None:
        state[:, 0], state[:, 2], state[:, 4] = angles.T
    reference = np.zeros((n, 6, 3))
    reference[:, 4, 0], reference[:, 5, 0], reference[:, 3, 0] = ref.T
    reference[:, 4, 1], reference[:, 5, 1], reference[:, 3, 1] = np.gradient(ref, t, axis=0).T
    return SimResult(
        t=t,
        state=state,
        inputs=np.zeros((n, 4)),
        rotor_speeds=np.zeros((n, 4)),
        memory=np.zeros((n, 12)),
        reference=reference,
        status=np.array(int(status)),
        t_end=np.array(t[-1]),
        final_state=state[-1],
        envelope=np.pi / 2,
        events=np.array(0),
        event_time=np.full(3, np.nan),
        event_state=np.full((3, 12), np.nan),
        metadata={"controller": controller},
    )


def circle(duration: float = 10.0, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """A helix of radius 1 m at 0.5 rad/s climbing 0.1 m/s from z = 1 m."""
    t = np.round(np.arange(0.0, duration + dt / 2, dt), 12)
    return t, np.stack([np.cos(0.5 * t), np.sin(0.5 * t), 1.0 + 0.1 * t], axis=1)


OFFSET = np.array([0.03, -0.04, 0.0])  # |OFFSET| = 0.05 m


@pytest.fixture
def runs() -> dict[str, SimResult]:
    t, ref = circle()
    short = 600  # the second run diverges at t = 5.99 s
    wide = ref[:short] * np.array([1.2, 1.2, 1.0])
    return {
        "smc-bs | helix": fake(t, ref + OFFSET, ref),
        "lqr | helix": fake(t[:short], wide, ref[:short], status=Status.DIVERGED,
                            controller="lqr"),
    }  # fmt: skip


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The figures the path functions save, kept open for inspection."""
    kept: list[Any] = []
    real = paths._save

    def keep(fig: Any, path: Path, *args: Any, **kwargs: Any) -> list[Path]:
        kept.append(fig)
        fig.savefig = lambda *a, **k: None  # no file needed to inspect the drawing
        return real(fig, path, *args, **kwargs)

    monkeypatch.setattr(paths, "_save", keep)
    return kept


def test_each_figure_writes_a_png_and_an_svg(runs: dict[str, SimResult], tmp_path: Path) -> None:
    for function in (paths.plot_path_3d, paths.plot_path_views, paths.plot_position_error):
        written = function(runs, tmp_path / function.__name__, title="helix")
        assert [p.suffix for p in written] == [".png", ".svg"]
        assert all(p.stat().st_size > 5_000 for p in written), written


def test_the_3d_path_is_the_runs_positions_on_one_scale(
    runs: dict[str, SimResult], figures: list[Any], tmp_path: Path
) -> None:
    paths.plot_path_3d(runs, tmp_path / "p")
    ax = figures[0].axes[0]
    lines = {line.get_label(): line for line in ax.lines}
    for name, result in runs.items():
        label = name if name == "smc-bs | helix" else f"{name} (× diverged at t = 5.99 s)"
        drawn = np.stack(lines[label].get_data_3d(), axis=1)
        expected = result.state[:, [8, 10, 6]]
        np.testing.assert_array_equal(drawn, expected)
    reference = runs["smc-bs | helix"].reference[:, [4, 5, 3], 0]
    np.testing.assert_array_equal(np.stack(lines["reference"].get_data_3d(), axis=1), reference)
    assert lines["reference"].get_linestyle() == "--"
    spans = np.array([np.ptp(ax.get_xlim3d()), np.ptp(ax.get_ylim3d()), np.ptp(ax.get_zlim3d())])
    box = np.asarray(ax._box_aspect)  # what set_box_aspect set: one metre is as long on each axis
    np.testing.assert_allclose(box / box[0], spans / spans[0], rtol=1e-9)
    # The failed run's end is marked with an × at its last position.
    marks = [line for line in ax.lines if line.get_marker() == "x"]
    assert len(marks) == 1
    end = np.stack(marks[0].get_data_3d(), axis=1)[0]
    np.testing.assert_array_equal(end, runs["lqr | helix"].state[-1, [8, 10, 6]])


def test_the_views_are_the_positions_with_equal_aspect(
    runs: dict[str, SimResult], figures: list[Any], tmp_path: Path
) -> None:
    paths.plot_path_views(runs, tmp_path / "v")
    axes = figures[0].axes
    p = runs["smc-bs | helix"].state[:, [8, 10, 6]]
    for ax, (a, b) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
        assert ax.get_aspect() == 1.0
        drawn = next(line for line in ax.lines if line.get_label() == "smc-bs | helix")
        np.testing.assert_array_equal(drawn.get_xydata(), p[:, [a, b]])


def test_the_error_curve_is_the_distance_to_the_reference(
    runs: dict[str, SimResult], figures: list[Any], tmp_path: Path
) -> None:
    np.testing.assert_allclose(paths.position_error(runs["smc-bs | helix"]), 0.05, rtol=1e-12)
    paths.plot_position_error(runs, tmp_path / "e", transient=2.0, log=False)
    (ax,) = figures[0].axes
    good = next(line for line in ax.lines if line.get_label().startswith("smc-bs | helix"))
    np.testing.assert_allclose(good.get_ydata(), 0.05, rtol=1e-12)
    assert good.get_label() == "smc-bs | helix: RMS 50 mm"
    bad = runs["lqr | helix"]
    hand = np.sqrt((0.2 * bad.reference[:, 4, 0]) ** 2 + (0.2 * bad.reference[:, 5, 0]) ** 2)
    drawn = next(line for line in ax.lines if line.get_label().startswith("lqr | helix"))
    np.testing.assert_allclose(drawn.get_ydata(), hand, rtol=1e-12, atol=1e-15)
    (window,) = ax.patches  # the shaded transient window spans the first 2 s
    x0, x1 = window.get_x(), window.get_x() + window.get_width()
    assert (x0, x1) == (0.0, 2.0)
    paths.plot_position_error(runs, tmp_path / "both")
    linear, log = figures[1].axes
    assert (linear.get_yscale(), log.get_yscale()) == ("linear", "log")
    good = next(line for line in log.lines if line.get_label().startswith("smc-bs | helix"))
    np.testing.assert_allclose(good.get_ydata(), 0.05, rtol=1e-12)


def test_a_path_is_told_from_a_regulation_step() -> None:
    t, ref = circle()
    assert paths.is_path({"a": fake(t, ref, ref)})
    step = np.zeros_like(ref)
    step[t >= 1.0, 0] = 2.0  # a step in x: its reference rate is 0
    stepped = fake(t, step, step)
    stepped.reference[:, 4, 1] = 0.0
    assert not paths.is_path({"a": stepped})
    short = np.zeros_like(ref)
    short[:, 1] = np.clip(t - 1.0, 0.0, 2.0)  # moves in y for 2 s of 10
    assert not paths.is_path({"a": fake(t, short, short)})


def _rx(a: float) -> np.ndarray:
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def _ry(a: float) -> np.ndarray:
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _rz(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def test_the_body_frame_is_the_rotated_plus() -> None:
    phi, theta, psi, l = 0.3, -0.2, 0.7, 0.23
    p = np.array([1.0, -2.0, 3.0])
    r = _rz(psi) @ _ry(theta) @ _rx(phi)
    body = animation.body_frame(p, (phi, theta, psi), l, axis_length=0.1, disc_radius=0.05)
    hubs = [(l, 0, 0), (0, -l, 0), (-l, 0, 0), (0, l, 0)]  # rotors 1..4: front, right, back, left
    for tip, hub in zip(body.arm_tips, hubs, strict=True):
        np.testing.assert_allclose(tip, p + r @ np.array(hub), atol=1e-12)
    np.testing.assert_allclose(body.z_tip, p + r @ np.array([0, 0, 0.1]), atol=1e-12)
    # The body z axis is the model's thrust direction (the x, y, z accelerations' factors).
    thrust = np.array([
        np.cos(phi) * np.sin(theta) * np.cos(psi) + np.sin(phi) * np.sin(psi),
        np.cos(phi) * np.sin(theta) * np.sin(psi) - np.sin(phi) * np.cos(psi),
        np.cos(phi) * np.cos(theta),
    ])  # fmt: skip
    np.testing.assert_allclose((body.z_tip - p) / 0.1, thrust, atol=1e-12)
    for hub, disc in zip(body.arm_tips, body.discs, strict=True):
        np.testing.assert_allclose(np.linalg.norm(disc - hub, axis=1), 0.05, atol=1e-12)
        np.testing.assert_allclose((disc - hub) @ thrust, 0.0, atol=1e-12)  # in the rotor plane
    # Yaw alone by 90 degrees turns the front arm to +y; pitch up (theta < 0) raises the nose.
    yawed = animation.body_frame(np.zeros(3), (0.0, 0.0, np.pi / 2), 1.0)
    np.testing.assert_allclose(yawed.arm_tips[0], [0.0, 1.0, 0.0], atol=1e-12)
    nose_up = animation.body_frame(np.zeros(3), (0.0, -0.1, 0.0), 1.0)
    assert nose_up.arm_tips[0, 2] > 0.0


def test_frames_follow_the_frame_clock() -> None:
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.01), 12)
    np.testing.assert_array_equal(animation.frame_indices(t, 10), np.arange(0, 101, 10))
    np.testing.assert_array_equal(animation.frame_indices(t, 10, 2.0), np.arange(0, 101, 20))
    np.testing.assert_array_equal(animation.frame_indices(t, 30)[:4], [0, 3, 7, 10])  # nearest


def test_an_animation_has_one_frame_per_tick(tmp_path: Path) -> None:
    t, ref = circle(duration=1.0)
    angles = np.stack([0.1 * np.sin(5 * t), 0.1 * np.cos(5 * t), 0.5 * t], axis=1)
    result = fake(t, ref, ref, angles=angles)
    written = animation.animate(result, tmp_path / "flight.gif", fps=10, name="smc-bs | helix")
    assert written == [tmp_path / "flight.gif"]
    with Image.open(written[0]) as gif:
        assert gif.n_frames == 11
        assert gif.size == (640, 560)
        shown = []
        for k in range(gif.n_frames):
            gif.seek(k)
            shown.append(gif.info["duration"])
    assert shown == [100] * 11  # 10 fps
    durations = animation.gif_durations(300, 15)
    assert set(durations) == {60, 70} and sum(durations) == 20_000  # 15 fps exactly on average
    assert not list(tmp_path.glob(".*"))  # no temporary left


def test_the_commands_draw_and_animate_a_saved_run(
    runs: dict[str, SimResult], tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    short = dict(runs)
    t, ref = circle(duration=1.0)
    short["smc-bs | helix"] = fake(t, ref + OFFSET, ref)
    saved = qt.save_results(tmp_path / "runs.npz", short)
    assert cli.main(["plot", str(saved)]) == 0
    for name in ("path3d", "path_views", "position_error"):
        assert (tmp_path / f"runs_{name}.png").stat().st_size > 5_000
    gif = tmp_path / "flight.gif"
    argv = ["animate", str(saved), "--out", str(gif), "--run", "smc-bs | helix", "--fps", "5"]
    assert cli.main(argv) == 0
    assert capsys.readouterr().out.strip().endswith("flight.gif")
    with Image.open(gif) as image:
        assert image.n_frames == 6
    step = fake(t, np.zeros_like(ref), np.zeros_like(ref))
    flat = qt.save_results(tmp_path / "hover.npz", {"pd | hover": step})
    assert cli.main(["plot", str(flat)]) == 0
    assert not (tmp_path / "hover_path3d.png").exists()  # no path, no path figures
    capsys.readouterr()
    bad = {
        "x.avi": "an animation is written as .gif (or .mp4 where ffmpeg is installed), got '.avi'",
        "x.mp4": "ffmpeg is not installed, so no .mp4; write a .gif, or install ffmpeg",
    }
    monkeypatch.setattr(animation.mpl_animation.writers, "is_available", lambda name: False)
    for out, message in bad.items():
        assert cli.main(["animate", str(saved), "--out", str(tmp_path / out)]) == 2
        assert capsys.readouterr().err == f"quadtrack: error: --out {tmp_path / out}: {message}\n"
    assert cli.main(["animate", str(saved), "--out", str(gif), "--run", "pid"]) == 2
    assert capsys.readouterr().err == (
        f"quadtrack: error: --run pid: no such run in {saved}; runs: smc-bs | helix, lqr | helix\n"
    )
