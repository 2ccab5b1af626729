"""``quadtrack warmup``: compile the built-in kernels once, so that no later command waits.

Every compiled loop lands in numba's on-disk cache (:mod:`quadtrack.compile_cache`). The
default set is what the built-in scenarios run: each scenario's controllers in each of its cases
and both model readings, as single runs (``run``, ``reproduce``, ``tune``) and as Monte Carlo
batches (``montecarlo``), and the runs of the reproduction's model-mismatch section (its MPC
part where OSQP is installed). ``everything`` adds every built-in law with every integrator
and both control modes.
Single runs and batches compile in two processes: numba keeps one cache index per compiled
function, so two processes compiling the same function would overwrite each other's index
entries.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from quadtrack.engine.tableau import SCHEMES


@dataclass(frozen=True)
class Job:
    """One kernel to compile, named by what runs it."""

    batch: bool  # a Monte Carlo batch (16 lanes, a vehicle per run) or a single run
    scenario: str  # a built-in scenario, or "" for a plain law x integrator x mode run
    controller: str
    case: int = 0
    variant: str = "coupled"
    integrator: str = "rk4"
    sampled: bool = False
    mismatch: bool = False  # the scenario on the reproduction's mismatched rigid body
    mpc_part: bool = False  # the scenario as the model-mismatch section's MPC part flies it

    def label(self) -> str:
        where = f"scenario {self.scenario} case {self.case} {self.variant}" if self.scenario else (
            f"{self.integrator} {'sampled' if self.sampled else 'continuous'}"
        )  # fmt: skip
        if self.mismatch:
            where = f"scenario {self.scenario} on the mismatched rigid body"
        if self.mpc_part:
            where = f"scenario {self.scenario} at the MPC's rate, both plants"
        return f"{self.controller} {'batch' if self.batch else 'single'} ({where})"


def jobs(everything: bool = False) -> list[Job]:
    """The kernels :func:`warm` compiles."""
    from quadtrack import controllers, scenarios

    found: list[Job] = []
    for name in scenarios.BUILTIN:
        scenario = scenarios.load(name)
        for controller in scenario.controllers:
            for case in range(len(scenario.cases)):
                for variant in dict.fromkeys((scenario.variant, "paper-literal", "coupled")):
                    found.append(Job(False, name, controller, case, variant))
                found.append(Job(True, name, controller, case, scenario.variant))
    from quadtrack.report import mismatch_mpc
    from quadtrack.report.reproduce import MISMATCH_CONTROLLERS, MISMATCH_SCENARIOS

    for name in MISMATCH_SCENARIOS:
        for controller in MISMATCH_CONTROLLERS:
            found.append(Job(False, name, controller, mismatch=True))
        if mismatch_mpc.missing() is None:
            found += [Job(False, name, c, mpc_part=True) for c in mismatch_mpc.MPC_CONTROLLERS]
    if everything:
        for controller in controllers.LAWS:
            for integrator in SCHEMES:
                for sampled in (False, True):
                    for batch in (False, True):
                        found.append(Job(batch, "", controller, integrator=integrator,
                                         sampled=sampled))  # fmt: skip
    return found


def _compile(job: Job) -> None:
    from quadtrack import controllers, montecarlo, scenarios
    from quadtrack.engine.simulate import simulate

    if job.scenario:
        scenario = scenarios.load(job.scenario)
        if job.mpc_part:
            from quadtrack.report import mismatch_mpc

            mismatch_mpc.run_both(scenario, job.controller)
        elif job.mismatch:
            from quadtrack.report import reproduce

            reproduce.run_mismatched(
                scenario, job.controller, reproduce.mismatch_setting(scenario.dt)
            )
        elif job.batch:
            montecarlo.simulate_runs(scenario, job.controller, job.case, 0, range(16), 1)
        else:
            scenario.run(job.controller, scenario.cases[job.case], variant=job.variant)
        return
    simulate(
        controllers.make(job.controller),
        initial_state=np.zeros((16, 12)) if job.batch else np.zeros(12),
        duration=0.02,
        integrator=job.integrator,
        control_period=0.01 if job.sampled else None,
        threads=1,
    )


def _compile_all(todo: list[Job]) -> list[tuple[str, float]]:
    done = []
    for job in todo:
        start = time.perf_counter()
        _compile(job)
        done.append((job.label(), time.perf_counter() - start))
    return done


def warm(everything: bool = False) -> list[tuple[str, float]]:
    """Compile (or find in the cache) every kernel of :func:`jobs`; ``(label, seconds)`` each."""
    todo = jobs(everything)
    groups = [[j for j in todo if not j.batch], [j for j in todo if j.batch]]
    with ProcessPoolExecutor(max_workers=2) as pool:
        return [line for lines in pool.map(_compile_all, groups) for line in lines]


def cache_folder() -> str:
    """Where the compiled kernels are kept."""
    from quadtrack.compile_cache import cache_dir

    return str(cache_dir())
