"""Motion profiles of panels between the events of the DES (for timing and for the record).

Conveyors (5.2.1) are velocity controlled with a maximum velocity ``v`` reached in the rise
time ``T``: a trapezoidal velocity profile with constant acceleration ``v / T``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Rise times [s] below this count as an ideal velocity step (no ramp).
MIN_RISE_TIME = 1e-9


def conveyor_duration(distance: float, v: float, rise_time: float) -> float:
    """Time [s] to move ``|distance|`` [m] from rest to rest at velocity ``v`` [m/s]."""
    d = abs(distance)
    if d == 0.0:
        return 0.0
    if rise_time <= MIN_RISE_TIME:
        return d / v
    acc = v / rise_time
    if d >= v * rise_time:  # reaches v: ramp up and down cover v * T together
        return d / v + rise_time
    return 2.0 * math.sqrt(d / acc)


def conveyor_position(t: ArrayLike, distance: float, v: float, rise_time: float) -> NDArray:
    """Signed distance covered at time ``t`` of the move of :func:`conveyor_duration`."""
    t = np.asarray(t, dtype=float)
    d = abs(distance)
    sgn = 1.0 if distance >= 0 else -1.0
    total = conveyor_duration(d, v, rise_time)
    if d == 0.0:
        return np.zeros_like(t)
    tc = np.clip(t, 0.0, total)
    if rise_time <= MIN_RISE_TIME:
        return sgn * v * tc
    acc = v / rise_time
    if d >= v * rise_time:
        ramp = rise_time
        vp = v
    else:
        ramp = total / 2.0
        vp = acc * ramp
    s_up = 0.5 * acc * np.minimum(tc, ramp) ** 2
    s_cruise = vp * np.clip(tc - ramp, 0.0, total - 2 * ramp)
    td = np.clip(tc - (total - ramp), 0.0, ramp)
    s_down = vp * td - 0.5 * acc * td**2
    return sgn * np.minimum(s_up + s_cruise + s_down, d)


def conveyor_time_at(s: float, distance: float, v: float, rise_time: float) -> float:
    """Time at which the move of :func:`conveyor_duration` has covered ``s`` of ``distance``
    (the inverse of :func:`conveyor_position`, in closed form)."""
    d = abs(distance)
    s = min(max(s, 0.0), d)
    total = conveyor_duration(d, v, rise_time)
    if rise_time <= MIN_RISE_TIME:
        return s / v
    acc = v / rise_time
    ramp_s = min(v * rise_time / 2.0, d / 2.0)  # distance covered while speeding up
    if s <= ramp_s:
        return math.sqrt(2.0 * s / acc)
    if s >= d - ramp_s:
        return total - math.sqrt(max(2.0 * (d - s) / acc, 0.0))
    return rise_time + (s - ramp_s) / v


def p2p_duration(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Duration [s] of the time-optimal jerk-limited rest-to-rest move over ``|distance|``
    [m] (3.38-3.44, Algorithm 5): :func:`linesim.motion.p2p_duration_scalar` in plain Python,
    operation for operation, so that both give the same float bit for bit (a test checks it).

    The plant's kinematic positioning calls it four times an action (some 2 x 10^5 times a
    shift), one scalar at a time: as plain Python it needs none of the compiled kernels, whose
    first call in a process loads some 60 MB of machine code and compiler state.
    """
    d = abs(distance)
    a_peak = a_max
    if v_max * j_max < a_max * a_max:  # Case 1: v_max before a_max (3.42)
        a_peak = math.sqrt(j_max * v_max)
    tj_full = 2.0 * a_peak / j_max  # (3.39)
    ta_full = max(v_max / a_peak - tj_full / 2.0, 0.0)  # (3.40)
    d_full = a_peak * (tj_full * tj_full + 3.0 * tj_full * ta_full + 2.0 * ta_full * ta_full) / 2.0
    if d >= d_full:  # cruise at v_max: T = d / v + T_j + T_a, from (3.38), (3.41)
        return d / v_max + tj_full + ta_full
    a3 = a_peak * a_peak * a_peak  # (as the compiled kernel raises to a small whole power)
    if d >= 2.0 * a3 / (j_max * j_max):  # Case 2: a_peak reached, v_max not (3.43)
        a2 = a_peak * a_peak
        v_peak = (-a2 + math.sqrt(a2 * a2 + 4.0 * j_max * j_max * a_peak * d)) / (2.0 * j_max)
        return 2.0 * v_peak / a_peak + tj_full
    # Case 3: neither reached (3.44): T = 2 T_j with T_j = 2 (d / 2 / j)^(1/3)
    return 4.0 * math.cbrt(d / (2.0 * j_max))


class P2P:
    """:func:`p2p_duration` for one axis's limits ``(v_max, a_max, j_max)``: the terms that
    depend on the limits alone computed once, each by the same operations in the same order,
    so that ``P2P(*limits)(d) == p2p_duration(d, *limits)`` bit for bit (a test checks it).

    The kinematic positioning of the plant times every action's two axes with it (some
    10^5 calls a shift)."""

    __slots__ = ("v_max", "_tj", "_ta", "_d_full", "_case2", "_neg_a2", "_a4", "_c", "_2j",
                 "_a_peak")

    def __init__(self, v_max: float, a_max: float, j_max: float) -> None:
        a_peak = a_max
        if v_max * j_max < a_max * a_max:  # Case 1 (3.42)
            a_peak = math.sqrt(j_max * v_max)
        tj_full = 2.0 * a_peak / j_max
        ta_full = max(v_max / a_peak - tj_full / 2.0, 0.0)
        self.v_max = v_max
        self._a_peak = a_peak
        self._tj, self._ta = tj_full, ta_full
        self._d_full = (a_peak * (tj_full * tj_full + 3.0 * tj_full * ta_full
                                  + 2.0 * ta_full * ta_full) / 2.0)
        a3 = a_peak * a_peak * a_peak
        self._case2 = 2.0 * a3 / (j_max * j_max)
        a2 = a_peak * a_peak
        self._neg_a2, self._a4 = -a2, a2 * a2
        self._c = 4.0 * j_max * j_max * a_peak  # (the product's first three factors)
        self._2j = 2.0 * j_max

    def __call__(self, distance: float) -> float:
        """Duration [s] of the move over ``|distance|`` [m]."""
        d = abs(distance)
        if d >= self._d_full:
            return d / self.v_max + self._tj + self._ta
        if d >= self._case2:
            v_peak = (self._neg_a2 + math.sqrt(self._a4 + self._c * d)) / self._2j
            return 2.0 * v_peak / self._a_peak + self._tj
        return 4.0 * math.cbrt(d / self._2j)
