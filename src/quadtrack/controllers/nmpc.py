"""Nonlinear MPC: quadtrack's model in CasADi, multiple shooting with RK4, solved by IPOPT.

The same problem as :mod:`quadtrack.controllers.mpc` with the linear prediction replaced by
the nonlinear model: the states ``X_0 … X_N`` and the inputs ``U_0 … U_{N−1}`` (as their
squared rotor speeds) are the variables,

    minimise   Σ_{k<N} ((X_k − X̄_k)ᵀ Q (X_k − X̄_k) + (U_k − U_ref)ᵀ R (U_k − U_ref))
               + (X_N − X̄_N)ᵀ P (X_N − X̄_N)
    subject to X_0 = measured,   X_{k+1} = RK4(X_k, U_k)   (``rk4_steps`` steps over h),
               ω_min² ≤ M⁻¹ U_k ≤ ω_max²,   |φ_k|, |θ_k| ≤ tilt   (k = 1 … N),

with ``P`` the hover discrete Riccati solution and ``X̄_0 = X_ref``, ``X̄_{k+1} = RK4(X̄_k, U_ref)``
the model's own continuation of the reference at ``t``. The model (:func:`model`) is the
coupled Euler model of :mod:`quadtrack.kernels.model` written in CasADi's symbols, inside the
rotor limits (where the plant's clipping does not act). Each run's solve is a full IPOPT solve
warm-started from its last solution shifted by one sample, primal and dual; a solve that does
not succeed records :data:`NLP_FAILED` and falls back as the linear MPC's does.
Derivation: ``docs/derivations/mpc.md`` (section "Nonlinear MPC").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadtrack._extras import require
from quadtrack.controllers.mpc import (
    NON_FINITE,
    ROTOR_SIGNS,
    SOLVED,
    STATE_OF_REFERENCE,
    LinearMPC,
    _shift,
    mixer_matrix,
)
from quadtrack.controllers.mpc_options import NMPCOptions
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
    C_G,
    C_INV_M,
    coefficients,
)
from quadtrack.params import QuadrotorParams

NLP_FAILED = -2  # IPOPT did not report success (its return status is in the event)


def model(x: Any, u: Any, params: QuadrotorParams, ca: Any) -> Any:
    """``dX/dt`` of the coupled model in CasADi symbols (or numbers), inside the rotor limits.

    Parameters
    ----------
    x : casadi SX or MX, shape (12,)
        State in eq. (5) order [rad, rad/s, m, m/s].
    u : casadi SX or MX, shape (4,)
        ``(U1, U2, U3, U4)`` [N, N, N, N m], with every squared rotor speed ``>= 0``.
    params : QuadrotorParams
    ca : module
        ``casadi``.
    """
    c = coefficients(params)
    to_squares = np.linalg.inv(mixer_matrix(params))
    squares = [sum(to_squares[i, j] * u[j] for j in range(4)) for i in range(4)]
    omega_r = sum(ROTOR_SIGNS[i] * ca.sqrt(squares[i]) for i in range(4))
    dphi, dtheta, dpsi = x[1], x[3], x[5]
    thrust = u[0] * c[C_INV_M]
    sf, cf, st, ct, sp, cp = (ca.sin(x[0]), ca.cos(x[0]), ca.sin(x[2]), ca.cos(x[2]),
                              ca.sin(x[4]), ca.cos(x[4]))  # fmt: skip
    return ca.vertcat(
        dphi,
        c[C_A1] * dtheta * dpsi - c[C_A2] * dtheta * omega_r + c[C_BX] * u[1] - c[C_F1] * dphi,
        dtheta,
        c[C_A3] * dphi * dpsi + c[C_A4] * dphi * omega_r + c[C_BY] * u[2] - c[C_F2] * dtheta,
        dpsi,
        c[C_A5] * dphi * dtheta + c[C_BZ] * u[3] - c[C_F3] * dpsi,
        x[7],
        cf * ct * thrust - c[C_G] - c[C_F4] * x[7],
        x[9],
        (cf * st * cp + sf * sp) * thrust - c[C_F5] * x[9],
        x[11],
        (cf * st * sp - sf * cp) * thrust - c[C_F6] * x[11],
    )


class NonlinearMPC(LinearMPC):
    """Multiple-shooting NMPC on quadtrack's model (module docstring); the interface,
    records and fallbacks are :class:`~quadtrack.controllers.mpc.LinearMPC`'s."""

    def __init__(self, options: NMPCOptions | None = None, name: str = "nmpc") -> None:
        super().__init__(options or NMPCOptions(), name)

    def _setup_qp(self, q: np.ndarray, r: np.ndarray) -> None:
        """Build the NLP once per vehicle: only the parameters (measured state, reference,
        nominal input) change between runs and samples."""
        ca = require("casadi", "nmpc")
        opts = self.options
        assert isinstance(opts, NMPCOptions)
        horizon, nx, nu = opts.horizon, 12, 4
        x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        rate = ca.Function("f", [x, u], [model(x, u, self.params, ca)])
        dt = 1.0 / (opts.sample_rate * opts.rk4_steps)
        state = x
        for _ in range(opts.rk4_steps):
            k1 = rate(state, u)
            k2 = rate(state + dt / 2 * k1, u)
            k3 = rate(state + dt / 2 * k2, u)
            k4 = rate(state + dt * k3, u)
            state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.step = ca.Function("step", [x, u], [state])
        w = ca.SX.sym("w", nx * (horizon + 1) + nu * horizon)
        xs = [w[nx * k : nx * (k + 1)] for k in range(horizon + 1)]
        # The inputs' variables are their squared rotor speeds over the hover square: the rotor
        # limits are then simple bounds, which IPOPT keeps strictly satisfied at every iterate
        # (as general constraints they were not, and the model's sqrt met negative squares).
        to_inputs = np.linalg.inv(self._rotor_rows)
        squares = [w[nx * (horizon + 1) + nu * k :][:nu] for k in range(horizon)]
        us = [ca.mtimes(ca.DM(to_inputs), sk) for sk in squares]
        # Parameters: the measured state, the reference's state X_ref and nominal input U_ref.
        # The states to track are the model's own from X_ref under U_ref (as the linear MPC's
        # error coordinates assume): the one continuation of the reference at t that the model
        # can follow, so that on the reference the optimum is U_ref.
        p = ca.SX.sym("p", 2 * nx + nu)
        u_ref = p[2 * nx :]
        x_ref = [p[nx : 2 * nx]]
        for _ in range(horizon):
            x_ref.append(self.step(x_ref[-1], u_ref))
        cost = ca.bilin(self.p_terminal, xs[-1] - x_ref[-1], xs[-1] - x_ref[-1])
        constraints = [xs[0] - p[:nx]]
        for k in range(horizon):
            cost += ca.bilin(q, xs[k] - x_ref[k], xs[k] - x_ref[k])
            cost += ca.bilin(r, us[k] - u_ref, us[k] - u_ref)
            constraints.append(xs[k + 1] - self.step(xs[k], us[k]))
        self._solver = ca.nlpsol(
            "nmpc", "ipopt", {"x": w, "p": p, "f": cost, "g": ca.vertcat(*constraints)},
            {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
             "ipopt.tol": opts.ipopt_tol, "ipopt.max_iter": opts.ipopt_max_iter,
             "ipopt.warm_start_init_point": "yes"},
        )  # fmt: skip
        self._n_vars, n_dynamics = w.shape[0], nx * (horizon + 1)
        self._n_rows = n_dynamics
        self._lbg = self._ubg = np.zeros(n_dynamics)
        tilt = np.radians(opts.max_tilt_deg)
        self._lbx, self._ubx = np.full(self._n_vars, -np.inf), np.full(self._n_vars, np.inf)
        for k in range(1, horizon + 1):
            self._lbx[nx * k + np.array([0, 2])] = -tilt
            self._ubx[nx * k + np.array([0, 2])] = tilt
        self._lbx[n_dynamics:], self._ubx[n_dynamics:] = self._rotor_bounds
        self._blocks = {
            "primal": ((0, horizon + 1, nx), (n_dynamics, horizon, nu)),
            "dual": ((0, horizon + 1, nx),),
        }
        self._bound_duals = np.zeros((self._n_runs, self._n_vars))
        self._started = np.zeros(self._n_runs, dtype=bool)
        self._parameters = np.zeros(2 * nx + nu)

    def _unconstrained_optimal(self, errors: np.ndarray) -> np.ndarray:
        """Never: the LQR rollout is the linear problem's solution, not this one's."""
        return np.zeros(self._n_runs, dtype=bool)

    def _bounds(self, ref: np.ndarray, u_ref: np.ndarray) -> None:
        """This sample's reference state and nominal input, as the NLP's parameters."""
        self._parameters[12:24] = ref[STATE_OF_REFERENCE]
        self._parameters[24:] = u_ref

    def _solve(self, run: int, error: np.ndarray) -> tuple[int, str, np.ndarray | None]:
        """Solve run ``run``'s NLP from its shifted last solution (states and inputs held at
        the measurement and the nominal input before its first)."""
        if not np.all(np.isfinite(error)):
            return NON_FINITE, "non-finite state", None
        horizon, start = self.options.horizon, 12 * (self.options.horizon + 1)
        u_ref = self._parameters[24:]
        self._parameters[:12] = error + self._parameters[12:24]
        if not self._started[run]:
            self._primal[run, :start] = np.tile(self._parameters[:12], horizon + 1)
            self._primal[run, start:] = np.tile(self._rotor_rows @ u_ref, horizon)
        solution = self._solver(
            x0=self._primal[run], lam_x0=self._bound_duals[run], lam_g0=self._dual[run],
            p=self._parameters, lbx=self._lbx, ubx=self._ubx, lbg=self._lbg, ubg=self._ubg,
        )  # fmt: skip
        stats = self._solver.stats()
        if not stats["success"]:
            return NLP_FAILED, str(stats["return_status"]), None
        w = np.asarray(solution["x"]).ravel()
        self._started[run] = True
        self._primal[run] = _shift(w, self._blocks["primal"])
        self._dual[run] = _shift(np.asarray(solution["lam_g"]).ravel(), self._blocks["dual"])
        self._bound_duals[run] = _shift(np.asarray(solution["lam_x"]).ravel(),
                                        self._blocks["primal"])  # fmt: skip
        inputs = np.linalg.solve(self._rotor_rows, w[start:].reshape(horizon, 4).T).T
        moves = inputs - u_ref
        return SOLVED, str(stats["return_status"]), moves
