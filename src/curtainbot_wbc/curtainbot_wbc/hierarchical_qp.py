"""Strict (lexicographic) priorities, solved level by level in shrinking null spaces.

Level 1 is the hard physical constraint set: its equalities E x = e are eliminated once
(x = x0 + Z z, Z an orthonormal null-space basis from a Householder QR of E'), its
inequalities stay as rows C x in [lo, hi]. Each task level k is a weighted least-squares
problem over the level's rows, min |A_k x - b_k|^2 + eps |z|^2 (weights already in the
rows), subject to the inequalities. Its optimal task value A_k x* is unique, so the next
levels search only where it is held: x moves to x*, and Z shrinks to Z N with N the null
space of A_k Z. That is exact: a lower level can never worsen a higher one, and an
infeasible level keeps its residual (its slack) instead of failing. The QPs have only
inequality rows, mostly inactive, which is what keeps the active-set backend fast. A
failed solve drops that level and those below it.

The numeric steps are numba kernels (compiled once, cached on disk): at these sizes
(48 variables, 78 rows) numpy's per-call overhead, not arithmetic, was most of the cycle.
The levels' rows are stacked in one matrix, and one kernel call runs the cascade until a
level's unconstrained optimum violates an inequality row (about 1 % of the cycles): only
then is the backend called from Python, C Z formed, and the cascade resumed below it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numba
import numpy as np

from curtainbot_wbc.exceptions import SolverError
from curtainbot_wbc.qp_backends import PRIMAL_TOLERANCE

ROW_TOLERANCE = 1e-20  # squared norm below which a reduced inequality row cannot move
FEASIBILITY = PRIMAL_TOLERANCE  # slack on the inequality bounds: a level starts where the last one left x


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
class StackedLevels:
    """The task levels' rows in one matrix and vector (level k: rows offsets[k] ..
    offsets[k + 1] - 1), for one kernel call over the cascade. `of` rebinds each level's
    matrix and vector to views of the stack, so rows filled in place fill the stack."""

    levels: list[TaskLevel]
    matrix: np.ndarray
    vector: np.ndarray
    offsets: np.ndarray

    @classmethod
    def of(cls, levels: list[TaskLevel]) -> StackedLevels:
        sizes = [level.vector.size for level in levels]
        offsets = np.concatenate(([0], np.cumsum(sizes))).astype(np.int64)
        matrix = np.concatenate([level.matrix for level in levels]) if levels else np.zeros((0, 0))
        vector = np.concatenate([level.vector for level in levels]) if levels else np.zeros(0)
        for level, a, b in zip(levels, offsets[:-1], offsets[1:]):
            level.matrix, level.vector = matrix[a:b], vector[a:b]
        return cls(levels, matrix, vector, offsets)

    def __iter__(self) -> Iterator[TaskLevel]:
        return iter(self.levels)

    def __len__(self) -> int:
        return len(self.levels)


@dataclass
class LevelResult:
    priority: int
    tasks: tuple[str, ...]
    solved: bool
    solve_time: float  # [s]
    slack_norm: float = 0.0  # weighted residual norm of the level's rows at the final x


@numba.njit(cache=True)
def _dot(a: np.ndarray, i: int, b: np.ndarray, j: int, start: int, stop: int) -> float:
    """Row i of a times row j of b over columns start..stop-1 (plain loop: the rows are
    short, a BLAS call would cost more than the arithmetic)."""
    total = 0.0
    for t in range(start, stop):
        total += a[i, t] * b[j, t]
    return total


@numba.njit(cache=True)
def _reflect(v: np.ndarray, j: int, tau: float, w: np.ndarray, i: int, start: int, stop: int) -> None:
    """Row i of w <- (I - tau u u') row i of w on columns start..stop-1, u = row j of v."""
    scale = tau * _dot(v, j, w, i, start, stop)
    for t in range(start, stop):
        w[i, t] -= scale * v[j, t]


@numba.njit(cache=True)
def cholesky_solve(matrix: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, bool]:
    """matrix^-1 rhs for a symmetric positive definite matrix (lower triangle read), and
    False instead when a pivot is not positive (LAPACK dposv's failure)."""
    n = rhs.size
    factor = np.zeros((n, n))
    for j in range(n):
        pivot = matrix[j, j] - _dot(factor, j, factor, j, 0, j)
        if not pivot > 0.0:
            return rhs.copy(), False
        factor[j, j] = math.sqrt(pivot)
        for i in range(j + 1, n):
            factor[i, j] = (matrix[i, j] - _dot(factor, i, factor, j, 0, j)) / factor[j, j]
    solution = rhs.copy()
    for i in range(n):  # L y = rhs
        total = solution[i]
        for k in range(i):
            total -= factor[i, k] * solution[k]
        solution[i] = total / factor[i, i]
    for i in range(n - 1, -1, -1):  # L' x = y
        total = solution[i]
        for k in range(i + 1, n):
            total -= factor[k, i] * solution[k]
        solution[i] = total / factor[i, i]
    return solution, True


@numba.njit(cache=True)
def null_space(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the complement of the rows' span of `matrix` (k x d):
    the trailing d - k columns of the complete Householder Q of matrix' (as LAPACK's
    dgeqrf / dorgqr build it). The exact null space when the rows are independent; with
    dependent rows a smaller subspace: lower levels then lose that freedom, but a higher
    level can still never be worsened."""
    k, d = matrix.shape
    if k == 0:
        return np.eye(d)
    if k >= d:
        return np.zeros((d, 0))
    reflectors = np.ascontiguousarray(matrix).copy()  # row j: column j of matrix' -> Householder vector j
    # Where each reflector ends: row j's last nonzero column, or an earlier one's if later
    # (it spreads that far). Rows ordered by extent (level 1: contact rows, whose force
    # columns are zero, before the dynamics rows) make the loops shorter; any order is exact.
    extent = np.zeros(k, dtype=np.int64)
    reach = 0
    for j in range(k):
        for t in range(d - 1, reach - 1, -1):
            if reflectors[j, t] != 0.0:
                reach = t + 1
                break
        extent[j] = max(reach, j + 1)
    tau = np.zeros(k)
    for j in range(k):
        stop = extent[j]
        norm = math.sqrt(_dot(reflectors, j, reflectors, j, j, stop))
        if norm == 0.0:
            continue  # H = I
        alpha = -norm if reflectors[j, j] >= 0.0 else norm
        reflectors[j, j] -= alpha
        tau[j] = 2.0 / _dot(reflectors, j, reflectors, j, j, stop)
        for i in range(j + 1, k):
            _reflect(reflectors, j, tau[j], reflectors, i, j, stop)
    # Q [0; I] = H_0 ... H_(k-1) [0; I], the last reflector first. The inner loops run
    # along the basis's rows (all columns at once, contiguous: they vectorize, where a dot
    # product per column would not); each column's sums keep the column-wise order.
    width = d - k
    basis = np.zeros((d, width))
    for r in range(width):
        basis[k + r, r] = 1.0
    scale = np.empty(width)
    for j in range(k - 1, -1, -1):
        if tau[j] == 0.0:
            continue
        scale[:] = 0.0
        for t in range(j, extent[j]):
            u = reflectors[j, t]
            for r in range(width):
                scale[r] += u * basis[t, r]
        for r in range(width):
            scale[r] = tau[j] * scale[r]
        for t in range(j, extent[j]):
            u = reflectors[j, t]
            for r in range(width):
                basis[t, r] -= scale[r] * u
    return basis


@numba.njit(cache=True)
def eliminate_equalities(equalities: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """x0 = E' (E E')^-1 e and Z, the null space of E; False when E E' is singular
    (dependent contact or dynamics rows)."""
    y, ok = cholesky_solve(equalities @ equalities.T, targets)
    return equalities.T @ y, null_space(equalities), ok


@numba.njit(cache=True)
def advance(
    x: np.ndarray, basis: np.ndarray, step: np.ndarray, projected: np.ndarray, shrink: bool
) -> tuple[np.ndarray, np.ndarray]:
    """x at a level's optimum (x + Z z) and, when levels follow (`shrink`), the freedom
    that holds it: Z N, N the null space of the level's reduced rows A Z."""
    return x + basis @ step, basis @ null_space(projected) if shrink else basis


