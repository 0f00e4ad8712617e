"""Static stability: the centre of mass's ground projection against the support polygon.

The support polygon is the convex hull of the stance feet's contact points projected on
the ground. The margin is the signed distance of the projected centre of mass to the
polygon's boundary: positive inside (the true distance to the nearest edge), negative
outside (minus the distance to the farthest-violated edge line), -inf with fewer than
three stance feet.
"""

from __future__ import annotations

import numpy as np


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull vertices (Andrew's monotone chain)."""
    points = sorted({(float(x), float(y)) for x, y in np.asarray(points_xy)[:, :2]})
    if len(points) < 3:
        return np.array(points)

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    for p in points:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[tuple] = []
    for p in reversed(points):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def support_margin(stance_feet_xy: np.ndarray, com_xy: np.ndarray) -> float:
    """Signed distance [m] of `com_xy` to the boundary of the stance feet's convex hull."""
    hull = convex_hull(np.asarray(stance_feet_xy, dtype=float))
    if len(hull) < 3:
        return -np.inf
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.linalg.norm(edges, axis=1)
    relative = np.asarray(com_xy, dtype=float)[:2] - hull
    distances = (edges[:, 0] * relative[:, 1] - edges[:, 1] * relative[:, 0]) / lengths
    return float(distances.min())
