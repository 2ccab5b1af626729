"""A scenario: the validated contents of a scenario file, and how one of its runs is simulated."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadtrack import controllers
from quadtrack.controllers import Controller, Entry
from quadtrack.disturbances import Disturbance, MeasurementNoise
from quadtrack.engine.result import SimResult
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.ground import Ground
from quadtrack.params import QuadrotorParams
from quadtrack.randomize import DEFAULT_SPREAD, Spread, check_reach
from quadtrack.references import Reference, Trajectory
from quadtrack.vehicles import PAPER
from quadtrack.wind import Wind


@dataclass(frozen=True)
class Case:
    """One variation of a scenario (e.g. without and with disturbance)."""

    name: str = "nominal"
    disturbance: Disturbance | None = None
    noise: MeasurementNoise | None = None


@dataclass(frozen=True)
class Tracking:
    """Settings of a scenario's tracking metrics (:func:`quadtrack.metrics.tracking_metrics`)."""

    transient: float = 3.0  # time excluded at the start [s]
    tolerance: float = 0.1  # position error counted as on the path [m]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; :meth:`run` simulates one controller in one case."""

    name: str
    title: str
    params: QuadrotorParams
    initial_state: np.ndarray
    reference: Reference | Trajectory
    duration: float
    dt: float
    integrator: str
    record_every: int
    control_period: float | None
    variant: str
    seed: int
    controllers: tuple[str, ...]
    gains: dict[str, dict[str, Any]]
    options: dict[str, dict[str, Any]]
    position_control: bool
    cases: tuple[Case, ...]
    feedforward: bool = True  # feed the reference's nominal attitude and input forward
    plant: str = "euler"  # what is simulated (quadtrack.plants)
    measurement_delay: int = 0  # control periods between a measurement and the law using it
    tracking: Tracking = Tracking()
    wind: Wind | None = None  # the air the runs fly in (quadtrack.wind); None: still air
    # The ground the runs rest on or crash into (quadtrack.ground); None: none. A scenario
    # file has one unless its [ground] table says enabled = false.
    ground: Ground | None = None
    spread: Spread = DEFAULT_SPREAD  # what a Monte Carlo campaign randomises
    mc_runs: int = 1000  # default campaign size
    mc_chunk: int = 500  # runs per chunk (one task, one file)
    bounds: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    # Where the vehicle's fields came from (quadtrack.vehicles.Provenance.describe).
    vehicle_origin: str = PAPER.describe()
    # The file's own controllers, named by references (quadtrack.controllers.resolve).
    custom: dict[str, Entry] = field(default_factory=dict)
    source: str = field(repr=False, default="")
    text: str = field(repr=False, default="")  # the file's text (identifies a campaign)

    def entry(self, name: str) -> Entry:
        """How controller ``name`` (a built-in one or the file's own) is built."""
        return controllers.resolve(name, self.custom)

    def controller(self, name: str) -> Controller:
        """The named controller with this scenario's gains and options."""
        entry = self.entry(name)
        defaults = {"position_control": self.position_control, "feedforward": self.feedforward}
        opts = {k: v for k, v in defaults.items() if k in entry.options}
        opts.update(self.options.get(name, {}))
        made: Controller = entry.make(self.gains.get(name), **opts)
        return made

    def adopting(self, chosen: Sequence[str]) -> tuple[Scenario, tuple[str, ...]]:
        """This scenario knowing the controllers ``chosen`` names (built-in names, the file's
        own or references from the working directory: ``--controllers``), and their names."""
        custom = dict(self.custom)
        names = []
        for text in dict.fromkeys(chosen):
            entry = controllers.resolve(text, custom)
            if entry.reference is not None:
                custom[own_name(entry, text, custom)] = entry
            names.append(entry.name)
        return dataclasses.replace(self, custom=custom), tuple(names)

    @property
    def is_tracking(self) -> bool:
        """Whether the reference is a path (tracking metrics apply), not per-channel segments."""
        return isinstance(self.reference, Trajectory)

    def run(
        self,
        name: str,
        case: Case | None = None,
        *,
        variant: str | None = None,
        vehicle: QuadrotorParams | None = None,
    ) -> SimResult:
        """Simulate controller ``name`` in ``case`` (default: the first case).

        ``vehicle`` flies instead of the scenario's own, which the controller is still
        designed for (a model mismatch).
        """
        chosen = case or self.cases[0]
        options = {**self.timing(), "variant": variant or self.variant}
        from quadtrack.engine.simulate import simulate

        return simulate(
            self.controller(name),
            params=vehicle or self.params,
            nominal=self.params,
            initial_state=self.initial_state,
            reference=self.reference,
            disturbance=chosen.disturbance,
            noise=chosen.noise,
            seed=self.seed,
            **options,
        )

    def step_metrics(self, result: SimResult, name: str) -> dict[str, dict[str, Any]]:
        """The step metrics of a run of controller ``name`` (as every command measures it:
        :func:`quadtrack.metrics.regulation_metrics`, roll and pitch as its position loop
        flies them)."""
        from quadtrack.metrics import regulation_metrics

        return regulation_metrics(result, self.initial_state, self.flies_position(name))

    def flies_position(self, name: str) -> bool:
        """Whether controller ``name`` flies x and y here (its position loop then sets roll
        and pitch: :func:`quadtrack.controllers.drives_position`)."""
        return controllers.drives_position(self.controller(name))

    def timing(self) -> dict[str, Any]:
        """The ``simulate`` arguments every run of this scenario shares: how it is integrated
        and recorded, on which plant, in which air, over which ground."""
        return {
            "wind": self.wind,
            "ground": self.ground,
            "duration": self.duration,
            "dt": self.dt,
            "integrator": self.integrator,
            "control_period": self.control_period,
            "measurement_delay": self.measurement_delay,
            "plant": self.plant,
            "variant": self.variant,
            "record_every": self.record_every,
        }


