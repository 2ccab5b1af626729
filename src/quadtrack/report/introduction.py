"""The opening of the report of ``quadtrack reproduce`` (the paper, the scenarios, the
controllers) and its closing glossary."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import quadtrack
from quadtrack.report.formatting import _fmt
from quadtrack.scenarios import Scenario


def _controllers_doc(directory: Path | None) -> str:
    """``docs/controllers.md`` as a link relative to the report's ``directory`` where the
    source checkout holds it (a report written inside the checkout, say to ``quadtrack-out``,
    links ``../docs/controllers.md``), else as the repository path."""
    doc = Path(quadtrack.__file__).resolve().parents[2] / "docs" / "controllers.md"
    if directory is None or not doc.is_file():
        return "`docs/controllers.md` of the quadtrack repository"
    link = Path(os.path.relpath(doc, Path(directory).resolve())).as_posix()
    return f"[docs/controllers.md]({link})"


# What each paper scenario asks of a controller, one clause (the numbers are the files' titles).
SCENARIO_PURPOSE = {
    "I": "regulation from a large tilt back to hover at the origin (Table 2 and Fig. 2)",
    "II": "tracking a sequence of position and yaw steps (Figs. 3 and 4)",
    "III": "an altitude step from the ground (Fig. 5)",
    "IV": "the attitude and altitude step of Figs. 6 and 7, once without and once with "
    "measurement noise on the angles and a sin(2t) disturbance on z",
}


CONTROLLER_LINES = {
    "smc-bs": "the paper's sliding-mode control with backstepping (SMC-BS), the law under test",
    "lqr": "a linear-quadratic regulator designed on the model linearised at hover",
    "backstepping": "integrator backstepping (Bouabdallah & Siegwart, 2005), the paper's "
    "reference [20]",
    "pid": "cascaded PID: a position loop commanding roll and pitch to an attitude loop",
}


def introduction(
    scenarios_: Mapping[str, Scenario], directory: Path | None = None
) -> list[tuple[str, str]]:
    """The report's opening: the paper, what is checked, the scenarios and the controllers
    (``directory``: where the report is written, for the link to the controllers' page)."""
    rows = []
    for name in ("I", "II", "III", "IV"):
        sc = scenarios_[name]
        x0 = sc.initial_state
        start = (
            f"starts at roll, pitch, yaw = {_fmt(x0[0])}, {_fmt(x0[2])}, {_fmt(x0[4])} rad and "
            f"x, y, z = {_fmt(x0[8])}, {_fmt(x0[10])}, {_fmt(x0[6])} m, at rest"
        )
        rows.append(
            f"**Scenario {name}**: {SCENARIO_PURPOSE[name]}. It {start}; in short: "
            f"{sc.title.split(': ', 1)[-1]}. Flown by {' and '.join(sc.controllers)} for "
            f"{sc.duration:g} s."
        )
    controllers = [f"**{c}**: {line}." for c, line in CONTROLLER_LINES.items()]
    ground = ground_sentence(scenarios_)
    return [
        ("h", "What this report is"),
        (
            "p",
            "The paper: *Tracking Control Design for Quadrotor Unmanned Aerial Vehicle* "
            "(the text the project works from gives its title, abstract and keywords — "
            "quadrotor UAV, backstepping control, sliding mode control, Lyapunov stability — "
            "but not its authors, journal or year). It proposes a sliding-mode controller "
            "built by backstepping for the position and attitude of a quadrotor, and claims "
            "from simulations that it settles faster than an LQR, with no overshoot, tracks "
            "better than classical backstepping, reaches an altitude in half the time of a "
            "PID, and that noise and a disturbance are invisible in its states.",
        ),
        (
            "p",
            "quadtrack simulates the paper's model (its typos corrected, each correction "
            "listed in `docs/paper-errata.md`) with the paper's vehicle (Table 1), flies the "
            "paper's four scenarios with each controller, and judges each claim by a stated "
            "rule that can go either way — twice: with every controller's default gains, and "
            "with every controller tuned by the same search. Below: the claims and verdicts, "
            "Table 2 and Figures 2–7 as quadtrack computes them, the same controllers flown "
            "on a plant they were not designed for (model mismatch), and the events the runs "
            "met (a rotor at its speed limit, a tilt clipped, …). Terms of art are explained "
            "in the glossary at the end.",
        ),
        ("h", "The scenarios and the controllers"),
        ("list", "\n".join(rows)),
        (
            "p",
            f"{ground} Each signal's reference is its target (a step at the times given); "
            "under position control roll and pitch have no reference of their own: the "
            "position loop sets them. The controllers, each described in "
            + _controllers_doc(directory)
            + ":",
        ),
        ("list", "\n".join(controllers)),
    ]


def ground_sentence(scenarios_: Mapping[str, Scenario]) -> str:
    """What the paper's scenarios fly over, from their files' ``[ground]``: none (the paper's
    model has no ground) or a ground plane (quadtrack.ground)."""
    names = ("I", "II", "III", "IV")
    off = [n for n in names if scenarios_[n].ground is None]
    parts = []
    if off:
        which = "all four scenarios" if len(off) == len(names) else "Scenario " + ", ".join(off)
        parts.append(
            f"The ground is off in {which}, as in the paper, whose model has none: a run "
            "may pass below z = 0 and fly on."
        )
    for n in names:
        g = scenarios_[n].ground
        if g is not None:
            parts.append(
                f"Scenario {n} flies over the ground at z = {_fmt(g.height)} m: touching it "
                f"faster than {_fmt(g.safe_speed)} m/s ends a run as crashed."
            )
    return " ".join(parts)


GLOSSARY = {
    "settling time": "the time after which a signal stays within 2 % of its step (the "
    "settling band) around its target; measured per step when a reference steps more than "
    "once.",
    "overshoot": "how far a signal goes past its target, in % of the step.",
    "steady-state error": "the distance from the target at the end of the run, in % of the step.",
    "coupled model": "the paper's model with its typos corrected: x and y move only by "
    "tilting the thrust (u_x, u_y follow from roll, pitch and yaw), as on a real quadrotor.",
    "paper-literal eq. (6) reading": "the model as the paper's eq. (6) and its controller "
    "design read it: u_x and u_y (the horizontal components of the thrust direction) are two "
    "extra, free inputs, so x and y move without tilting. Not physical, but the reading under "
    "which the paper's design and numbers make sense; reported beside the coupled model.",
    "position loop": "the outer part of a controller that turns a position error into the "
    "roll and pitch the inner (attitude) part must fly.",
    "tilt inversion": "solving for the roll and pitch that point the thrust along the "
    "direction (u_x, u_y) the position loop asks for. It has a solution only when "
    "u_x² + u_y² ≤ 1; 'thrust direction outside the tilt inversion' means the loop asked "
    "for more horizontal thrust than any tilt gives.",
    "tilt clamp": "the roll or pitch the position loop asks for, cut to the controller's "
    "largest allowed tilt.",
    "rotor saturation": "a rotor at a speed limit (or at 0 when the law would need it to "
    "pull): the applied thrust and torques then differ from the law's command.",
    "thrust floor": "the least total thrust a law allows itself (a fraction of the weight).",
    "thrust singularity": "cos φ cos θ near 0: the vehicle on its side, where thrust "
    "cannot hold altitude and the laws' 1/(cos φ cos θ) terms blow up.",
    "sliding variable": "in a sliding-mode controller, s = ė + α e for a tracking error e: "
    "the law drives s to 0, and on s = 0 the error decays as e' = −α e.",
    "boundary layer": "a band |s| < Φ in which the sliding-mode law's switching term sign(s) "
    "is replaced by the linear s/Φ (the law uses sat(s/Φ); the paper's sat is Φ = 1), "
    "trading a small error for no chattering.",
    "chattering": "fast switching of a sliding-mode command about s = 0.",
    "default and tuned gains": "default: each controller's gains as shipped; tuned: each "
    "controller's gains after the same optimisation (TPE, same objective, same trial budget) "
    "on Scenario I.",
    "Euler plant, rigid-body plant": "two models of the vehicle: the paper's equations in "
    "Euler angles with instant rotors, and a Newton–Euler rigid body with a quaternion, "
    "rotor gyroscopic torque and motor lag (used for the model-mismatch runs).",
    "verdict": "reproduced (the claim's rule holds with both gain sets), refuted (fails with "
    "both), depends on tuning (holds with one).",
    "floor (model mismatch)": "the smallest change a verdict counts as a difference between "
    "controllers: what the mismatch alone adds (the measurement delay and the motor lag, or "
    "the delay times the path's speed); changes closer together than the floor are ties.",
    "tau_m": "the motor time constant [s]: how slowly a rotor follows its commanded speed.",
    "envelope": "the bounds on the state (angles, rates, distances) beyond which a run is "
    "stopped as 'left the envelope' instead of simulated further.",
    "RMS position error": "the root mean square of the distance to the reference after the "
    "transient, for a path to follow.",
}


GLOSSARY_BLOCKS: list[tuple[str, str]] = [
    ("h", "Glossary"),
    ("list", "\n".join(f"**{term}**: {text}" for term, text in GLOSSARY.items())),
]
