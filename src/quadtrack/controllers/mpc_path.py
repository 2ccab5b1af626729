"""Linear MPC linearised at each sample about the reference (a time-varying linearisation).

:class:`PathMPC` is :class:`~quadtrack.controllers.mpc.LinearMPC` with the model moved at every
sample to the reference's state ``X_ref(t)`` and nominal input ``U_ref(t)`` (the flat
reference's attitude and input, :func:`~quadtrack.controllers.mpc.nominal_input`):
``A, B = dynamics.linearize(X_ref, U_ref)``, discretised exactly, with the discrete Riccati
solution of that model as terminal cost and its LQR as the rollout and fallback. On a
consistent reference ``f(X_ref, U_ref) = Ẋ_ref``, so the error dynamics have no affine term.
Within one sample's horizon the model is held (the engine hands the law the reference at ``t``
only). The QP's sparsity pattern is that of full 12 × 12 and 12 × 4 blocks, so that every
linearisation fits it: OSQP refactors once per sample (new values, same pattern) and the runs of
a batch share that factorisation. Derivation: ``docs/derivations/mpc.md``.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from quadtrack import dynamics
from quadtrack.controllers.mpc import (
    STATE_OF_REFERENCE,
    LinearMPC,
    discrete_lqr,
    discretize,
)
from quadtrack.controllers.mpc_options import MPCOptions

# Codes written where A_d, B_d and P enter the QP's matrices, far above every constant entry
# (-1, the tilt rows' 1, the scaled mixer rows' O(1), Q and R): building the matrices once with
# them tells which stored entry each element fills, and a sample's new values are then a
# gather, not a rebuild (which took 34 of the 56 ms a sample cost).
A_CODE, B_CODE, P_CODE = 1e7, 2e7, 3e7


def _entry_map(values: np.ndarray, code: float, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Stored positions holding ``code + i`` and their element indices ``i``."""
    where = np.flatnonzero((values >= code) & (values < code + size))
    return where, (values[where] - code).astype(int)


class PathMPC(LinearMPC):
    """Linear MPC about the reference at each sample (module docstring)."""

    def __init__(self, options: MPCOptions | None = None, name: str = "mpc-path") -> None:
        super().__init__(options, name)

    def _setup_qp(self, q: np.ndarray, r: np.ndarray) -> None:
        """Set OSQP up on the full-block pattern, and map where each model element goes."""
        self._weights = (q, r)
        hover = self.a_d, self.b_d, self.p_terminal
        self.a_d = A_CODE + np.arange(144.0).reshape(12, 12)
        self.b_d = B_CODE + np.arange(48.0).reshape(12, 4)
        self.p_terminal = P_CODE + np.arange(144.0).reshape(12, 12)
        hessian, constraints = self._matrices(q, r)
        hessian = sparse.triu(hessian, format="csc")
        self._hessian_values, self._constraint_values = hessian.data.copy(), constraints.data.copy()
        self._coded_constraints = constraints
        self._maps = (
            _entry_map(self._constraint_values, A_CODE, 144),
            _entry_map(self._constraint_values, B_CODE, 48),
            _entry_map(self._hessian_values, P_CODE, 144),
        )
        # A positive definite P and a model with every entry stored for OSQP's setup; the
        # values of the first sample's model replace them before the first solve.
        self.a_d, self.b_d = np.ones((12, 12)), np.ones((12, 4))
        self.p_terminal = np.ones((12, 12)) + np.eye(12)
        super()._setup_qp(q, r)
        self.a_d, self.b_d, self.p_terminal = hover
        self._update_solver()

    def _linearise(self, ref: np.ndarray, u_ref: np.ndarray) -> None:
        """Move the model to ``(X_ref, U_ref)``; keep the last one where the Riccati equation
        has no stabilising solution there."""
        a, b = dynamics.linearize(ref[STATE_OF_REFERENCE], u_ref, self.params)
        a_d, b_d = discretize(a, b, 1.0 / self.options.sample_rate)
        try:
            k_d, p_terminal = discrete_lqr(a_d, b_d, *self._weights)
        except (np.linalg.LinAlgError, ValueError):
            return
        self.a_d, self.b_d, self.k_d, self.p_terminal = a_d, b_d, k_d, p_terminal
        self._update_solver()

    def _update_solver(self) -> None:
        """New values in the fixed pattern, and the rollout of the new LQR."""
        (a_at, a_of), (b_at, b_of), (p_at, p_of) = self._maps
        self._constraint_values[a_at] = self.a_d.ravel()[a_of]
        self._constraint_values[b_at] = self.b_d.ravel()[b_of]
        self._hessian_values[p_at] = self.p_terminal.ravel()[p_of]
        self._solver.update(Px=self._hessian_values, Ax=self._constraint_values)
        # The rotor and tilt rows do not depend on the model: the coded matrix's are exact.
        self._set_rollout(self._coded_constraints)
