"""Linear model predictive control about hover, with the rotor limits and a tilt bound honoured.

The model is :func:`quadtrack.dynamics.linearize` at hover (coupled variant), discretised
exactly for a zero-order hold over the sample period ``h`` (:func:`discretize`). In the error
coordinates ``e = X − X_ref`` and ``v = U − U_ref`` (``X_ref`` the reference's values and rates,
``U_ref`` the reference's nominal input, or hover without feed-forward) the controller solves,
once per run and sample,

    minimise   Σ_{k<N} (e_kᵀ Q e_k + v_kᵀ R v_k) + e_Nᵀ P e_N
    subject to e_{k+1} = A_d e_k + B_d v_k,   e_0 = measured error,
               ω_min² ≤ M⁻¹ (U_ref + v_k) ≤ ω_max²   (k < N; M the mixer, U = M Ω²),
               |φ_ref + e_φ,k|, |θ_ref + e_θ,k| ≤ tilt   (k = 1 … N),

with ``Q``, ``R`` the LQR's weights and ``P`` the discrete Riccati solution (so that, where no
constraint is active, the first move is the discrete LQR's), and applies ``U_ref + v_0``. The
reference is held over the horizon (as the LQR holds it). The QP is sparse in the stacked
states and inputs and solved by OSQP; only its bounds change between runs and samples, so one
factorisation serves the whole batch. Each run's solve is warm-started from its own last
solution shifted by one sample. Before solving, the discrete LQR rollout from each run's state
is checked against the constraints (one matrix product for the batch): where it meets them all
it *is* the QP's solution, and no QP is solved (``unconstrained_first``). A solve that does not
end ``solved`` replays the run's last feasible plan (then, once that is used up, the discrete
LQR move brought inside the rotor limits) and records an :class:`MPCEvent`.
Derivation: ``docs/derivations/mpc.md``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy import sparse

from quadtrack import dynamics
from quadtrack._extras import require
from quadtrack.controllers.lqr import input_scales
from quadtrack.controllers.mpc_options import MPCOptions
from quadtrack.errors import ConfigurationError, ParameterError
from quadtrack.layout import (
    C_A1,
    C_A2,
    C_A3,
    C_A4,
    C_A5,
    C_BX,
    C_BY,
    C_BZ,
    C_F1,
    C_F2,
    C_F3,
    C_F4,
    C_F5,
    C_F6,
    coefficients,
)
from quadtrack.params import QuadrotorParams

# Positions in the 18-long reference (channels phi, theta, psi, z, x, y × value, rate,
# acceleration) of the 12 states in eq. (5) order: each channel's value and rate.
STATE_OF_REFERENCE = np.array([0, 1, 3, 4, 6, 7, 9, 10, 12, 13, 15, 16])
TILT_STATES = (0, 2)  # phi, theta in eq. (5) order
ROTOR_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0])  # spin directions in Omega_r (dynamics.py)
SOLVED = 1  # OSQP's status value for "solved" (osqp.SolverStatus.OSQP_SOLVED)
UNCONSTRAINED = 0  # no QP solved: the unconstrained optimum met every constraint (OSQP: unused)
NON_FINITE = -1  # no QP solved: the measured state was not finite


@dataclass(frozen=True)
class MPCEvent:
    """A sample at which a run's QP did not end ``solved`` and a fallback was applied."""

    t: float  # sample time [s]
    run: int  # run index in the batch
    status: str  # OSQP's status text, e.g. "primal infeasible"
    action: str  # "last_plan": the stored plan's next move; "lqr": the discrete LQR move