@numba.njit(cache=True)
def unconstrained_step(
    matrix: np.ndarray,
    vector: np.ndarray,
    basis: np.ndarray,
    x: np.ndarray,
    regularization: float,
    inequalities: np.ndarray,
    current: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    shrink: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool, np.ndarray, np.ndarray]:
    """One level's reduced least squares (A Z, Hessian, gradient) and its unconstrained
    optimum z, with the inequality rows C x it would move to; True when those stay inside
    [lower, upper]: then z is the QP's optimum too, and the level is done here (x and Z
    advanced; unchanged otherwise), one kernel call for the common case."""
    projected = matrix @ basis
    hessian = projected.T @ projected
    for i in range(hessian.shape[0]):
        hessian[i, i] += regularization
    gradient = projected.T @ (matrix @ x - vector)
    step, ok = cholesky_solve(hessian, -gradient)
    moved = current + inequalities @ (basis @ step) if ok else current.copy()
    if ok:
        for i in range(moved.size):
            if not (lower[i] <= moved[i] <= upper[i]):
                ok = False
                break
    if not ok:
        return projected, hessian, gradient, step, moved, False, x, basis
    x_next, basis_next = advance(x, basis, step, projected, shrink)
    return projected, hessian, gradient, step, moved, True, x_next, basis_next


@numba.njit(cache=True)
def residual_norm(matrix: np.ndarray, vector: np.ndarray, x: np.ndarray) -> float:
    """|A x - b|, a level's slack."""
    total = 0.0
    for r in range(vector.size):
        residual = -vector[r]
        for c in range(x.size):
            residual += matrix[r, c] * x[c]
        total += residual * residual
    return math.sqrt(total)


