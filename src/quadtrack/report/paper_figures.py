"""The figures of ``quadtrack reproduce`` (Figures 2-7 of the paper and a few of our own), with
the events each scenario's runs met, timed from the recording (:mod:`quadtrack.report.events`).

Each scenario's figures are collected into a :class:`FigurePlan` and drawn together, in worker
processes, by :func:`quadtrack.report.figures.draw_all`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadtrack.controllers import SMCBSGains
from quadtrack.metrics import SIGNAL_INDEX
from quadtrack.report import figures
from quadtrack.report.events import _event_blocks, _events, _figure_options, _segments_settled
from quadtrack.report.paper_runs import _iv_cases, noise_and_disturbance, sliding_variables
from quadtrack.scenarios import Case

Block = tuple[str, str]  # (kind, text) of a report block: "h", "p", "list", "table" or "img"
Events = dict[str, dict[str, Any]]  # per run: commanded attitude, event masks and rows


@dataclass
class FigurePlan:
    """The figures to draw into ``directory`` and the PNG of each that the report shows."""

    directory: Path
    drawings: list[figures.Drawing] = field(default_factory=list)
    shown: dict[str, Path] = field(default_factory=dict)  # figure stem -> its PNG

    def draw(self, function: Callable[..., list[Path]], *args: Any, **kwargs: Any) -> None:
        """Add ``function(*args, **kwargs)`` to the figures to draw."""
        self.drawings.append((function, args, kwargs))

    def show(self, *stems: str) -> None:
        """Show the PNGs of the figures ``stems`` in the report."""
        for stem in stems:
            self.shown[stem] = self.directory / f"{stem}.png"


def scenario_one_figures(
    plan: FigurePlan, runs: Mapping[str, Any], metrics: Mapping[str, Any]
) -> tuple[dict[str, Events], list[Block]]:
    """Fig. 2 and the inputs of Scenario I in both model variants with the default gains, and
    Fig. 2 with the tuned gains; returns the events of each variant and their blocks.

    ``runs`` and ``metrics``: per gain set, what :func:`quadtrack.report.paper_runs._run_set`
    returned.
    """
    d = plan.directory
    one = runs["default"]["scenarios"]["I"]
    per_variant: dict[str, Events] = {}
    blocks: list[Block] = []
    for variant, tag in (("coupled", "coupled"), ("paper-literal", "literal")):
        r = runs["default"]["I"][variant]
        ev = per_variant[variant] = _events(one, r, variant, None)
        opts = _figure_options(ev)
        untracked = (0, 2) if variant == "coupled" else ()
        plan.draw(
            figures.plot_responses,
            r, d / f"fig2_{tag}",
            title=f"Fig. 2 — {one.title}\n{variant} model, default gains",
            untracked=untracked, **opts,
        )  # fmt: skip
        plan.draw(
            figures.plot_inputs,
            r, d / f"inputs_I_{tag}",
            title=f"Inputs — {one.title}\n{variant} model, default gains",
            shading=opts["shading"], params=one.params,
        )  # fmt: skip
        plan.show(f"fig2_{tag}", f"inputs_I_{tag}")
        blocks += _event_blocks(
            f"Scenario I, {variant} model", ev, metrics["default"]["I"][variant], {}
        )
    rt = runs["tuned"]["I"]["coupled"]
    ev_t = _events(runs["tuned"]["scenarios"]["I"], rt, "coupled", None)
    plan.draw(
        figures.plot_responses,
        rt, d / "fig2_coupled_tuned", title=f"{one.title}\ncoupled model, tuned gains",
        untracked=(0, 2), **_figure_options(ev_t),
    )  # fmt: skip
    plan.show("fig2_coupled_tuned")
    return per_variant, blocks


def scenario_two_figures(
    plan: FigurePlan, runs: Mapping[str, Any], metrics: Mapping[str, Any]
) -> tuple[Events, list[Block]]:
    """Figs. 3 and 4 (Scenario II, default gains); returns its events and their blocks."""
    d = plan.directory
    two = runs["default"]["scenarios"]["II"]
    r2 = runs["default"]["II"]
    ev2 = _events(two, r2, "coupled", None)
    opts2 = _figure_options(ev2)
    plan.draw(
        figures.plot_responses,
        r2, d / "fig3_positions", title=f"Fig. 3 — positions\n{two.title}",
        signals=[figures.SIGNALS[i] for i in (5, 3, 4)], shading=opts2["shading"],
    )  # fmt: skip
    plan.draw(
        figures.plot_responses,
        r2, d / "fig4_angles", title=f"Fig. 4 — angles\n{two.title}",
        signals=figures.SIGNALS[:3],
        untracked=(0, 2), **opts2,
    )  # fmt: skip
    plan.show("fig3_positions", "fig4_angles")
    seg_settle = {
        c: {s: {"settling_time_s": _segments_settled(m[s])} for s in ("x", "y", "z", "yaw")}
        for c, m in metrics["default"]["II"].items()
    }
    return ev2, _event_blocks("Scenario II", ev2, seg_settle, {})


def scenario_three_figures(
    plan: FigurePlan, runs: Mapping[str, Any], metrics: Mapping[str, Any]
) -> tuple[Events, list[Block]]:
    """Fig. 5 (Scenario III, default gains); returns its events and their blocks."""
    three = runs["default"]["scenarios"]["III"]
    r3 = runs["default"]["III"]
    ev3 = _events(three, r3, "coupled", None)
    plan.draw(
        figures.plot_responses,
        r3, plan.directory / "fig5_altitude", title=f"Fig. 5 — altitude\n{three.title}",
        signals=[figures.SIGNALS[5]], shading=_figure_options(ev3)["shading"],
    )  # fmt: skip
    plan.show("fig5_altitude")
    return ev3, _event_blocks("Scenario III", ev3, metrics["default"]["III"], {})


def scenario_four_figures(
    plan: FigurePlan, runs: Mapping[str, Any], metrics: Mapping[str, Any]
) -> tuple[Events, list[Block]]:
    """Figs. 6 and 7, the sliding variables and the inputs of SMC-BS in Scenario IV (default
    gains); returns its events and their blocks."""
    d = plan.directory
    four = runs["default"]["scenarios"]["IV"]
    r4 = runs["default"]["IV"]
    clean_case, _ = _iv_cases(four)
    ev4 = _events(four, r4, four.variant, "smc-bs")
    effect = metrics["default"]["IV"]["disturbance_effect"]
    bands = {SIGNAL_INDEX[s]: e["band"] for s, e in effect.items()}
    after = {SIGNAL_INDEX[s]: e["after_s"] for s, e in effect.items()}
    for stem, title, signals in (
        ("fig6_angles", f"Fig. 6 — angles, SMC-BS\n{four.title}", figures.SIGNALS[:3]),
        ("fig7_altitude", f"Fig. 7 — altitude, SMC-BS\n{four.title}", [figures.SIGNALS[5]]),
    ):
        plan.draw(
            figures.plot_difference,
            r4, d / stem, baseline=clean_case.name, title=title, signals=signals,
            bands=bands, after=after,
        )  # fmt: skip
        plan.show(stem)
    sliding = {name: sliding_variables(x, SMCBSGains()) for name, x in r4.items()}
    plan.draw(
        figures.plot_series,
        r4[clean_case.name].t,
        sliding,
        d / "sliding_IV",
        title=f"SMC-BS sliding variables s = ė + α e\n{four.title}",
        units={"roll": "rad/s", "pitch": "rad/s", "yaw": "rad/s", "z": "m/s"},
        controller="smc-bs",
    )
    plan.draw(
        figures.plot_inputs,
        r4,
        d / "inputs_IV",
        title=f"Inputs, SMC-BS\n{four.title}",
        shading=_figure_options(ev4)["shading"],
        params=four.params,
    )
    plan.show("sliding_IV", "inputs_IV")
    noisy = {c.name: c.noise is not None for c in four.cases}
    return ev4, _event_blocks(
        "Scenario IV (SMC-BS)", ev4, metrics["default"]["IV"]["metrics"], noisy
    )


def scenario_blocks(shown: Mapping[str, Path], disturbed: Case) -> list[Block]:
    """The report's sections on Scenarios II, III and IV: their figures (``shown``:
    :attr:`FigurePlan.shown`) and, for IV, its noise and disturbance (of the case
    ``disturbed``)."""
    return [
        ("h", "Scenario II — tracking"),
        ("img", str(shown["fig3_positions"])),
        ("img", str(shown["fig4_angles"])),
        ("h", "Scenario III — altitude"),
        ("img", str(shown["fig5_altitude"])),
        ("h", "Scenario IV — noise and disturbance"),
        ("p", noise_and_disturbance(disturbed)),
        ("img", str(shown["fig6_angles"])),
        ("img", str(shown["fig7_altitude"])),
        ("img", str(shown["sliding_IV"])),
        ("img", str(shown["inputs_IV"])),
    ]


FIGURE_CAPTIONS = {
    "fig2_coupled": "Scenario I in the coupled model, default gains: the six signals of each "
    "controller against their references (dashed black; dotted: the roll and pitch the "
    "position loop commands). Bars under each panel: when a rotor was at a speed limit or "
    "the tilt was clamped.",
    "fig2_literal": "Scenario I in the paper-literal reading of eq. (6), default gains; as "
    "fig2_coupled.",
    "fig2_coupled_tuned": "Scenario I in the coupled model with the tuned gains.",
    "inputs_I_coupled": "The four inputs of Scenario I (coupled model): solid, what the "
    "rotors applied (the mixer of the recorded rotor speeds); dashed, the law's command "
    "where the rotors did not deliver it (a negative thrust command, for instance, is "
    "applied as 0). An axis cut short of a spike says so above the panel.",
    "inputs_I_literal": "The inputs of Scenario I in the paper-literal reading; as "
    "inputs_I_coupled.",
    "fig3_positions": "Scenario II: z, x and y of SMC-BS and backstepping against the "
    "stepping reference.",
    "fig4_angles": "Scenario II: roll, pitch and yaw; roll and pitch are set by each "
    "position loop (dotted: what it commanded).",
    "fig5_altitude": "Scenario III: the altitude step of SMC-BS and PID.",
    "fig6_angles": "Scenario IV, SMC-BS: the angles without (solid) and with noise and "
    "disturbance (darker, thinner); below, their difference against the settling band "
    "(green) from the end of the undisturbed transient (dashed line). A difference outside "
    "the band is visible in the settling metrics.",
    "fig7_altitude": "Scenario IV, SMC-BS: the altitude without and with the sin(2t) "
    "disturbance; below, the difference, as fig6_angles.",
    "sliding_IV": "Scenario IV, SMC-BS: the sliding variables s = ė + α e of roll, pitch, "
    "yaw [rad/s] and z [m/s], without and with noise and disturbance.",
    "inputs_IV": "Scenario IV, SMC-BS: the inputs without and with noise and disturbance "
    "(applied solid, command dashed where it differs); the bars mark rotor saturation.",
}
