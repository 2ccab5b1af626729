"""The python-control export: the systems are quadtrack's model, named as quadtrack names it.

References: quadtrack's own right-hand sides and the independently typed eq. (3) of
test_dynamics; python-control's finite-difference linearisation of the exported nonlinear
system; python-control's ``lqr`` against the gains the LQR controller packs; and a closed loop
flown by python-control's integrator against the same loop flown by quadtrack's engine.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from typing import Any

import control
import numpy as np
import pytest

import quadtrack as qt
from quadtrack import _extras, dynamics, interop, plants
from quadtrack.controllers import LQR
from quadtrack.controllers.lqr import LQRGains, input_scales
from quadtrack.errors import ConfigurationError, MissingExtraError
from test_docs import ROOT, python_blocks
from test_dynamics import reference_derivative

# The paper's eq. (5) order, typed out rather than taken from quadtrack's constant.
EQ5 = ["phi", "dphi", "theta", "dtheta", "psi", "dpsi", "z", "dz", "x", "dx", "y", "dy"]
RIGID = ["x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
         "omega1", "omega2", "omega3", "omega4", "psi_c"]  # fmt: skip
OS4 = qt.QuadrotorParams.preset("os4")
# Hover needs sqrt(m g / 4 b) = 225.6 rad/s: limits that the random inputs below reach.
LIMITED = qt.QuadrotorParams.preset("os4", omega_min=100.0, omega_max=300.0)
LAGGED = qt.QuadrotorParams.preset("os4", tau_m=0.02)


def _states_and_inputs(rng: np.random.Generator, n_inputs: int = 4) -> tuple[Any, Any]:
    x = rng.normal(size=12) * [1, 2, 1, 2, 3, 2, 5, 2, 5, 2, 5, 2]
    u = np.array([rng.uniform(0, 15), *rng.normal(scale=0.05, size=2), rng.normal(scale=1e-3)])
    if n_inputs == 6:
        u = np.concatenate([u, rng.normal(scale=0.3, size=2)])
    return x, u


@pytest.mark.parametrize(
    ("params", "variant"),
    [(OS4, "coupled"), (LIMITED, "coupled"), (OS4, "paper-literal")],
    ids=["os4", "rotor-limits", "paper-literal"],
)
def test_euler_dynamics_is_the_models_derivative(params: qt.QuadrotorParams, variant: str) -> None:
    system = interop.to_nlsys(params, variant=variant)
    rng = np.random.default_rng(24)
    for _ in range(50):
        x, u = _states_and_inputs(rng, system.ninputs)
        t = rng.uniform(0.0, 10.0)  # the model is time-invariant
        f = system.dynamics(t, x, u)
        np.testing.assert_allclose(
            f, dynamics.derivatives(x, u, params, variant=variant), rtol=1e-12, atol=1e-12
        )
        if variant == "coupled" and not params.has_rotor_limits:
            np.testing.assert_allclose(f, reference_derivative(x, u, params), rtol=1e-12,
                                       atol=1e-12)  # fmt: skip
        np.testing.assert_array_equal(system.output(t, x, u), x)


def _rigid_states(rng: np.random.Generator, n: int) -> np.ndarray:
    quaternions = rng.normal(size=(n, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    return np.column_stack([
        rng.normal(scale=3.0, size=(n, 6)), quaternions, rng.normal(scale=2.0, size=(n, 3)),
        rng.uniform(150.0, 300.0, size=(n, 4)), rng.uniform(-4.0, 4.0, size=n),
    ])  # fmt: skip


@pytest.mark.parametrize("params", [OS4, LIMITED, LAGGED], ids=["os4", "rotor-limits", "lag"])
def test_rigid_body_dynamics_and_output_are_the_plants(params: qt.QuadrotorParams) -> None:
    system = interop.to_nlsys(params, "rigid-body")
    rng = np.random.default_rng(18)
    states = _rigid_states(rng, 50)
    for y in states:
        _, u = _states_and_inputs(rng)
        np.testing.assert_allclose(
            system.dynamics(0.0, y, u), plants.rigid_body_derivative(y, u, params)[0],
            rtol=1e-12, atol=1e-12,
        )  # fmt: skip
        np.testing.assert_allclose(system.output(0.0, y, u), plants.measure(y)[0], rtol=1e-12,
                                   atol=1e-12)  # fmt: skip
        # The engine measures a step's state after dividing the quaternion by its norm.
        drifted = y.copy()
        drifted[6:10] *= 1.01
        np.testing.assert_allclose(system.output(0.0, drifted, u), plants.measure(y)[0],
                                   rtol=1e-12, atol=1e-12)  # fmt: skip


def test_rigid_body_measures_the_eq5_state_it_starts_from() -> None:
    # Independent of the measurement's code: plants.initial_state builds the quaternion and
    # body rates of an eq. (5) state, and the output must give that state back.
    x0 = np.array([0.3, 0.2, -0.4, -0.1, 2.0, 0.5, 1.0, -0.3, 2.0, 0.7, -1.0, 0.4])
    system = interop.to_nlsys(OS4, "rigid-body")
    y0 = plants.initial_state("rigid-body", x0[None], [OS4])[0]
    np.testing.assert_allclose(system.output(0.0, y0, np.zeros(4)), x0, rtol=1e-12, atol=1e-12)


def test_signals_are_named_as_quadtrack_names_them() -> None:
    euler = interop.to_nlsys(OS4, name="quad")
    assert euler.name == "quad"
    assert euler.state_labels == EQ5
    assert euler.output_labels == EQ5
    assert euler.input_labels == ["U1", "U2", "U3", "U4"]
    literal = interop.to_nlsys(OS4, variant="paper-literal")
    assert literal.input_labels == ["U1", "U2", "U3", "U4", "u_x", "u_y"]
    rigid = interop.to_nlsys(OS4, "rigid-body")
    assert rigid.state_labels == RIGID
    assert rigid.output_labels == EQ5
    assert rigid.input_labels == ["U1", "U2", "U3", "U4"]
    hover = interop.linearize(OS4, name="hover")
    assert (hover.name, hover.state_labels, hover.output_labels) == ("hover", EQ5, EQ5)
    assert hover.input_labels == ["U1", "U2", "U3", "U4"]
    assert interop.linearize(OS4, variant="paper-literal").input_labels == literal.input_labels


@pytest.mark.parametrize("variant", ["coupled", "paper-literal"])
def test_linearisation_is_the_nlsys_linearised_by_python_control(variant: str) -> None:
    # python-control differentiates the exported nonlinear system numerically about the same
    # point; hover must be an equilibrium of it.
    system = interop.to_nlsys(OS4, variant=variant)
    u0 = dynamics.hover_inputs(OS4, variant)
    np.testing.assert_allclose(system.dynamics(0.0, np.zeros(12), u0), 0.0, atol=1e-15)
    numeric = control.linearize(system, np.zeros(12), u0)
    exported = interop.linearize(OS4, variant=variant)
    for name in "ABCD":
        expected = getattr(numeric, name)
        # python-control's forward differences of step 1e-6 are off by the truncation error
        # 1e-6 |f''| / 2 <= 4.9e-6 (the altitude row's g cos(phi) cos(theta)) and about 1e-9 of
        # rounding; an error in any Jacobian entry of the model's size is far above 1e-5.
        np.testing.assert_allclose(getattr(exported, name), expected, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(exported.C, np.eye(12))
    np.testing.assert_array_equal(exported.D, 0.0)


@pytest.mark.parametrize("params", [qt.QuadrotorParams.preset("paper"), OS4], ids=["paper", "os4"])
@pytest.mark.parametrize("variant", ["coupled", "paper-literal"])
def test_control_lqr_on_the_export_gives_the_controllers_gains(
    params: qt.QuadrotorParams, variant: str
) -> None:
    gains = LQRGains(q=(50.0, 2.0, 80.0, 1.0, 30.0, 0.5, 120.0, 3.0, 60.0, 5.0, 90.0, 2.0))
    # The controller weighs each input by the acceleration it buys on this vehicle.
    r = tuple(np.multiply(gains.r, input_scales(params))) + (
        gains.r_literal if variant == "paper-literal" else ()
    )
    k, _, e = control.lqr(interop.linearize(params, variant=variant), np.diag(gains.q),
                          np.diag(r))  # fmt: skip
    # What the compiled law multiplies the state error by: K row-major after m g.
    packed = LQR(gains=gains).bind(params, variant).gains[1:73].reshape(6, 12)
    np.testing.assert_allclose(packed[: len(r)], k, rtol=1e-10, atol=1e-10 * np.abs(k).max())
    assert np.all(np.asarray(e).real < 0)


def test_closed_loop_in_python_control_flies_as_quadtracks_lqr() -> None:
    # u = ud - K (x - xd) about hover, built and integrated by python-control on the exported
    # plant, against the LQR controller (hover input, no feed-forward) on quadtrack's engine.
    params = OS4
    k, _, _ = control.lqr(interop.linearize(params), np.diag(LQRGains().q),
                          np.diag(np.multiply(LQRGains().r, input_scales(params))))  # fmt: skip
    _, closed = control.create_statefbk_iosystem(interop.to_nlsys(params), k)
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6]] = (0.3, -0.2, 0.4, -0.5)
    t = np.linspace(0.0, 3.0, 301)
    setpoint = np.concatenate([np.zeros(12), dynamics.hover_inputs(params)])
    theirs = control.input_output_response(
        closed, t, np.repeat(setpoint[:, None], t.size, axis=1), x0,
        solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13},
    )  # fmt: skip
    ours = qt.simulate(LQR(feedforward=False), params=params, initial_state=x0, duration=3.0,
                       dt=1e-3, record_every=10)  # fmt: skip
    # RK4 at 1 ms and solve_ivp at 1e-11 agree to about 3e-11 here; 1e-8 is the sum of both
    # schemes' errors with room, and far below the 0.3 rad the loop corrects.
    np.testing.assert_allclose(theirs.states.T, ours.state, rtol=0, atol=1e-8)
    assert np.abs(ours.state[-1, [0, 2, 4]]).max() < 0.05  # and the loop did act


def test_rigid_body_closed_loop_in_python_control_is_the_engines_continuous_system() -> None:
    # The same LQR about hover, fed the rigid body's measured outputs, on a lagged vehicle:
    # python-control's solution is the continuous one, and the engine's RK4 must converge to
    # it at fourth order (its own settling of the quaternion after each step changes nothing
    # of that order).
    params = LAGGED
    k, _, _ = control.lqr(interop.linearize(params), np.diag(LQRGains().q),
                          np.diag(np.multiply(LQRGains().r, input_scales(params))))  # fmt: skip
    u0 = dynamics.hover_inputs(params)
    law = control.nlsys(None, lambda t, x, u, _: u0 - k @ u, inputs=EQ5,
                        outputs=["U1", "U2", "U3", "U4"], name="lqr")  # fmt: skip
    vehicle = interop.to_nlsys(params, "rigid-body", name="vehicle")
    loop = control.interconnect([vehicle, law], inputs=[], outputs=EQ5)
    x0 = np.zeros(12)
    x0[[0, 2, 4, 6]] = (0.3, -0.2, 0.4, -0.5)
    y0 = plants.initial_state("rigid-body", x0[None], [params])[0]
    t = np.linspace(0.0, 3.0, 301)
    response = control.input_output_response(
        loop, t, 0.0, y0, solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13}
    )
    theirs = np.asarray(response.outputs).T
    errors = [
        np.abs(qt.simulate(LQR(feedforward=False), params=params, plant="rigid-body",
                           initial_state=x0, duration=3.0, dt=dt, record_every=every).state
               - theirs).max()
        for dt, every in ((1e-3, 10), (5e-4, 20))
    ]  # fmt: skip
    # Measured: 1.05e-8 and 6.4e-10, a ratio of 16.3 = 2^4.
    assert errors[1] < 2e-9
    assert 12.0 < errors[0] / errors[1] < 20.0


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: interop.to_nlsys(OS4, plant="quaternion"),
         "unknown plant 'quaternion'; allowed: euler, rigid-body"),
        (lambda: interop.to_nlsys(OS4, "rigid-body", variant="paper-literal"),
         "variant 'paper-literal' is a variant of the euler plant; the rigid-body plant takes "
         "variant 'coupled'"),
        (lambda: interop.to_nlsys(OS4, variant="literal"),
         "unknown model variant 'literal'; allowed: coupled, paper-literal"),
        (lambda: interop.to_nlsys(OS4, "rigid-body", variant="literal"),
         "unknown model variant 'literal'; allowed: coupled, paper-literal"),
        (lambda: interop.to_nlsys(LAGGED),
         "tau_m = 0.02 s needs plant 'rigid-body': the euler plant is the paper's model, with "
         "instant rotors (tau_m = 0)"),
        (lambda: interop.to_nlsys("os4"), "params must be a QuadrotorParams, got str"),
        (lambda: interop.linearize(OS4, at="trim"),
         "at: unknown operating point 'trim'; allowed: hover"),
        (lambda: interop.linearize(OS4, at=np.zeros(12)),
         "at: unknown operating point ndarray; allowed: hover"),
        (lambda: interop.linearize(OS4, variant="literal"),
         "unknown model variant 'literal'; allowed: coupled, paper-literal"),
        (lambda: interop.linearize(None), "params must be a QuadrotorParams, got NoneType"),
    ],
    ids=["plant", "rigid-variant", "variant", "rigid-unknown-variant", "lag-on-euler", "params",
         "at", "at-array", "linearize-variant", "linearize-params"],
)  # fmt: skip
def test_bad_arguments_get_one_line(call: Any, message: str) -> None:
    with pytest.raises(ConfigurationError) as raised:
        call()
    assert str(raised.value) == message


def test_linearisation_keeps_to_the_euler_model_with_motor_lag() -> None:
    # As the LQR controller designs for a lagged vehicle: the rotors taken as instant.
    np.testing.assert_array_equal(interop.linearize(LAGGED).A, interop.linearize(OS4).A)


def test_a_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    real = _extras.importlib.import_module

    def without_control(name: str) -> Any:
        if name == "control" or name.startswith("control."):
            raise ImportError(name)
        return real(name)

    monkeypatch.setattr(_extras.importlib, "import_module", without_control)
    for call in (lambda: interop.to_nlsys(OS4), lambda: interop.linearize(OS4)):
        with pytest.raises(MissingExtraError) as raised:
            call()
        assert str(raised.value) == (
            "control is needed for this command: pip install 'quadtrack[control]'"
        )


def test_importing_the_module_loads_neither_control_nor_numba() -> None:
    probe = "import quadtrack.interop, sys, json\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=120)  # fmt: skip
    loaded = set(json.loads(done.stdout.strip().splitlines()[-1])) & {"control", "numba"}
    assert not loaded, sorted(loaded)


def test_the_worked_example_runs_and_prints_what_the_doc_shows(
    capsys: pytest.CaptureFixture[str],
) -> None:
    doc = ROOT / "docs" / "interop.md"
    (example,) = python_blocks(doc)
    exec(compile(example, str(doc), "exec"), {"__name__": "doc_example"})
    printed = capsys.readouterr().out.splitlines()
    shown = re.findall(r"```text\n(.*?)```", doc.read_text(encoding="utf-8"), flags=re.S)[0]
    number = r"-?\d+\.?\d*(?:e[+-]\d+)?"
    for ours, theirs in zip(printed, shown.splitlines(), strict=True):
        assert re.sub(number, "#", ours) == re.sub(number, "#", theirs), ours
        # The differences of the two loops (1e-11, RK4's error) may move in their last digits
        # on another machine's rounding; every other number is rounded where it is printed.
        np.testing.assert_allclose(
            [float(v) for v in re.findall(number, ours)],
            [float(v) for v in re.findall(number, theirs)], rtol=1e-3, atol=1e-13,
        )  # fmt: skip
