"""The model-mismatch section's part on model predictive control: the MPC beside the LQR whose
Q and R it shares, both sampled at the MPC's own rate, on the Euler plant and again on the
mismatched rigid body.

The section's laws are sampled every millisecond on a measurement 2 ms old. The MPC solves one
QP per sample at its own rate (:class:`~quadtrack.controllers.MPCOptions`: 50 Hz), and the
sensor rule delays by whole control periods, so the shortest delay it can be given is one
period: 20 ms, ten times the laws'. Its rows are not ranked with the laws' for that reason.
The LQR flies again in the MPC's setting, and this part's verdict compares the two there: what
the MPC's horizon and constraints are worth under the same mismatch. Each row also gives the
controller's compute time per sample against the period.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from collections.abc import Mapping
from concurrent.futures import Executor
from typing import Any, cast

from quadtrack import scenarios
from quadtrack.controllers.vectorized import VectorizedController
from quadtrack.engine.result import SimResult, Status
from quadtrack.errors import ParameterError
from quadtrack.report.formatting import _fmt, _markdown_table, _ms
from quadtrack.report.mismatch import (
    MISMATCH_SCENARIOS,
    MismatchSetting,
    mismatch_rows,
    mismatch_setting,
    model_mismatch,
    run_mismatched,
)
from quadtrack.report.mismatch_ranking import _names
from quadtrack.scenarios import Scenario

MPC_CONTROLLERS = ("mpc", "lqr")  # the MPC and the LQR whose weights it shares


WITH_NMPC = ("mpc", "nmpc", "lqr")  # ``reproduce --nmpc``: the nonlinear MPC as well


# The solver each MPC needs, as (module, name, extra).
SOLVERS = {"mpc": ("osqp", "OSQP", "mpc"), "nmpc": ("casadi", "CasADi", "nmpc")}


MISSING_SOLVER = (
    "mpc needs OSQP, which the core install leaves out: pip install 'quadtrack[mpc]' "
    "(./scripts/run installs it)"
)


def missing(controllers: tuple[str, ...] = MPC_CONTROLLERS) -> str | None:
    """What this part needs to fly ``controllers`` and is not installed here, or None."""
    if importlib.util.find_spec("osqp") is None:
        return MISSING_SOLVER
    for name in controllers:
        module, solver, extra = SOLVERS.get(name, ("", "", ""))
        if module and importlib.util.find_spec(module) is None:
            return f"{name} needs {solver}: pip install 'quadtrack[{extra}]'"
    return None


def mpc_setting(scenario: Scenario) -> MismatchSetting:
    """The mismatch of this part for ``scenario``: the laws' plant, motor lag and delay asked
    for, at the control period of the scenario's MPC (its ``sample_rate``).

    The period must be a whole multiple of the scenario's step: the MPC plans at its own rate,
    which this part does not change behind the user's back.
    """
    mpc = cast(VectorizedController, scenario.controller("mpc"))
    rate = float(mpc.sample_rate)
    setting = mismatch_setting(scenario.dt, control_period=1.0 / rate)
    if abs(setting.control_period * rate - 1.0) > 1e-9:
        raise ParameterError(
            f"scenario {scenario.name!r}: the MPC's period 1/{_fmt(rate)} Hz is not a whole "
            f"multiple of dt = {_ms(scenario.dt)}"
        )
    return setting


def run_both(scenario: Scenario, name: str) -> tuple[SimResult, SimResult | None]:
    """Controller ``name`` (one of :data:`MPC_CONTROLLERS`) in ``scenario``, sampled at the
    MPC's period: on the Euler plant on the current measurement, then on the mismatched rigid
    body where that run completed (None where it did not: a controller that cannot fly the
    nominal plant has no change to measure, and a diverging MPC's solves are the slowest)."""
    setting = mpc_setting(scenario)
    euler = dataclasses.replace(scenario, control_period=setting.control_period).run(name)
    if euler.statuses()[0] is not Status.COMPLETED:
        return euler, None
    return euler, run_mismatched(scenario, name, setting)


def _builtin() -> dict[str, Scenario]:
    return {name: scenarios.load(name) for name in MISMATCH_SCENARIOS}


def start(
    pool: Executor | None,
    chosen: Mapping[str, Scenario] | None = None,
    controllers: tuple[str, ...] = MPC_CONTROLLERS,
) -> dict[tuple[str, str], Any]:
    """This part's runs of ``controllers`` in the ``chosen`` scenarios (default: the
    section's), keyed (scenario, controller): futures of :func:`run_both` in ``pool``'s
    processes, or its results run here without one; none where :func:`missing` says why."""
    if missing(controllers) is not None:
        return {}
    chosen = chosen or _builtin()
    jobs = [(name, c) for name in chosen for c in controllers]
    if pool is None:
        return {job: run_both(chosen[job[0]], job[1]) for job in jobs}
    return {job: pool.submit(run_both, chosen[job[0]], job[1]) for job in jobs}


def section(
    done: Mapping[tuple[str, str], tuple[SimResult, SimResult | None]],
    chosen: Mapping[str, Scenario] | None = None,
    controllers: tuple[str, ...] = MPC_CONTROLLERS,
) -> dict[str, Any]:
    """This part's numbers (results.json's ``model_mismatch["mpc"]``) from its runs of
    ``controllers`` in the ``chosen`` scenarios (:func:`start`, resolved), each run with its
    compute time; ``{"skipped": why}`` where it did not run."""
    why = missing(controllers)
    if why is not None or not done:
        return {"skipped": f"not run: {why or 'no runs'}"}
    chosen = chosen or _builtin()
    numbers = model_mismatch(
        chosen,
        {name: controllers for name in chosen},
        {job: runs[0] for job, runs in done.items()},
        {job: runs[1] for job, runs in done.items()},
        setting_for=mpc_setting,
        euler_sampled=True,
    )
    for name, sc in numbers["scenarios"].items():
        for row in sc["rows"]:
            for plant, run in zip(
                ("euler", "rigid_body"), done[name, row["controller"]], strict=True
            ):
                row[plant]["compute"] = None if run is None else run.metadata.get("compute")
    return numbers


def _compute_cell(run: Mapping[str, Any]) -> str:
    """A run's compute time per sample (median / worst) against its period; "compiled" for a
    law run inside the engine's loop, which has none of its own."""
    compute = run.get("compute")
    if run["status"] == "not_flown":
        return "—"
    if compute is None:
        return "compiled in the loop"
    return f"{_ms(compute['median_s'])} / {_ms(compute['max_s'])} of {_ms(compute['period_s'])}" + (
        "" if compute["real_time"] else " (not real time)"
    )


def blocks(numbers: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The report's blocks of this part: what it flies, a table per scenario, the verdicts."""
    head = [("h", "Model mismatch — model predictive control")]
    if "skipped" in numbers:
        return [*head, ("p", f"This part was {numbers['skipped']}.")]
    first = next(iter(numbers["scenarios"].values()))
    flown = [row["controller"] for row in first["rows"]]
    planners = [c for c in flown if c in SOLVERS]
    one = len(planners) == 1
    out = [
        *head,
        (
            "p",
            f"An MPC plans at its own rate, where the sensor rule's shortest delay is one "
            f"period, so {_names(planners)} {'is' if one else 'are'} not ranked with the laws "
            f"above: this part flies {'it' if one else 'them'} beside the LQR whose Q and R "
            f"{'it shares' if one else 'they share'}, all in the MPC's setting: "
            f"{first['changed']}. A controller whose Euler run does not "
            "complete is not flown on the rigid body. The verdicts rank the controllers of "
            "this part with each other; the tables give each run's compute time per sample "
            "(median / worst) against the period.",
        ),
    ]
    for name, sc in numbers["scenarios"].items():
        rows = mismatch_rows(sc)
        for row, stored in zip(rows, sc["rows"], strict=True):
            row["Euler run"] = stored["euler"]["summary"]
            row["compute, rigid body"] = _compute_cell(stored["rigid_body"])
        out += [
            (
                "p",
                f"**{sc['title']}** (Scenario {name}, {_fmt(float(sc['duration_s']))} s; "
                f"rigid-body runs: {sc['short']}).",
            ),
            ("table", _markdown_table(rows, list(rows[0]))),
            ("p", f"**Verdict, MPC part, Scenario {name}.** {sc['verdict']}"),
        ]
    out.append(("p", f"**Verdict, MPC part.** {numbers['overall']['verdict']}"))
    return out
