"""Strict (lexicographic) priorities, solved level by level in shrinking null spaces.

Level 1 is the hard physical constraint set: its equalities E x = e are eliminated once
(x = x0 + Z z, Z an orthonormal null-space basis from a QR of E'), its inequalities stay
as rows C x in [lo, hi]. Each task level k is a weighted least-squares problem over the
level's rows, min |A_k x - b_k|^2 + eps |z|^2 (weights already in the rows), subject to the
inequalities. Its optimal task value A_k x* is unique, so the next levels search only
where it is held: x moves to x*, and Z shrinks to Z N with N the null space of A_k Z.
That is exact: a lower level can never worsen a higher one, and an infeasible level
keeps its residual (its slack) instead of failing. The QPs have only inequality rows,
mostly inactive, which is what keeps the active-set backend fast. A failed solve drops
that level and those below it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgeqrf, dorgqr, dposv

from curtainbot_wbc.exceptions import SolverError

ROW_TOLERANCE = 1e-20  # squared norm below which a reduced inequality row cannot move
FEASIBILITY = 1e-7  # slack on the inequality bounds: the backend solves to PRIMAL_TOLERANCE


@dataclass
class PhysicalConstraints:
    """Level 1: equalities E x = e and inequality rows lo <= C x <= hi (bounds included)."""

    equalities: np.ndarray
    equality_targets: np.ndarray
    inequalities: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


@dataclass
class TaskLevel:
    """One priority level: stacked, already weighted rows A x = b of its tasks."""

    priority: int
    tasks: tuple[str, ...]
    matrix: np.ndarray
    vector: np.ndarray


@dataclass
class LevelResult:
    priority: int
    tasks: tuple[str, ...]
    solved: bool
    solve_time: float  # [s]
    slack_norm: float = 0.0  # weighted residual norm of the level's rows at the final x


def complete_qr(matrix_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) of an n x m matrix (m <= n): Q the complete n x n orthogonal factor, R the
    m x m triangle. LAPACK's unpivoted QR: ~15x faster than an SVD at this size here."""
    qr, tau, _, _ = dgeqrf(matrix_t)
    n, m = qr.shape
    full = np.zeros((n, n), order="F")
    full[:, :m] = qr
    q, _, _ = dorgqr(full, tau, overwrite_a=1)
    return q, qr[:m]


def null_space(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of a subspace of the null space of `matrix` (k x d): the
    exact null space when the rows are independent. With dependent rows it is the
    complement of their QR span, a smaller subspace: lower levels then lose that freedom,
    but a higher level can still never be worsened."""
    k, d = matrix.shape
    if k == 0:
        return np.eye(d)
    if k >= d:
        return np.zeros((d, 0))
    return complete_qr(matrix.T)[0][:, k:]


class HierarchicalQp:
    """Cascade of inequality-constrained least-squares QPs on one backend."""

    def __init__(self, backend, regularization: float) -> None:
        self.backend = backend
        self.regularization = regularization
        self._regularizers: dict[int, np.ndarray] = {}

    def _regularizer(self, size: int) -> np.ndarray:
        matrix = self._regularizers.get(size)
        if matrix is None:
            matrix = self._regularizers[size] = self.regularization * np.eye(size)
        return matrix

    def solve(self, constraints: PhysicalConstraints, levels: list[TaskLevel]) -> tuple[np.ndarray, list[LevelResult]]:
        """x and one result per level. Raises SolverError when level 1 is singular or
        infeasible or when the first task level fails."""
        started = time.perf_counter()
        equalities, targets = constraints.equalities, constraints.equality_targets
        # Particular solution x0 = E' (E E')^-1 e (E has full row rank unless contacts are
        # degenerate: then the Cholesky factorization fails), null space from a QR of E'.
        _, y, info = dposv(equalities @ equalities.T, targets)
        if info != 0:
            raise SolverError("level 1 is singular: dependent contact or dynamics rows", 1, "singular")
        x = equalities.T @ y
        basis = complete_qr(equalities.T)[0][:, equalities.shape[0] :]
        rows = constraints.inequalities @ basis
        current = constraints.inequalities @ x
        lower = constraints.lower - FEASIBILITY  # tolerance: x sits on its active bounds
        upper = constraints.upper + FEASIBILITY
        results: list[LevelResult] = []
        elapsed = time.perf_counter() - started
        for index, level in enumerate(levels):
            level_started = time.perf_counter()
            if basis.shape[1] == 0:  # no freedom left: the level keeps its residual
                results.append(LevelResult(level.priority, level.tasks, True, 0.0))
                continue
            projected = level.matrix @ basis
            hessian = projected.T @ projected + self._regularizer(basis.shape[1])
            gradient = projected.T @ (level.matrix @ x - level.vector)
            # The unconstrained optimum (one Cholesky solve) is the QP's when it violates no
            # inequality row: the common case. Otherwise the backend solves the QP.
            _, step, info = dposv(hessian, -gradient)
            moved = current + rows @ step if info == 0 else None
            if moved is None or not ((moved >= lower).all() and (moved <= upper).all()):
                # Rows the remaining freedom cannot move are left out (they hold already).
                movable = np.einsum("ij,ij->i", rows, rows) > ROW_TOLERANCE
                try:
                    step = self.backend.solve(
                        hessian,
                        gradient,
                        rows[movable],
                        (lower - current)[movable],
                        (upper - current)[movable],
                        level.priority,
                    )
                except SolverError:
                    results.append(LevelResult(level.priority, level.tasks, False, time.perf_counter() - level_started))
                    if not results[:-1]:
                        raise
                    break
                moved = current + rows @ step
            x = x + basis @ step
            current = moved
            if index + 1 < len(levels):
                shrink = null_space(projected)
                basis = basis @ shrink
                rows = rows @ shrink
            results.append(
                LevelResult(level.priority, level.tasks, True, time.perf_counter() - level_started + elapsed)
            )
            elapsed = 0.0
        for result, level in zip(results, levels):
            result.slack_norm = float(np.linalg.norm(level.matrix @ x - level.vector))
        return x, results
