"""Plain-Python vectorised controllers in ``simulate``: the compiled law's run, sample by sample."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

import quadtrack as qt
from quadtrack.controllers import PD
from quadtrack.controllers.vectorized import NumpyPD, VectorizedController
from quadtrack.disturbances import Sinusoid
from quadtrack.errors import QuadtrackError
from quadtrack.wind import Dryden, Gust, Wind

N = 21


def _starts(n: int) -> np.ndarray:
    rng = np.random.default_rng(4)
    x0 = np.zeros((n, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.4, 0.4, (n, 3))
    x0[:, 6] = rng.uniform(-1.0, 1.0, n)
    return x0


def _close(a: qt.SimResult, b: qt.SimResult) -> None:
    # rtol 1e-12 is the two cosines' difference (np.cos against the compiled law's own)
    # grown over the run; atol for the values that pass through zero.
    for name in ("state", "inputs", "rotor_speeds", "final_state", "t_end"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=1e-12,
                                   err_msg=name)  # fmt: skip
    assert a.statuses() == b.statuses()
    assert np.array_equal(a.events, b.events)


@pytest.mark.parametrize(("plant", "record_every"), [("euler", 1), ("rigid-body", 3)])
def test_numpy_pd_at_100_hz_equals_the_compiled_pd_sampled_at_100_hz(
    plant: str, record_every: int
) -> None:
    reference = qt.Reference.constant(z=1.0, psi=0.3)
    common = {"initial_state": _starts(N), "n_runs": N, "duration": 1.5, "plant": plant,
              "reference": reference, "record_every": record_every}  # fmt: skip
    compiled = qt.simulate(PD(), control_period=0.01, **common)
    python = qt.simulate(NumpyPD(sample_rate=100.0), **common)
    _close(compiled, python)
    assert python.metadata["controller"] == "numpy-pd" and python.metadata["sample_rate"] == 100


def test_a_vectorised_controller_flies_in_the_compiled_laws_wind_and_disturbance() -> None:
    dryden = Dryden.low_altitude(3.0, 5.0)
    winds = [Wind(steady=(1.0 + 0.1 * k, 0.5, 0.0), gusts=(Gust(0.4, 0.3, (0.0, 2.0, 0.0)),),
                  dryden=dryden) for k in range(N)]  # fmt: skip
    # The paper's sin(2t) on every channel, each run its own phase and a bias on z.
    disturbances = [
        qt.Disturbance(bias={"z": 0.05 * k}, sinusoids=[
            Sinusoid(channel, 0.5, 2.0, 0.1 * k) for channel in ("phi", "theta", "psi", "z")
        ]) for k in range(N)
    ]  # fmt: skip
    common = {"initial_state": _starts(N), "n_runs": N, "duration": 1.5, "wind": winds,
              "disturbance": disturbances, "seed": 5, "record_every": 5,
              "plant": "rigid-body"}  # fmt: skip
    compiled = qt.simulate(PD(), control_period=0.01, **common)
    python = qt.simulate(NumpyPD(sample_rate=100.0), **common)
    assert python.wind is not None and compiled.wind is not None
    assert np.array_equal(python.wind, compiled.wind)  # the wind does not depend on the law
    _close(compiled, python)
    for name in ("wind", "disturbance"):  # each moved the vehicles
        without = qt.simulate(NumpyPD(sample_rate=100.0), **{**common, name: None})
        assert np.abs(without.state[:, -1] - python.state[:, -1]).max() > 1e-3, name


def test_noise_and_delay_are_measured_as_the_compiled_law_measures_them() -> None:
    """The run's own noise stream at each sample, through the same ring of delayed samples
    (per run delays 0 to 3 periods, the last step's measurement included)."""
    noise = qt.MeasurementNoise({"phi": 1e-3, "z": 1e-2, "dz": 1e-2}, sample_period=0.005)
    delays = [k % 4 for k in range(N)]
    common = {"initial_state": _starts(N), "n_runs": N, "duration": 1.005, "noise": noise,
              "seed": 7, "measurement_delay": delays,
              "reference": qt.Reference.constant(z=1.0)}  # fmt: skip
    compiled = qt.simulate(PD(), control_period=0.01, **common)
    python = qt.simulate(NumpyPD(sample_rate=100.0), **common)
    _close(compiled, python)
    # Noise and delay changed the runs: without them the runs are others.
    clean = qt.simulate(NumpyPD(sample_rate=100.0), **{**common, "noise": None,
                                                        "measurement_delay": 0})  # fmt: skip
    assert np.max(np.abs(clean.state - python.state)) > 1e-3


def test_runs_that_end_early_end_as_the_compiled_ones_do() -> None:
    x0 = _starts(N)
    x0[::3, 0] = 0.5  # these start beyond the envelope's reach and tip over
    x0[::3, 1] = 8.0
    common = {"initial_state": x0, "n_runs": N, "duration": 1.0, "envelope_deg": 30.0}
    compiled = qt.simulate(PD(), control_period=0.01, **common)
    python = qt.simulate(NumpyPD(), **common)
    assert qt.Status.LEFT_ENVELOPE in compiled.statuses()
    _close(compiled, python)


@dataclass
class _Recorder:
    """Hover thrust, no torque; records every call."""

    name: str = "recorder"
    sample_rate: float = 50.0
    calls: list[tuple[float, tuple[int, ...], tuple[int, ...]]] = field(default_factory=list)

    def start(self, params: qt.QuadrotorParams, n_runs: int) -> None:
        self.weight = params.m * params.g
        self.started = (params, n_runs)

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        self.calls.append((t, x.shape, ref.shape))
        return np.column_stack([np.full(len(x), self.weight), np.zeros((len(x), 3))])


def test_the_controller_is_called_once_per_sample_for_the_whole_batch() -> None:
    recorder = _Recorder()
    assert isinstance(recorder, VectorizedController)
    nominal = qt.QuadrotorParams.preset("os4")
    qt.simulate(recorder, n_runs=5, duration=0.5, nominal=nominal)
    assert recorder.started == (nominal, 5)
    assert [t for t, _, _ in recorder.calls] == pytest.approx(np.arange(26) * 0.02, abs=1e-15)
    assert {(x, ref) for _, x, ref in recorder.calls} == {((5, 12), (18,))}


@dataclass
class _Broken:
    name: str = "broken"
    sample_rate: float = 100.0

    def start(self, params: qt.QuadrotorParams, n_runs: int) -> None:
        pass

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return np.zeros((len(x), 3))


@pytest.mark.parametrize(
    ("controller", "options", "message"),
    [
        (_Broken(), {}, r"returned commands of shape \(2, 3\) at t = 0 s; expected \(2, 4\)"),
        (_Broken(sample_rate=0.0), {}, "sample_rate must be a number > 0"),
        (NumpyPD(), {"control_period": 0.02}, "contradicts the controller's sample_rate"),
        (NumpyPD(), {"gains": (1.0,)}, "gains= is not available"),
        (NumpyPD(), {"variant": "paper-literal"}, "needs a compiled law"),
    ],
)
def test_what_a_vectorised_controller_cannot_do_is_refused_in_one_line(
    controller: VectorizedController, options: dict[str, object], message: str
) -> None:
    with pytest.raises(QuadtrackError, match=message):
        qt.simulate(controller, n_runs=2, duration=0.1, **options)  # type: ignore[arg-type]
