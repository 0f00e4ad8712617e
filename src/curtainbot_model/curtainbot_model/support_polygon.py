"""Static stability margin: signed distance of the centre of mass's ground projection to
the support polygon (the convex hull of the stance feet). Plain Python floats: with at
most six feet this is faster than any numpy formulation."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence


def convex_hull(points: Iterable[Sequence[float]]) -> list[tuple[float, float]]:
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain), without repeats."""
    ordered = sorted({(float(p[0]), float(p[1])) for p in points})
    if len(ordered) < 3:
        return ordered

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in ordered:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(ordered):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def support_margin(point: Sequence[float], feet: Iterable[Sequence[float]]) -> float:
    """Signed distance [m] from `point` (its x, y) to the convex hull of `feet` (their
    x, y): positive inside (distance to the nearest edge), negative outside (distance to
    the polygon). Fewer than three non-collinear feet give no polygon: -inf."""
    hull = convex_hull(feet)
    if len(hull) < 3:
        return -math.inf
    px, py = float(point[0]), float(point[1])
    inside, outside = math.inf, math.inf
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1]):
        ex, ey = bx - ax, by - ay
        length = math.hypot(ex, ey)
        inside = min(inside, (ex * (py - ay) - ey * (px - ax)) / length)  # left of a CCW edge is inside
        t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / (length * length)))
        outside = min(outside, math.hypot(px - ax - t * ex, py - ay - t * ey))
    return inside if inside >= 0.0 else -outside