def on_plant(scenario: Scenario, plant: str) -> Scenario:
    """``scenario`` simulated on ``plant`` instead (``quadtrack run --plant``), checked as a
    file's ``plant`` key is."""
    from quadtrack import plants

    plants.check_plant(plant, scenario.variant)
    plants.check_motors(plant, [scenario.params], scenario.dt, scenario.integrator)
    moved = dataclasses.replace(scenario, plant=plant)
    if scenario.spread is not DEFAULT_SPREAD:  # the default spread: when a campaign starts
        check_spread(moved)
    return moved


def check_spread(scenario: Scenario) -> None:
    """Refuse a Monte Carlo spread of ``scenario`` whose extreme draws give a run that cannot
    fly or be simulated (:func:`quadtrack.randomize.check_reach`): a ``ParameterError``
    ``montecarlo.KEY: …``."""
    samples = 0  # control samples of the run (0: continuous control)
    if scenario.control_period is not None:
        steps = round(scenario.duration / scenario.dt)
        samples = steps // round(scenario.control_period / scenario.dt) + 1
    try:
        check_reach(
            scenario.spread,
            scenario.params,
            plant=scenario.plant,
            dt=scenario.dt,
            integrator=scenario.integrator,
            initial_state=scenario.initial_state,
            measurement_delay=scenario.measurement_delay,
            control_samples=samples,
        )
    except ParameterError as error:
        if scenario.spread is not DEFAULT_SPREAD:
            raise
        raise ParameterError(
            f"{error} (the default spreads: the scenario gives no [montecarlo] spreads)"
        ) from None


def own_name(entry: Entry, text: str, known: dict[str, Entry]) -> str:
    """The name a user's controller ``text`` is known by: its own, if no built-in controller
    and no other of ``known`` has it."""
    if entry.name in controllers.REGISTRY:
        raise ConfigurationError(
            f"controller {text!r} is named {entry.name!r}, as a built-in one is; give it a "
            "name of its own"
        )
    other = known.get(entry.name)
    if other is not None and other.reference != entry.reference:
        raise ConfigurationError(
            f"controllers {other.reference!r} and {text!r} are both named {entry.name!r}; "
            "give each a name of its own"
        )
    return entry.name


def run_label(controller: str, case: str) -> str:
    """The name of one run of a scenario, ``"CONTROLLER | CASE"`` (``"smc-bs | nominal"``).

    One form for every place a run is named: ``quadtrack run`` (text and ``--json``),
    ``run --mc-run``, the runs of a results file (``--save``, :func:`quadtrack.load_results`)
    and the entries of a Monte Carlo summary.
    """
    return f"{controller} | {case}"