@numba.njit(cache=True)
def residual_norms(matrices: np.ndarray, vectors: np.ndarray, offsets: np.ndarray, x: np.ndarray) -> np.ndarray:
    """|A_k x - b_k| of every level k of the stacked rows (level k: rows offsets[k] ..
    offsets[k + 1] - 1), the levels' slacks in one call."""
    norms = np.zeros(offsets.size - 1)
    for k in range(norms.size):
        a, b = offsets[k], offsets[k + 1]
        norms[k] = residual_norm(matrices[a:b], vectors[a:b], x)
    return norms


@numba.njit(cache=True)
def solve_levels(
    matrices: np.ndarray,
    vectors: np.ndarray,
    offsets: np.ndarray,
    first: int,
    x: np.ndarray,
    basis: np.ndarray,
    regularization: float,
    inequalities: np.ndarray,
    current: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`unconstrained_step` on the stacked levels from `first` on while their unconstrained
    optima stay feasible, in one call (a kernel call per level cost its dispatch and
    boxing, ~10 us each). Returns the level it stopped at (the level count when all are
    done), x, Z and C x there, and that level's reduced rows, Hessian and gradient for
    the backend. A level without freedom left keeps its residual."""
    count = offsets.size - 1
    projected, hessian, gradient = np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0)
    for k in range(first, count):
        if basis.shape[1] == 0:
            continue
        a, b = offsets[k], offsets[k + 1]
        projected, hessian, gradient, _, moved, feasible, x_next, basis_next = unconstrained_step(
            np.ascontiguousarray(matrices[a:b]), np.ascontiguousarray(vectors[a:b]), basis, x, regularization,
            inequalities, current, lower, upper, k + 1 < count,
        )  # fmt: skip
        if not feasible:
            return k, x, basis, current, projected, hessian, gradient
        x, basis, current = x_next, basis_next, moved
    return count, x, basis, current, projected, hessian, gradient


class HierarchicalQp:
    """Cascade of inequality-constrained least-squares QPs on one backend."""

    def __init__(self, backend, regularization: float) -> None:
        self.backend = backend
        self.regularization = regularization
        # The QP path's kernel, loaded now: its first call would load it from numba's cache
        # (~15 ms) in the first cycle that needs the backend.
        advance(np.zeros(2), np.eye(2), np.zeros(2), np.zeros((1, 2)), True)

    def solve(
        self, constraints: PhysicalConstraints, levels: list[TaskLevel] | StackedLevels
    ) -> tuple[np.ndarray, list[LevelResult]]:
        """x and one result per level (pass the levels stacked to save copying them).
        Raises SolverError when level 1 is singular or infeasible or when the first task
        level fails. Levels solved in one kernel call share its time equally (the first
        also carries level 1's elimination)."""
        started = time.perf_counter()
        if not isinstance(levels, StackedLevels):  # copies: the caller's levels stay as they are
            levels = StackedLevels.of([TaskLevel(lv.priority, lv.tasks, lv.matrix, lv.vector) for lv in levels])
        stack = levels
        levels, matrices, vectors, offsets = stack.levels, stack.matrix, stack.vector, stack.offsets
        x, basis, ok = eliminate_equalities(constraints.equalities, constraints.equality_targets)
        if not ok:
            raise SolverError("level 1 is singular: dependent contact or dynamics rows", 1, "singular")
        inequalities = constraints.inequalities
        current = inequalities.dot(x)  # the same gemv as @, without matmul's ufunc overhead
        lower = constraints.lower - FEASIBILITY  # tolerance: x sits on its active bounds
        upper = constraints.upper + FEASIBILITY
        if not levels:
            return x, []
        results: list[LevelResult] = []
        elapsed = time.perf_counter() - started
        index = 0
        while index < len(levels):
            batch_started = time.perf_counter()
            stop, x, basis, current, projected, hessian, gradient = solve_levels(
                matrices, vectors, offsets, index, x, basis, self.regularization, inequalities, current, lower, upper
            )
            if stop > index:
                share = (time.perf_counter() - batch_started) / (stop - index)
                for level in levels[index:stop]:
                    results.append(LevelResult(level.priority, level.tasks, True, share + elapsed))
                    elapsed = 0.0
            if stop == len(levels):
                break
            level = levels[stop]  # an inequality is active: the backend solves the QP
            level_started = time.perf_counter()
            rows = inequalities @ basis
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
            current = current + rows @ step
            x, basis = advance(x, basis, step, projected, stop + 1 < len(levels))
            results.append(
                LevelResult(level.priority, level.tasks, True, time.perf_counter() - level_started + elapsed)
            )
            elapsed = 0.0
            index = stop + 1
        for result, norm in zip(results, residual_norms(matrices, vectors, offsets, x)):
            result.slack_norm = float(norm)
        return x, results
