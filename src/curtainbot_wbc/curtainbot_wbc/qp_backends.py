"""QP backends behind one call: minimize 1/2 z'Hz + g'z subject to lo <= C z <= hi.

`DaqpBackend` calls daqp directly (dual active set, C): the fastest here by measurement
(bench/wbc_bench.py); `QpsolversBackend` goes through qpsolvers for any other installed
solver. Both raise SolverError and never return a non-finite solution.
"""

from __future__ import annotations

import numpy as np

from curtainbot_wbc.exceptions import SolverError

INFINITY = 1e30  # "no bound" (daqp's convention)
# Largest constraint violation a backend may return, in the rows' units (N m, rad/s^2, f / f0
# with f0 ~ 2 kN): 1e-5 is physically nothing, and daqp needs it. At 1e-9 it reported a
# third of the saturated cycles' levels 3 and 4 infeasible although z = 0 was feasible
# (bench trajectories replayed: 135 -> 4 failed levels of 767 on six feet, 198 -> 30 of
# 1016 in the tripod).
PRIMAL_TOLERANCE = 1e-5


class DaqpBackend:
    name = "daqp"

    def __init__(self) -> None:
        import daqp

        self._solve = daqp.solve
        self._sense: dict[int, np.ndarray] = {}

    def solve(
        self,
        hessian: np.ndarray,
        gradient: np.ndarray,
        rows: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        level: int,
    ) -> np.ndarray:
        sense = self._sense.get(lower.size)
        if sense is None:
            sense = self._sense.setdefault(lower.size, np.zeros(lower.size, dtype=np.int32))
        sense[:] = 0  # daqp writes the final active set into it
        x, _, exitflag, _ = self._solve(hessian, gradient, rows, upper, lower, sense, primal_tol=PRIMAL_TOLERANCE)
        if exitflag < 1 or not np.isfinite(x).all():
            raise SolverError(f"daqp failed on level {level} (exitflag {exitflag})", level, f"exitflag {exitflag}")
        return x


class QpsolversBackend:
    def __init__(self, solver: str) -> None:
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"qpsolvers backend {solver!r} is not installed; available: {', '.join(qpsolvers.available_solvers)}",
                0,
                "unavailable",
            )
        self.name = f"qpsolvers:{solver}"
        self._solver = solver
        self._solve_qp = qpsolvers.solve_qp

    def solve(
        self,
        hessian: np.ndarray,
        gradient: np.ndarray,
        rows: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        level: int,
    ) -> np.ndarray:
        has_upper, has_lower = upper < INFINITY, lower > -INFINITY
        inequality = np.vstack((rows[has_upper], -rows[has_lower]))
        bound = np.concatenate((upper[has_upper], -lower[has_lower]))
        try:
            x = self._solve_qp(hessian, gradient, inequality, bound, solver=self._solver)
        except Exception as error:
            raise SolverError(f"{self.name} raised on level {level}: {error}", level, "exception") from error
        if x is None or not np.isfinite(x).all():
            raise SolverError(f"{self.name} found no solution on level {level}", level, "no solution")
        return np.asarray(x)


def make_backend(name: str) -> DaqpBackend | QpsolversBackend:
    """'daqp' or 'qpsolvers:<solver>'."""
    if name == "daqp":
        return DaqpBackend()
    if name.startswith("qpsolvers:"):
        return QpsolversBackend(name.split(":", 1)[1])
    raise SolverError(f"unknown QP backend {name!r}: use 'daqp' or 'qpsolvers:<solver>'", 0, "unknown")