def discretize(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ``ẋ = A x + B u`` over ``h`` [s].

    ``exp([[A, B], [0, 0]] h) = [[A_d, B_d], [0, I]]``: the input held over the period.

    Returns
    -------
    A_d : ndarray, shape (n, n)
    B_d : ndarray, shape (n, m)
    """
    from scipy.linalg import expm

    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    phi = expm(block * h)
    return phi[:n, :n], phi[:n, n:]


def discrete_lqr(
    a_d: np.ndarray, b_d: np.ndarray, q: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``K, P`` of the infinite-horizon discrete LQR: ``P`` solves the DARE and
    ``K = (R + B_dᵀ P B_d)⁻¹ B_dᵀ P A_d`` (the move is ``v = −K e``)."""
    from scipy.linalg import solve_discrete_are

    p = solve_discrete_are(a_d, b_d, q, r)
    k = np.linalg.solve(r + b_d.T @ p @ b_d, b_d.T @ p @ a_d)
    return k, p


def mixer_matrix(params: QuadrotorParams) -> np.ndarray:
    """``M`` with ``U = M (Ω1², Ω2², Ω3², Ω4²)`` (:func:`quadtrack.dynamics.unmix`), (4, 4)."""
    # Columns are unmix of unit squared speeds: unmix is linear in the squares.
    return np.stack([dynamics.unmix(np.sqrt(np.eye(4)[i]), params) for i in range(4)], axis=1)


@lru_cache(maxsize=16)
def _vehicle_constants(params: QuadrotorParams) -> tuple[np.ndarray, np.ndarray]:
    """The model's coefficient vector and ``M⁻¹`` (read-only): once per vehicle, not per
    sample (building them took most of a sample's time)."""
    c, to_squares = coefficients(params), np.linalg.inv(mixer_matrix(params))
    c.setflags(write=False)
    to_squares.setflags(write=False)
    return c, to_squares


def nominal_input(ref: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """The input that holds the model on the reference, ``(U1, U2, U3, U4)`` [N, N, N, N m].

    ``U1 = m |p̈ + D ṗ + g e3|``: the thrust the path's acceleration and drag need. U2-U4 solve
    the model's attitude equations at the reference's angles, rates and accelerations,

        φ̈ = a1 θ̇ψ̇ − a2 θ̇ Ω_r + (l/Ix) U2 − f1 φ̇,   θ̈ = a3 φ̇ψ̇ + a4 φ̇ Ω_r + (l/Iy) U3 − f2 θ̇,
        ψ̈ = a5 φ̇θ̇ + U4/Iz − f3 ψ̇,

    linear in U but for the rotor-speed sum ``Ω_r = Σ ∓ sqrt(W_i)`` (``W = M⁻¹ U``, signs
    ``(−, +, −, +)``), a small coupling: fixed-point steps converge geometrically and stop once
    below 1e-13 of the hover thrust (or after 10). NumPy only, so that a call costs microseconds
    and never waits for the compiled model to load.
    """
    c, to_squares = _vehicle_constants(params)
    drag = np.array([c[C_F5], c[C_F6], c[C_F4]])
    accel = ref[[14, 17, 11]] + drag * ref[[13, 16, 10]] + np.array([0.0, 0.0, params.g])
    u1 = params.m * params.g * float(np.linalg.norm(accel)) / params.g  # exactly m g at rest
    dphi, dtheta, dpsi = ref[1], ref[4], ref[7]
    v_phi = ref[2] - c[C_A1] * dtheta * dpsi + c[C_F1] * dphi
    v_theta = ref[5] - c[C_A3] * dphi * dpsi + c[C_F2] * dtheta
    u = np.array([u1, v_phi / c[C_BX], v_theta / c[C_BY], (ref[8] - c[C_A5] * dphi * dtheta
                  + c[C_F3] * dpsi) / c[C_BZ]])  # fmt: skip
    for _ in range(10):
        omega_r = float(ROTOR_SIGNS @ np.sqrt(np.maximum(to_squares @ u, 0.0)))
        roll_pitch = np.array([(v_phi + c[C_A2] * dtheta * omega_r) / c[C_BX],
                               (v_theta - c[C_A4] * dphi * omega_r) / c[C_BY]])  # fmt: skip
        change = float(np.max(np.abs(roll_pitch - u[1:3])))
        u[1:3] = roll_pitch
        if change < 1e-13 * params.m * params.g:
            break
    return u


def _shift(solution: np.ndarray, blocks: tuple[tuple[int, int, int], ...]) -> np.ndarray:
    """One sample later: each ``(start, count, width)`` block of stages moves up one stage and
    repeats its last (what a warm start guesses for the stage that enters the horizon)."""
    out = solution.copy()
    for start, count, width in blocks:
        stages = solution[start : start + count * width].reshape(count, width)
        out[start : start + (count - 1) * width] = stages[1:].ravel()
    return out


class LinearMPC:
    """Hover-linearised MPC, one sparse QP per run and sample (module docstring).

    The engine calls :meth:`start` once with the design vehicle and the batch size, then the
    object once per sample for all runs. After a run, :attr:`solve_times` and
    :attr:`statuses` hold one entry per sample and run, and :attr:`events` the fallbacks.
    """

    def __init__(self, options: MPCOptions | None = None, name: str = "mpc") -> None:
        self.options = options or MPCOptions()
        self.name = name
        self.sample_rate = self.options.sample_rate
        self.events: list[MPCEvent] = []
        self._times: list[np.ndarray] = []
        self._sample_times: list[float] = []
        self._statuses: list[np.ndarray] = []
        self._solver: Any = None
        self._n_runs = 0

    def __eq__(self, other: object) -> bool:
        """Configured alike: the same class, name and options (as the compiled laws' dataclasses
        compare), whatever either has solved so far."""
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, LinearMPC)
        return (self.name, self.options) == (other.name, other.options)

    __hash__ = None  # type: ignore[assignment]  # mutable: solves change its records

    @property
    def solve_times(self) -> np.ndarray:
        """Wall time of each run's move [s], shape (n_samples, n_runs): its share of the batch's
        unconstrained check, plus its QP's update, warm start and solve where it needed one."""
        return np.array(self._times).reshape(len(self._times), self._n_runs)

    @property
    def plans(self) -> np.ndarray:
        """Each run's last feasible plan, the inputs ``U_0 … U_{N−1}`` it found for its horizon
        [N, N, N, N m], shape (n_runs, N, 4) (hover before the first)."""
        return self._plans.copy()

    @property
    def sample_times(self) -> np.ndarray:
        """Wall time of each call for the whole batch [s], shape (n_samples,): the runs' moves
        and what they share (the nominal input, the bounds)."""
        return np.array(self._sample_times)

    @property
    def statuses(self) -> np.ndarray:
        """How each run's move was found, shape (n_samples, n_runs): OSQP's status value
        (:data:`SOLVED`, 3 primal infeasible, 7 iteration limit, …), :data:`UNCONSTRAINED` or
        :data:`NON_FINITE`."""
        return np.array(self._statuses, dtype=int).reshape(len(self._statuses), self._n_runs)

    def start(self, params: QuadrotorParams, n_runs: int) -> None:
        """Linearise, discretise and set up the QP for ``params``; clear the records."""
        if not isinstance(params, QuadrotorParams):
            raise ConfigurationError(
                f"params must be a QuadrotorParams, got {type(params).__name__}"
            )
        if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
            raise ParameterError(f"n_runs must be an integer >= 1, got {n_runs!r}")
        opts = self.options
        self.params, self._n_runs = params, n_runs
        self.hover = dynamics.hover_inputs(params)
        a, b = dynamics.linearize(np.zeros(12), self.hover, params)
        self.a_d, self.b_d = discretize(a, b, 1.0 / opts.sample_rate)
        # R as the LQR weighs it: rescaled to the vehicle, the same accelerations on each.
        q = np.diag(opts.weights.q)
        r = np.diag(np.multiply(opts.weights.r, input_scales(params)))
        self.k_d, self.p_terminal = discrete_lqr(self.a_d, self.b_d, q, r)
        # Squared-speed rows in units of the hover square, so OSQP's tolerances are relative.
        w_hover = params.hover_rotor_speed**2
        self._rotor_rows = np.linalg.inv(mixer_matrix(params)) / w_hover
        low = (params.omega_min or 0.0) ** 2 / w_hover + opts.rotor_margin
        high = math.inf if params.omega_max is None else params.omega_max**2 / w_hover
        self._rotor_bounds = (low, high - opts.rotor_margin)
        self._setup_qp(q, r)
        n = self._n_vars
        self._primal = np.zeros((n_runs, n))
        self._dual = np.zeros((n_runs, self._n_rows))
        self._plans: np.ndarray = np.tile(self.hover, (n_runs, opts.horizon, 1))
        self._plan_age = np.full(n_runs, opts.horizon)  # no plan yet: the LQR move is next
        self.events, self._times, self._statuses, self._sample_times = [], [], [], []

    def _matrices(self, q: np.ndarray, r: np.ndarray) -> tuple[Any, Any]:
        """The horizon stacked into OSQP's ``min ½ zᵀ P z  s.t.  l ≤ A z ≤ u``,
        ``z = (e_0 … e_N, v_0 … v_{N−1})``, for the present ``A_d``, ``B_d``, ``P``: P and A."""
        horizon = self.options.horizon
        nx, nu = 12, 4
        n_states = nx * (horizon + 1)
        hessian = sparse.block_diag(
            [sparse.kron(sparse.eye(horizon), q), self.p_terminal,
             sparse.kron(sparse.eye(horizon), r)],
            format="csc",
        )  # fmt: skip
        # e_{k+1} = A_d e_k + B_d v_k as rows −e_{k+1} + A_d e_k + B_d v_k = 0, and −e_0 = −e.
        dynamics_rows = sparse.hstack(
            [
                sparse.kron(sparse.eye(horizon + 1), -sparse.eye(nx))
                + sparse.kron(sparse.eye(horizon + 1, k=-1), self.a_d),
                sparse.kron(sparse.vstack([sparse.csc_matrix((1, horizon)), sparse.eye(horizon)]),
                            self.b_d),
            ]
        )  # fmt: skip
        rotor_rows = sparse.hstack(
            [sparse.csc_matrix((nu * horizon, n_states)),
             sparse.kron(sparse.eye(horizon), self._rotor_rows)]
        )  # fmt: skip
        pick = np.zeros((2, nx))
        pick[0, TILT_STATES[0]] = pick[1, TILT_STATES[1]] = 1.0
        tilt_rows = sparse.hstack(
            [sparse.csc_matrix((2 * horizon, nx)), sparse.kron(sparse.eye(horizon), pick),
             sparse.csc_matrix((2 * horizon, nu * horizon))]
        )  # fmt: skip
        return hessian, sparse.vstack([dynamics_rows, rotor_rows, tilt_rows], format="csc")

    def _set_rollout(self, constraints: Any) -> None:
        """The unconstrained optimum's map from ``e_0`` and its inequality rows."""
        horizon, nx = self.options.horizon, 12
        # Without constraints the optimum from e_0 is the discrete LQR rollout (the DARE cost-to-go
        # makes the horizon's optimum the infinite one's): z = rollout e_0, and its inequality
        # rows are G e_0. Where G e_0 is within the bounds it is the QP's unique solution.
        closed_loop = self.a_d - self.b_d @ self.k_d
        powers = [np.eye(nx)]
        for _ in range(horizon):
            powers.append(closed_loop @ powers[-1])
        moves = [-self.k_d @ power for power in powers[:-1]]
        self._rollout = np.vstack(powers + moves)
        self._rollout_rows = constraints[nx * (horizon + 1) :] @ self._rollout

    def _setup_qp(self, q: np.ndarray, r: np.ndarray) -> None:
        """Set OSQP up with the QP of :meth:`_matrices` (one factorisation for the batch)."""
        horizon, nx, nu, n_states = self.options.horizon, 12, 4, 12 * (self.options.horizon + 1)
        hessian, constraints = self._matrices(q, r)
        self._n_vars, self._n_rows = constraints.shape[1], constraints.shape[0]
        self._set_rollout(constraints)
        self._blocks = {
            "primal": ((0, horizon + 1, nx), (n_states, horizon, nu)),
            "dual": ((0, horizon + 1, nx), (n_states, horizon, nu),
                     (n_states + nu * horizon, horizon, 2)),
        }  # fmt: skip
        self._lower = np.zeros(self._n_rows)
        self._upper = np.zeros(self._n_rows)
        osqp = require("osqp", "mpc")
        self._solver = osqp.OSQP()
        opts = self.options
        self._solver.setup(
            sparse.triu(hessian, format="csc"), np.zeros(self._n_vars), constraints,
            self._lower, self._upper, eps_abs=opts.eps_abs, eps_rel=opts.eps_rel,
            max_iter=opts.max_iter, polishing=opts.polishing, warm_starting=True, verbose=False,
        )  # fmt: skip

    def _linearise(self, ref: np.ndarray, u_ref: np.ndarray) -> None:
        """Nothing: the model is the hover linearisation (a subclass may move it)."""

    def _bounds(self, ref: np.ndarray, u_ref: np.ndarray) -> None:
        """The rotor and tilt rows' bounds for this sample (the reference held over N)."""
        horizon, rows = self.options.horizon, 12 * (self.options.horizon + 1)
        rotor_ref = self._rotor_rows @ u_ref
        low, high = self._rotor_bounds
        tilt = math.radians(self.options.max_tilt_deg)
        angles = ref[[0, 3]]
        tilt_rows = rows + 4 * horizon
        # Stage-by-stage views of the bound vectors: one broadcast assignment each.
        self._lower[rows:tilt_rows].reshape(horizon, 4)[:] = low - rotor_ref
        self._upper[rows:tilt_rows].reshape(horizon, 4)[:] = high - rotor_ref
        self._lower[tilt_rows:].reshape(horizon, 2)[:] = -tilt - angles
        self._upper[tilt_rows:].reshape(horizon, 2)[:] = tilt - angles

    def __call__(self, t: float, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Commands for every run at sample time ``t``.

        Parameters
        ----------
        t : float
            Sample time [s].
        x : ndarray, shape (n_runs, 12)
            Measured states in eq. (5) order [rad, rad/s, m, m/s].
        ref : ndarray, shape (18,)
            The reference at ``t``: channels (phi, theta, psi, z, x, y) × (value, rate,
            acceleration).

        Returns
        -------
        ndarray, shape (n_runs, 4)
            ``(U1, U2, U3, U4)`` [N, N, N, N m].
        """
        if self._solver is None:
            raise ConfigurationError("LinearMPC.start(params, n_runs) must be called first")
        called = time.perf_counter()
        states = np.asarray(x, dtype=float)
        if states.shape != (self._n_runs, 12):
            raise ConfigurationError(
                f"x must have shape ({self._n_runs}, 12), got shape {states.shape}"
            )
        ref = np.asarray(ref, dtype=float)
        u_ref = nominal_input(ref, self.params) if self.options.feedforward else self.hover
        self._linearise(ref, u_ref)
        self._bounds(ref, u_ref)
        errors = states - ref[STATE_OF_REFERENCE]
        commands = np.empty((self._n_runs, 4))
        began = time.perf_counter()
        free = self._unconstrained_optimal(errors)
        # The check is one product for the whole batch: each run is charged its share.
        times = np.full(self._n_runs, (time.perf_counter() - began) / self._n_runs)
        statuses = np.empty(self._n_runs, dtype=int)
        for run in range(self._n_runs):
            began = time.perf_counter()
            if free[run]:
                statuses[run], status, moves = self._rollout_plan(run, errors[run])
            else:
                statuses[run], status, moves = self._solve(run, errors[run])
            times[run] += time.perf_counter() - began
            commands[run] = self._command(t, run, errors[run], u_ref, moves, status)
        self._times.append(times)
        self._statuses.append(statuses)
        self._sample_times.append(time.perf_counter() - called)
        return commands

    def _unconstrained_optimal(self, errors: np.ndarray) -> np.ndarray:
        """Which runs' LQR rollouts meet every constraint, shape (n_runs,) bool."""
        if not self.options.unconstrained_first:
            return np.zeros(self._n_runs, dtype=bool)
        rows = 12 * (self.options.horizon + 1)
        values = errors @ self._rollout_rows.T
        inside = (values >= self._lower[rows:]) & (values <= self._upper[rows:])
        result: np.ndarray = np.all(inside, axis=1)  # a NaN state compares False: the QP path
        return result

    def _rollout_plan(self, run: int, error: np.ndarray) -> tuple[int, str, np.ndarray | None]:
        """The QP's solution where no constraint is active: the LQR rollout (warm start kept)."""
        solution = self._rollout @ error
        self._primal[run] = _shift(solution, self._blocks["primal"])
        self._dual[run] = 0.0
        moves = solution[12 * (self.options.horizon + 1) :].reshape(-1, 4)
        return UNCONSTRAINED, "unconstrained optimum", moves

    def _solve(self, run: int, error: np.ndarray) -> tuple[int, str, np.ndarray | None]:
        """Solve run ``run``'s QP from its shifted last solution.

        Returns OSQP's status value and text, and the plan's moves ``v_0 … v_{N−1}``, shape
        (N, 4), where it solved (None otherwise).
        """
        if not np.all(np.isfinite(error)):
            return NON_FINITE, "non-finite state", None
        self._lower[:12] = self._upper[:12] = -error
        self._solver.update(l=self._lower, u=self._upper)
        self._solver.warm_start(x=self._primal[run], y=self._dual[run])
        result = self._solver.solve(raise_error=False)
        status = int(result.info.status_val)
        if status != SOLVED:
            return status, str(result.info.status), None
        moves = result.x[12 * (self.options.horizon + 1) :].reshape(-1, 4).copy()
        self._primal[run] = _shift(result.x, self._blocks["primal"])
        self._dual[run] = _shift(result.y, self._blocks["dual"])
        return status, str(result.info.status), moves

    def _command(
        self,
        t: float,
        run: int,
        error: np.ndarray,
        u_ref: np.ndarray,
        moves: np.ndarray | None,
        status: str,
    ) -> np.ndarray:
        """The move to apply: the new plan's first, or a fallback recorded as an event."""
        plans = self._plans[run]
        if moves is not None:
            plans[:] = u_ref + moves
            self._plan_age[run] = 0
            return np.array(plans[0])
        self._plan_age[run] += 1
        if self._plan_age[run] < self.options.horizon:
            self.events.append(MPCEvent(t, run, status, "last_plan"))
            return np.array(plans[self._plan_age[run]])
        self.events.append(MPCEvent(t, run, status, "lqr"))
        return self._inside_rotor_limits(u_ref - self.k_d @ np.nan_to_num(error))

    def _inside_rotor_limits(self, command: np.ndarray) -> np.ndarray:
        """``command`` with its squared rotor speeds clipped to the (backed-off) limits."""
        low, high = self._rotor_bounds
        squares = np.clip(self._rotor_rows @ command, low, high)
        return np.linalg.solve(self._rotor_rows, squares)
