"""Animation of one run: the vehicle's body frame flying its path, with a fading trail.

The body frame is placed from the state's position and Euler angles: ``R = Rz(ψ) Ry(θ) Rx(φ)``
(ZYX) maps body to earth coordinates (earth frame z up, as in :mod:`quadtrack.dynamics`). The
"+" configuration follows the model's mixer, ``U2 = b (Ω4² − Ω2²)`` (roll) and
``U3 = b (Ω3² − Ω1²)`` (pitch): rotor 1 on the body +x arm (the front, drawn red), rotor 2 on −y,
rotor 3 on −x, rotor 4 on +y. Frames are the recorded samples nearest to a uniform frame clock
(``fps`` frames per second of video, ``speed`` seconds of flight per second of video); a GIF is
written with Pillow, an MP4 with ffmpeg where it is installed.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation as mpl_animation
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # type: ignore[import-untyped]
from PIL import Image

from quadtrack.engine.result import SimResult
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.io import atomic_path
from quadtrack.metrics import rotation
from quadtrack.params import QuadrotorParams
from quadtrack.report import style
from quadtrack.report.paths import (
    _box,
    _ending,
    _spans,
    positions,
    reference_positions,
    singles,
)

# Unit arm directions of rotors 1..4 in the body frame (front, right, back, left; z up).
ROTOR_DIRECTIONS = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
ARM_LENGTH = QuadrotorParams.preset("paper").l  # [m], both presets; where the vehicle is unknown
SUFFIXES = (".gif", ".mp4")
TRAIL = 3.0  # seconds of path behind the vehicle, fading out [s]
DPI = 100
# Frames are held in memory until the file is written (about 0.1 MB each as palette images,
# 0.13 s each to draw): beyond this many the animation is refused.
MAX_FRAMES = 3000
FIGSIZE = (6.4, 5.6)  # [in]
TITLE_WIDTH = 80  # characters of the title on one line of a frame
FRAME_ZOOM = 0.92  # the 3-D box's zoom in a frame (paths.ZOOM in a still figure)


@dataclass(frozen=True)
class BodyFrame:
    """The drawn vehicle at one instant, in earth coordinates [m].

    Attributes
    ----------
    centre : ndarray, shape (3,)
        Centre of mass (x, y, z).
    arm_tips : ndarray, shape (4, 3)
        Rotor hubs 1..4: ``centre + R (l d_k)`` with ``d_k`` the :data:`ROTOR_DIRECTIONS`.
    discs : ndarray, shape (4, n_points, 3)
        Rotor disc outlines, circles of ``disc_radius`` in the body x-y plane around each hub.
    z_tip : ndarray, shape (3,)
        End of the short body-z axis: ``centre + R (0, 0, axis_length)``.
    """

    centre: np.ndarray
    arm_tips: np.ndarray
    discs: np.ndarray
    z_tip: np.ndarray


def body_frame(
    position: Any,
    angles: Any,
    arm_length: float = ARM_LENGTH,
    *,
    disc_radius: float | None = None,
    axis_length: float | None = None,
    points: int = 24,
) -> BodyFrame:
    """The "+" body frame at ``position`` with Euler angles ``angles``.

    Parameters
    ----------
    position : array_like, shape (3,)
        Centre of mass (x, y, z), earth frame [m].
    angles : array_like, shape (3,)
        Roll, pitch, yaw (φ, θ, ψ) [rad], ZYX.
    arm_length : float
        Distance from the centre to each rotor hub [m] (``QuadrotorParams.l``).
    disc_radius : float, optional
        Radius of the drawn rotor discs [m]; default ``0.4 arm_length``.
    axis_length : float, optional
        Length of the drawn body-z axis [m]; default ``0.6 arm_length``.
    points : int
        Points on each disc outline.

    Returns
    -------
    BodyFrame
    """
    centre = np.asarray(position, dtype=float)
    r = rotation(*np.asarray(angles, dtype=float))
    radius = 0.4 * arm_length if disc_radius is None else disc_radius
    axis = 0.6 * arm_length if axis_length is None else axis_length
    tips = centre + arm_length * ROTOR_DIRECTIONS @ r.T
    s = np.linspace(0.0, 2.0 * np.pi, points)
    circle = radius * np.stack([np.cos(s), np.sin(s), np.zeros_like(s)], axis=-1) @ r.T
    return BodyFrame(
        centre=centre,
        arm_tips=tips,
        discs=tips[:, None, :] + circle[None, :, :],
        z_tip=centre + axis * r[:, 2],
    )


def frame_indices(t: np.ndarray, fps: int, speed: float = 1.0) -> np.ndarray:
    """Indices of the samples shown in each frame.

    Frame ``k`` shows the sample nearest to flight time ``t[0] + k speed / fps`` [s], for every
    such time up to ``t[-1]``: ``floor((t[-1] − t[0]) fps / speed) + 1`` frames.
    """
    if t.size == 0:
        return np.zeros(0, dtype=int)
    duration = float(t[-1] - t[0])
    count = math.floor(duration * fps / speed + 1e-9) + 1
    times = t[0] + np.arange(count) * (speed / fps)
    right = np.clip(np.searchsorted(t, times), 1, max(t.size - 1, 1))
    left = right - 1
    if t.size == 1:
        return np.zeros(count, dtype=int)
    nearer_left = np.abs(times - t[left]) <= np.abs(t[right] - times)
    return np.asarray(np.where(nearer_left, left, right), dtype=int)


def gif_durations(count: int, fps: float) -> list[int]:
    """Display time of each of ``count`` GIF frames [ms], multiples of 10 ms (GIF's unit).

    1000 / fps is rarely a whole number of centiseconds (15 fps: 66.7 ms); one rounded value
    for every frame would play 15 fps at 16.7 fps (60 ms) or 14.3 fps (70 ms). Rounding each
    frame's start time instead keeps the clock exact on average (70, 70, 60, ... ms).
    """
    starts = np.round(np.arange(count + 1) * (100.0 / fps)) * 10
    return [int(v) for v in np.diff(starts)]


def _check_target(path: Path, argument: str) -> None:
    """Refuse an output suffix that cannot be written, before any work."""
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ConfigurationError(
            f"{argument}: an animation is written as .gif (or .mp4 where ffmpeg is installed), "
            f"got {path.suffix or 'no suffix'!r}"
        )
    if suffix == ".mp4" and not mpl_animation.writers.is_available("ffmpeg"):
        raise ConfigurationError(
            f"{argument}: ffmpeg is not installed, so no .mp4; write a .gif, or install ffmpeg"
        )


def check_options(path: Path, fps: object, speed: object, argument: str = "path") -> None:
    """Refuse a bad output suffix, frame rate or speed-up (one-line ``QuadtrackError``).

    ``argument`` names the output in the message (``"--out flight.avi"``).
    """
    _check_target(path, argument)
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise ParameterError(f"fps must be an integer >= 1, got {fps!r}")
    if (
        isinstance(speed, bool)
        or not isinstance(speed, int | float)
        or not math.isfinite(speed)
        or speed <= 0
    ):
        raise ParameterError(f"speed must be a finite number > 0, got {speed!r}")


def choose_run(
    results: Mapping[str, SimResult], label: str | None, source: str
) -> tuple[str, SimResult]:
    """The run to animate and its name: ``label``, or the first run of ``results``.

    Batches are split into runs named ``"LABEL [run K]"``, as in
    :func:`quadtrack.report.paths.singles`; ``source`` names the file in the message.
    """
    runs = singles(results)
    if label is None:
        label = next(iter(runs))
    if label not in runs:
        raise ConfigurationError(f"--run {label}: no such run in {source}; runs: {', '.join(runs)}")
    return label, runs[label]


class _Backdrop(matplotlib.artist.Artist):
    """The figure's static part, rendered once, pasted into the canvas before each frame."""

    def __init__(self, region: Any) -> None:
        super().__init__()
        self._region = region
        self.set_zorder(-1)

    def draw(self, renderer: Any) -> None:
        renderer.restore_region(self._region)


class _GifWriter(mpl_animation.AbstractMovieWriter):
    """Collect frames as palette images, write them as one GIF with Pillow.

    Matplotlib's ``PillowWriter`` hands Pillow RGBA frames, which its GIF encoder quantises
    with a median cut, about 0.15 s a frame here; a fast octree without dithering (each frame
    its own palette of 255 colours) takes a fifth of that and keeps flat colours exact.
    """

    def setup(self, fig: Any, outfile: Any, dpi: float | None = None) -> None:
        super().setup(fig, outfile, dpi)
        self._images: list[Any] = []

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        # The canvas as FuncAnimation has just drawn it (its draw_idle draws an Agg canvas at
        # once); drawing it again here would double the cost of a frame. A stale frame would
        # repeat the previous one, and Pillow merges repeats: the frame-count test sees it.
        canvas: Any = self.fig.canvas
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        self._images.append(
            rgb.quantize(255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
        )

    def finish(self) -> None:
        first, *rest = self._images
        first.save(self.outfile, format="GIF", save_all=True, append_images=rest,
                   duration=gif_durations(len(self._images), self.fps), loop=0)  # fmt: skip


def _freeze_background(fig: Any, ax: Any, static: list[Any]) -> None:
    """Render what does not move once; each frame then draws only what moves.

    A 3-D axes' panes, ticks and labels cost about 0.2 s a draw, and saving a frame draws the
    figure twice: frozen into one Agg buffer region (the blitting API: ``copy_from_bbox``,
    ``restore_region``) they cost a copy. The projection does not change (limits, view and
    position stay as they are), so the moving artists land where they would on the full
    figure.
    """
    fig.canvas.draw()
    region = fig.canvas.copy_from_bbox(fig.bbox)
    for artist in static:
        artist.set_visible(False)
    ax.set_axis_off()
    ax.patch.set_visible(False)
    fig.add_artist(_Backdrop(region))


@dataclass(frozen=True)
class _Scene:
    """The figure of an animation, its static part frozen (:func:`_freeze_background`), and
    the artists each frame moves: the fading trail, the two arms (rotors 1-3 and 2-4), the
    four rotor discs, the body-z axis, the × on the last good sample of a run that did not
    complete, and the clock."""

    fig: Any
    trail: Any
    arms: list[Any]
    discs: list[Any]
    z_axis: Any
    end_mark: Any
    clock: Any


def _drawn_arm_length(result: SimResult, arm_length: float | None) -> tuple[float, str]:
    """The arm length to draw [m] and the legend's note on it: ``arm_length``, else the run's
    recorded vehicle's, else the paper's (and the note says the size is not the vehicle's)."""
    recorded = result.metadata.get("params")
    known = arm_length is not None or (isinstance(recorded, Mapping) and "l" in recorded)
    if arm_length is None:
        arm_length = float(recorded["l"]) if known else ARM_LENGTH  # type: ignore[index]
    size = (
        f"vehicle to scale: arm {1e3 * arm_length:.3g} mm"
        if known
        else f"vehicle not recorded: drawn with the paper's {1e3 * arm_length:.3g} mm arms"
    )
    return arm_length, size


def _build_scene(
    p: np.ndarray,
    ref: np.ndarray,
    arm_length: float,
    *,
    size: str,
    ending: str | None,
    label: str,
    colour: str,
    trail: float,
    heading: str,
) -> _Scene:
    """Draw an animation's figure: the box, the reference path, the legend and the title,
    frozen once, and the artists the frames move, empty.

    Parameters
    ----------
    p, ref : ndarray, shape (n_samples, 3)
        The run's and the reference's positions, earth frame [m].
    arm_length : float
        Drawn arm length [m]; ``size`` is the legend's note on it.
    ending : str or None
        How a run that did not complete ended (None for one that did).
    label, colour : str
        The run's name in the legend and its controller's colour.
    trail : float
        Length of the trail [s of flight], in the legend.
    heading : str
        The figure's title.
    """
    fig = plt.figure(figsize=FIGSIZE, dpi=DPI)
    ax: Any = fig.add_subplot(projection="3d")
    ax.computed_zorder = False
    centre, span = _spans([ref, p])
    span = span + 3.0 * arm_length  # room for the arms at the edge of the path
    # The box a little smaller than in a still figure: room above it for the clock and the
    # title, which the box's top corner would otherwise cross.
    _box(ax, centre, span, zoom=FRAME_ZOOM)
    ax.set_xlabel("x [m]", labelpad=8)
    ax.set_ylabel("y [m]", labelpad=8)
    ax.set_zlabel("z [m]")
    static = [style.reference_line(ax, ref[:, 0], ref[:, 1], ref[:, 2], zorder=1, lw=0.9)]
    trail_lines = Line3DCollection(np.zeros((1, 2, 3)) + p[:1], linewidths=3.2, zorder=2)
    ax.add_collection3d(trail_lines, autolim=False)
    static += ax.plot([], [], color=colour, lw=3.2, label=f"{label}: trail ({trail:g} s)")
    arms = [ax.plot([], [], [], color="#222222", lw=2.2, zorder=4)[0] for _ in range(2)]
    static += ax.plot([], [], color="#222222", lw=2.2, label=f"arms ({size})")
    static += ax.plot([], [], color="#d62728", lw=1.2, label="front rotor (1)")
    discs = [
        ax.plot([], [], [], color="#d62728" if k == 0 else "#444444", lw=1.2, zorder=5)[0]
        for k in range(4)
    ]
    z_axis = ax.plot([], [], [], color="#2ca02c", lw=1.6, zorder=5, label="body z axis")[0]
    end_mark = ax.plot([], [], [], "x", color=colour, ms=10, mew=2.5, zorder=6)[0]
    clock = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, fontsize=9)
    if ending is not None:
        static += ax.plot([], [], "x", color=colour, ms=8, mew=2, label=f"× {ending}")
    # Wrapped to the frame's width: a scenario's title is often longer than a frame is wide.
    wrapped = "\n".join(textwrap.fill(line, TITLE_WIDTH) for line in heading.splitlines())
    suptitle = fig.suptitle(wrapped, fontsize=9)
    legend = style.finish(fig, columns=2)
    _freeze_background(fig, ax, [*static, legend, suptitle])
    return _Scene(fig, trail_lines, arms, discs, z_axis, end_mark, clock)


def _frame_update(
    scene: _Scene,
    result: SimResult,
    p: np.ndarray,
    frames: np.ndarray,
    arm_length: float,
    *,
    colour: str,
    trail: float,
    ending: str | None,
    speed: float,
) -> Callable[[int], list[Any]]:
    """The function that moves ``scene`` to frame ``k`` (showing sample ``frames[k]``) and
    returns the artists it moved: the trail (older samples fainter), the body frame, the
    clock, and on the last frame of a run that did not complete its ×. ``p`` holds the run's
    positions (:func:`quadtrack.report.paths.positions`)."""
    angles = result.state[:, [0, 2, 4]]
    rgba = np.array(matplotlib.colors.to_rgba(colour))
    trail_samples = (
        max(1, round(trail / float(np.median(np.diff(result.t))))) if p.shape[0] > 1 else 1
    )

    def draw(frame: int) -> list[Any]:
        i = int(frames[frame])
        first = max(0, i - trail_samples)
        points = p[first : i + 1]
        segments = np.stack([points[:-1], points[1:]], axis=1)
        colours = np.repeat(rgba[None, :], len(segments), axis=0)
        colours[:, 3] = np.linspace(0.1, 1.0, len(segments) + 1)[1:]  # older is fainter
        scene.trail.set_segments(list(segments))
        scene.trail.set_color(colours)
        body = body_frame(p[i], angles[i], arm_length)
        for line, (a, b) in zip(scene.arms, ((0, 2), (1, 3)), strict=True):
            ends = body.arm_tips[[a, b]]
            line.set_data_3d(ends[:, 0], ends[:, 1], ends[:, 2])
        for line, outline in zip(scene.discs, body.discs, strict=True):
            line.set_data_3d(outline[:, 0], outline[:, 1], outline[:, 2])
        axis = np.stack([body.centre, body.z_tip])
        scene.z_axis.set_data_3d(axis[:, 0], axis[:, 1], axis[:, 2])
        if ending is not None and frame == len(frames) - 1:
            scene.end_mark.set_data_3d(p[-1:, 0], p[-1:, 1], p[-1:, 2])  # the last good sample
        scene.clock.set_text(f"t = {result.t[i]:6.2f} s   (×{speed:g})")
        return [scene.trail, *scene.arms, *scene.discs, scene.z_axis, scene.end_mark, scene.clock]

    return draw


def _write_movie(
    fig: Any, draw: Callable[[int], list[Any]], count: int, path: Path, fps: int
) -> None:
    """Draw ``count`` frames of ``fig`` with ``draw`` and write them to ``path`` (GIF or MP4 by
    its suffix), atomically; close the figure."""
    movie = mpl_animation.FuncAnimation(fig, draw, frames=count, blit=False)
    gif = path.suffix.lower() == ".gif"
    writer: Any = _GifWriter(fps=fps) if gif else mpl_animation.FFMpegWriter(fps=fps)
    try:
        with atomic_path(path) as tmp:
            staged = tmp.with_name(tmp.name + path.suffix.lower())  # the writers go by suffix
            try:
                movie.save(str(staged), writer=writer, dpi=DPI)
                os.replace(staged, tmp)
            finally:
                if staged.exists():
                    staged.unlink()
    finally:
        plt.close(fig)


def animate(
    result: SimResult,
    path: Path,
    *,
    fps: int = 15,
    speed: float = 1.0,
    arm_length: float | None = None,
    trail: float = TRAIL,
    name: str = "",
    title: str = "",
) -> list[Path]:
    """Write an animation of one run flying its path (``.gif``, or ``.mp4`` with ffmpeg).

    Parameters
    ----------
    result : SimResult
        A single run (split a batch with :meth:`SimResult.run`).
    path : Path
        Output file, ``.gif`` or ``.mp4``; written atomically.
    fps : int
        Frames per second of the animation.
    speed : float
        Seconds of flight per second of animation (2 plays twice as fast).
    arm_length : float, optional
        The vehicle's arm length [m] (``QuadrotorParams.l``), drawn to scale. Default: the
        run's recorded vehicle (``metadata["params"]``) where it has one, else the paper's
        0.23 m, and the legend says the size is not the vehicle's.
    trail : float
        Length of the fading trail behind the vehicle [s of flight].
    name : str
        The run's name, in the legend; its controller's colour is used when the metadata
        names one.
    title : str
        Figure title.

    Returns
    -------
    list of Path
        The file written.

    Notes
    -----
    Earth frame, z up [m], one scale on the three axes. Each frame shows the reference path
    (dashed grey), the trail, the "+" arms with the front rotor red, the rotor discs and the
    body-z axis, and the flight time. A run that did not complete stops at its last good
    sample, marked ×, with its status in the title.
    """
    path = Path(path)
    check_options(path, fps, speed)
    if result.is_batch:
        raise ConfigurationError(
            f"animate draws one run; this result holds {result.n_runs} (use result.run(k))"
        )
    p = positions(result)
    ref = reference_positions(result)
    frames = frame_indices(result.t, fps, speed)
    if len(frames) > MAX_FRAMES:
        raise ParameterError(
            f"the animation would have {len(frames)} frames, more than {MAX_FRAMES}; "
            "raise --speed or lower --fps"
        )
    controller = style.controller_of(name or "run", result)
    c = style.colour(controller)
    arm_length, size = _drawn_arm_length(result, arm_length)
    ending = _ending(result)
    scene = _build_scene(
        p, ref, arm_length, size=size, ending=ending, label=name or controller, colour=c,
        trail=trail, heading=title or name or controller,
    )  # fmt: skip
    draw = _frame_update(
        scene, result, p, frames, arm_length, colour=c, trail=trail, ending=ending, speed=speed
    )
    _write_movie(scene.fig, draw, len(frames), path, fps)
    return [path]
