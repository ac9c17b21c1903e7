"""Rest-to-rest time-optimal jerk-limited motion: the point-to-point generator.

Thesis 3.3.2.1, Algorithm 5, equations (3.36) - (3.44).  By symmetry (3.36) the seven
phases reduce to three durations: ``T_j / 2`` for each of the four jerk phases (P1, P3,
P5, P7), ``T_a`` for each of the two constant-acceleration phases (P2, P6) and ``T_v``
for the cruise phase (P4); the total is ``2 T_j + 2 T_a + T_v`` (3.38).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray


def _check_limits(v_max: float, a_max: float, j_max: float) -> None:
    for name, value in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max)):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def p2p_phases(
    distance: ArrayLike, v_max: float, a_max: float, j_max: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Phase durations ``(T_j, T_a, T_v)`` of the rest-to-rest move over ``|distance|``.

    ``T_j`` is the thesis's (3.39) quantity, i.e. *twice* the length of one jerk phase.
    Vectorised over ``distance`` (any shape); the limits are scalars.
    """
    _check_limits(v_max, a_max, j_max)
    d = np.abs(np.asarray(distance, dtype=np.float64))

    # Case 1 (Algorithm 5, lines 4-8): v_max is reached before a_max; the peak
    # acceleration is sqrt(j_max v_max) (3.42).  Independent of the distance.
    if v_max * j_max < a_max * a_max:
        a_peak = np.sqrt(j_max * v_max)
    else:
        a_peak = a_max
    tj_full = 2.0 * a_peak / j_max  # (3.39)
    ta_full = max(v_max / a_peak - tj_full / 2.0, 0.0)  # (3.40), >= 0 up to round-off
    # Distance of accelerating to v_max and braking again (T_v = 0 in (3.41)).
    d_full = a_peak * (tj_full**2 + 3.0 * tj_full * ta_full + 2.0 * ta_full**2) / 2.0

    # Case 2 (lines 12-16): v_max not reached, a_peak still reached; the peak velocity
    # is (3.43).  Valid while T_a >= 0, i.e. for d >= a_peak^3 / j^2 * 2 = d_acc.
    d_acc = 2.0 * a_peak**3 / j_max**2
    # Case 3 (lines 17-22): neither reached; (3.44).

    tj = np.empty_like(d)
    ta = np.zeros_like(d)
    tv = np.zeros_like(d)

    cruise = d >= d_full
    tj[cruise] = tj_full
    ta[cruise] = ta_full
    tv[cruise] = np.maximum(d[cruise] / v_max - (tj_full + ta_full), 0.0)  # (3.41) simplified

    mid = (~cruise) & (d >= d_acc)
    if np.any(mid):
        dm = d[mid]
        v_peak = (-(a_peak**2) + np.sqrt(a_peak**4 + 4.0 * j_max**2 * a_peak * dm)) / (
            2.0 * j_max
        )  # (3.43)
        tj[mid] = tj_full
        ta[mid] = np.maximum(v_peak / a_peak - tj_full / 2.0, 0.0)

    short = ~(cruise | mid)
    if np.any(short):
        a00 = np.cbrt(d[short] / 2.0) * j_max ** (2.0 / 3.0)  # (3.44a)
        tj[short] = 2.0 * a00 / j_max
    return tj, ta, tv


@njit(cache=True, fastmath=False)
def p2p_duration_scalar(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Compiled scalar core of :func:`p2p_duration` (callable from other numba code).

    The three cases of Algorithm 5 in closed form; the limits are assumed valid.
    """
    d = abs(distance)
    a_peak = a_max
    if v_max * j_max < a_max * a_max:  # Case 1: v_max before a_max (3.42)
        a_peak = np.sqrt(j_max * v_max)
    tj_full = 2.0 * a_peak / j_max  # (3.39)
    ta_full = max(v_max / a_peak - tj_full / 2.0, 0.0)  # (3.40)
    d_full = a_peak * (tj_full * tj_full + 3.0 * tj_full * ta_full + 2.0 * ta_full * ta_full) / 2.0
    if d >= d_full:  # cruise at v_max: T = d / v + T_j + T_a, from (3.38), (3.41)
        return d / v_max + tj_full + ta_full
    if d >= 2.0 * a_peak**3 / (j_max * j_max):  # Case 2: a_peak reached, v_max not (3.43)
        v_peak = (-(a_peak * a_peak) + np.sqrt(a_peak**4 + 4.0 * j_max * j_max * a_peak * d)) / (
            2.0 * j_max
        )
        return 2.0 * v_peak / a_peak + tj_full
    # Case 3: neither reached (3.44): T = 2 T_j with T_j = 2 (d / 2 / j)^(1/3)
    return 4.0 * np.cbrt(d / (2.0 * j_max))


@njit(cache=True)
def _p2p_duration_flat(d: NDArray, v_max: float, a_max: float, j_max: float) -> NDArray:
    out = np.empty_like(d)
    for i in range(d.size):
        out[i] = p2p_duration_scalar(d[i], v_max, a_max, j_max)
    return out


def p2p_duration(distance: ArrayLike, v_max: float, a_max: float, j_max: float) -> NDArray | float:
    """Duration [s] of the time-optimal rest-to-rest move over ``|distance|`` [m] (3.38).

    Scalars in give a float out; arrays of any shape give an array of the same shape.
    The sign of ``distance`` is ignored and a zero distance takes zero time.  Compiled
    (numba); :func:`p2p_duration_scalar` is the same computation for compiled callers.

    >>> round(p2p_duration(1.0, v_max=1.0, a_max=7.898, j_max=394.9), 6)
    1.146614
    """
    _check_limits(v_max, a_max, j_max)
    d = np.asarray(distance, dtype=np.float64)
    if not np.all(np.isfinite(d)):
        raise ValueError("distance must be finite")
    out = _p2p_duration_flat(np.ascontiguousarray(d).reshape(-1), float(v_max), float(a_max),
                             float(j_max))
    if d.ndim == 0:
        return float(out[0])
    return out.reshape(d.shape)
