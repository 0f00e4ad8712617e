"""Static stability margin: signed distance of the centre of mass's ground projection to
the support polygon (the convex hull of the stance feet). Numba kernels: the WBC
evaluates the margin every cycle, 25 us as Python floats and 4 us this way."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numba
import numpy as np


@numba.njit(cache=True)
def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


@numba.njit(cache=True)
def _hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull (Andrew's monotone chain) of the rows of `points` (n x 2),
    each vertex once, starting at the lowest x (then y); fewer than three distinct points
    come back sorted."""
    n = points.shape[0]
    ordered = points[np.argsort(points[:, 1], kind="mergesort")]
    ordered = ordered[np.argsort(ordered[:, 0], kind="mergesort")]  # stable: by x, then y
    unique = np.empty((n, 2))
    m = 0
    for i in range(n):
        if m == 0 or ordered[i, 0] != unique[m - 1, 0] or ordered[i, 1] != unique[m - 1, 1]:
            unique[m] = ordered[i]
            m += 1
    if m < 3:
        return unique[:m].copy()
    hull = np.empty((2 * m, 2))
    k = 0
    for i in range(m):  # lower chain
        while k >= 2 and _cross(hull[k - 2], hull[k - 1], unique[i]) <= 0.0:
            k -= 1
        hull[k] = unique[i]
        k += 1
    lower = k + 1
    for i in range(m - 2, -1, -1):  # upper chain, back to the first point
        while k >= lower and _cross(hull[k - 2], hull[k - 1], unique[i]) <= 0.0:
            k -= 1
        hull[k] = unique[i]
        k += 1
    return hull[: k - 1].copy()


@numba.njit(cache=True)
def _support_margin(x: float, y: float, points: np.ndarray) -> float:
    hull = _hull(points)
    n = hull.shape[0]
    if n < 3:
        return -math.inf
    inside, outside = math.inf, math.inf
    for i in range(n):
        ax, ay = hull[i, 0], hull[i, 1]
        ex, ey = hull[(i + 1) % n, 0] - ax, hull[(i + 1) % n, 1] - ay
        length = math.hypot(ex, ey)
        inside = min(inside, (ex * (y - ay) - ey * (x - ax)) / length)  # left of a CCW edge is inside
        t = min(1.0, max(0.0, ((x - ax) * ex + (y - ay) * ey) / (length * length)))
        outside = min(outside, math.hypot(x - ax - t * ex, y - ay - t * ey))
    return inside if inside >= 0.0 else -outside


def _plane(points: Iterable[Sequence[float]]) -> np.ndarray:
    """The points' x, y as an n x 2 float array (the kernels' one signature); an n x k
    array (k >= 2) is sliced, not iterated (5 us less for six feet)."""
    if isinstance(points, np.ndarray) and points.ndim == 2 and points.shape[1] >= 2:
        return np.ascontiguousarray(points[:, :2], dtype=float)
    return np.array([(p[0], p[1]) for p in points], dtype=float).reshape(-1, 2)


def convex_hull(points: Iterable[Sequence[float]]) -> list[tuple[float, float]]:
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain), without repeats."""
    return [(x, y) for x, y in _hull(_plane(points)).tolist()]


def support_margin(point: Sequence[float], feet: Iterable[Sequence[float]]) -> float:
    """Signed distance [m] from `point` (its x, y) to the convex hull of `feet` (their
    x, y): positive inside (distance to the nearest edge), negative outside (distance to
    the polygon). Fewer than three non-collinear feet give no polygon: -inf."""
    return _support_margin(float(point[0]), float(point[1]), _plane(feet))
