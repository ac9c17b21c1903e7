"""Arc costs of the path-planning problem (thesis 3.2.2, equation (3.5)).

The robot moves its x- and y-axis independently and simultaneously, so the travel time
between two nodes is the slower of the two rest-to-rest moves,

    c_ij = max(T_x(|x_i - x_j|), T_y(|y_i - y_j|))                       (3.5)

with ``T`` the time-optimal jerk-limited rest-to-rest duration (3.38) of
:func:`linesim.motion.p2p_duration`.  The alternative ``"euclid"`` cost is the Euclidean
distance [m], used by the thesis's Examples A and B (3.2.5).

A node may be *y-free* (``y_free[i]``): its lateral coordinate is a copy of its
predecessor's, as for the handover positions of 5.1, so only the x-move is paid to reach it.
Both costs are symmetric with a zero diagonal; the time cost satisfies the triangle
inequality because a move may always be split into two rest-to-rest moves.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from linesim.config import RobotLimits
from linesim.motion import p2p_duration, p2p_duration_scalar

__all__ = ["COSTS", "CostKind", "cost_matrix", "pair_costs", "path_cost"]

CostKind = Literal["time", "euclid"]
#: The known arc costs and their kernel codes.
COSTS: dict[str, int] = {"time": 0, "euclid": 1}


def _check_xy(xy: ArrayLike, name: str = "xy") -> NDArray[np.float64]:
    a = np.asarray(xy, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(
            f"{name} must be an (n, 2) array of node coordinates [m], got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a[~np.isfinite(a).all(axis=1)][:3]}")
    return a


def _check_cost(cost: str) -> int:
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {sorted(COSTS)}, got {cost!r}")
    return COSTS[cost]


def _combine(dx: NDArray, dy: NDArray, cost: str, limits: RobotLimits) -> NDArray:
    """(3.5) on arrays of axis distances: one ``p2p_duration`` call per axis."""
    if cost == "euclid":
        return np.hypot(dx, dy)
    tx = p2p_duration(dx, *limits.x.as_tuple())
    ty = p2p_duration(dy, *limits.y.as_tuple())
    return np.maximum(tx, ty)


def cost_matrix(
    xy: ArrayLike,
    cost: CostKind = "time",
    limits: RobotLimits | None = None,
    *,
    y_free: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The cost matrix ``C = [c_ij]`` of the nodes ``xy`` [m] (3.5): seconds or metres.

    Parameters
    ----------
    xy
        ``(n, 2)`` node coordinates [m].
    cost
        ``"time"``: travel time [s] (3.5) with the axis ``limits``; ``"euclid"``: distance [m].
    limits
        Trajectory limits of the axes; the thesis's robot (``RobotLimits()``) by default.
    y_free
        Optional ``(n,)`` booleans: nodes whose y is copied from their predecessor, so arcs
        touching them cost only their x-move (5.1 handover positions).
    """
    a = _check_xy(xy)
    _check_cost(cost)
    limits = RobotLimits() if limits is None else limits
    dx = np.abs(a[:, None, 0] - a[None, :, 0])
    dy = np.abs(a[:, None, 1] - a[None, :, 1])
    if y_free is not None:
        free = np.asarray(y_free, dtype=bool)
        if free.shape != (a.shape[0],):
            raise ValueError(f"y_free must have shape ({a.shape[0]},), got {free.shape}")
        dy[free, :] = 0.0
        dy[:, free] = 0.0
    return _combine(dx, dy, cost, limits)


def pair_costs(
    a: ArrayLike,
    b: ArrayLike,
    cost: CostKind = "time",
    limits: RobotLimits | None = None,
    *,
    y_free: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Element-wise arc costs ``c(a_k, b_k)`` between two ``(m, 2)`` arrays of nodes.

    ``y_free`` (``(m,)`` booleans) drops the y-move of pair ``k`` where set.
    """
    pa, pb = _check_xy(a, "a"), _check_xy(b, "b")
    if pa.shape != pb.shape:
        raise ValueError(f"a and b must have the same shape, got {pa.shape} and {pb.shape}")
    _check_cost(cost)
    limits = RobotLimits() if limits is None else limits
    dx = np.abs(pa[:, 0] - pb[:, 0])
    dy = np.abs(pa[:, 1] - pb[:, 1])
    if y_free is not None:
        dy = np.where(np.asarray(y_free, dtype=bool), 0.0, dy)
    return _combine(dx, dy, cost, limits)


def path_cost(costs: ArrayLike, order: ArrayLike) -> float:
    """Path cost J (3.7): the sum of the arc costs along ``order`` of the matrix ``costs``."""
    c = np.asarray(costs, dtype=np.float64)
    p = np.asarray(order, dtype=np.int64)
    if p.size < 2:
        return 0.0
    return float(c[p[:-1], p[1:]].sum())


@njit(cache=True)
def arc_cost(
    x1: float, y1: float, x2: float, y2: float, no_y: bool, kind: int, lim: NDArray
) -> float:
    """Compiled (3.5) for one arc; ``lim`` = (vx, ax, jx, vy, ay, jy), ``kind`` from COSTS."""
    dx = abs(x2 - x1)
    dy = 0.0 if no_y else abs(y2 - y1)
    if kind == 1:
        return np.sqrt(dx * dx + dy * dy)
    tx = p2p_duration_scalar(dx, lim[0], lim[1], lim[2])
    ty = p2p_duration_scalar(dy, lim[3], lim[4], lim[5])
    return max(tx, ty)


def limits_array(limits: RobotLimits | None) -> NDArray[np.float64]:
    """``(vx, ax, jx, vy, ay, jy)`` as the float array the kernels take."""
    limits = RobotLimits() if limits is None else limits
    return np.array(limits.x.as_tuple() + limits.y.as_tuple(), dtype=np.float64)
