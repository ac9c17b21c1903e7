"""Discretised online bang-bang trajectory generator (thesis A.2, (A.14)-(A.20)).

A chain of three integrators driven by a sliding-mode controller (after [8, 94] of the
thesis): at every sample time the controller picks the jerk ``-j_max``, ``0`` or ``+j_max``
that steers the chain to the reference ``x_d`` (and its derivatives) time-optimally, while
keeping the velocity in ``[v_min, v_max]`` and the acceleration in ``[a_min, a_max]``
(asymmetric bounds; the jerk bound is symmetric).  Unlike the offline generator it can only
switch at sample instants, so for coarse sampling the acceleration chatters near the end of
a move and the velocity overshoots (3.3.3, Figure 3.11).

:func:`online_step` advances the integrator chain by one sample time (compiled, callable
from numba code); :func:`online_run` runs it over a reference sequence.

Assumption (documented, configurable): the last term of (A.19d) is printed as
``- e_a (3 e_v + e_a^2) / 3``.  Mirroring (A.19c) (``e -> -e``, ``e_aM -> -e_am``, which maps
the problem onto itself) gives ``+ e_a (3 e_v + e_a^2) / 3``; we use the mirrored sign by
default, so that moves in both directions are mirror images (tested), and keep the printed
one available as ``nu_minus_sign=-1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["online_step", "online_run", "OnlineResult"]


@njit(cache=True)
def _sign(x):
    """(A.15)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def _j_a(e_a, a, j_max):
    """(A.20d): jerk that drives the normalised acceleration error towards ``a``."""
    return -j_max * _sign(e_a - a)


@njit(cache=True)
def _j_v(e_v, e_a, v, e_am, e_aM, j_max):
    """(A.20a)-(A.20c): jerk that drives the normalised velocity error towards ``v``."""
    dv = e_a * abs(e_a) + 2.0 * (e_v - v)  # (A.20c)
    j_cv = -j_max * _sign(dv + (1.0 - abs(_sign(dv))) * e_a)  # (A.20b)
    return max(_j_a(e_a, e_am, j_max), min(j_cv, _j_a(e_a, e_aM, j_max)))  # (A.20a)


@njit(cache=True)
def sliding_mode_jerk(x, v, a, x_d, xd_dot, xd_ddot, v_min, v_max, a_min, a_max, j_max,
                      nu_minus_sign=1.0):
    """Jerk command of the sliding-mode controller (A.16)-(A.20) for the state ``(x, v, a)``
    and reference ``(x_d, xd_dot, xd_ddot)``; bounds ``v_min < 0 < v_max``,
    ``a_min < 0 < a_max``, ``j_max > 0``."""
    e_x = (x - x_d) / j_max  # (A.16)
    e_v = (v - xd_dot) / j_max
    e_a = (a - xd_ddot) / j_max
    e_vm = (v_min - xd_dot) / j_max  # (A.17)
    e_vM = (v_max - xd_dot) / j_max
    e_am = (a_min - xd_ddot) / j_max  # (A.18)
    e_aM = (a_max - xd_ddot) / j_max

    delta = e_v + e_a * abs(e_a) / 2.0  # (A.19a)
    s_d = _sign(delta)
    r = e_a * e_a + 2.0 * e_v * s_d
    if r < 0.0:  # only reachable through round-off (r >= 0 by the definition of s_d)
        r = 0.0
    sigma = (e_x + e_v * e_a * s_d - e_a**3 / 6.0 * (1.0 - 3.0 * abs(s_d))
             + s_d / 4.0 * math.sqrt(2.0 * r**3))  # (A.19b)
    q_p = e_a * e_a - 2.0 * e_v
    nu_p = e_x - e_aM * q_p / 4.0 - q_p * q_p / (8.0 * e_aM) - e_a * (3.0 * e_v - e_a**2) / 3.0
    q_m = e_a * e_a + 2.0 * e_v
    nu_m = (e_x - e_am * q_m / 4.0 - q_m * q_m / (8.0 * e_am)
            + nu_minus_sign * e_a * (3.0 * e_v + e_a**2) / 3.0)  # (A.19d), see module doc
    if e_a <= e_aM and e_v <= e_a * e_a / 2.0 - e_aM * e_aM:  # (A.19e)
        big_s = nu_p
    elif e_a >= e_am and e_v >= e_am * e_am - e_a * e_a / 2.0:
        big_s = nu_m
    else:
        big_s = sigma
    s_s = _sign(big_s)
    j_c = -j_max * _sign(big_s + (1.0 - abs(s_s)) * (delta + (1.0 - abs(s_d)) * e_a))  # (A.19f)
    j_lo = _j_v(e_v, e_a, e_vm, e_am, e_aM, j_max)
    j_hi = _j_v(e_v, e_a, e_vM, e_am, e_aM, j_max)
    return max(j_lo, min(j_c, j_hi))  # (A.19g)


@njit(cache=True)
def online_step(x, v, a, j, x_d, xd_dot, xd_ddot, v_min, v_max, a_min, a_max, j_max, t_s,
                nu_minus_sign=1.0):
    """Advance the integrator chain by one sample time ``t_s`` [s] and pick the next jerk.

    The state at step ``k - 1`` is ``(x, v, a)`` with the jerk ``j`` applied since; returns
    ``(x, v, a, j)`` at step ``k``: rectangular integration of the jerk (A.14a), trapezoidal
    of acceleration and velocity (A.14b, A.14c), then the sliding-mode jerk (A.19g) for the
    reference ``(x_d, xd_dot, xd_ddot)`` at step ``k``.
    """
    a_new = a + t_s * j  # (A.14a)
    v_new = v + t_s * (a_new + a) / 2.0  # (A.14b)
    x_new = x + t_s * (v_new + v) / 2.0  # (A.14c)
    j_new = sliding_mode_jerk(x_new, v_new, a_new, x_d, xd_dot, xd_ddot, v_min, v_max, a_min,
                              a_max, j_max, nu_minus_sign)
    return x_new, v_new, a_new, j_new


@njit(cache=True)
def _run(x0, v0, a0, x_d, v_min, v_max, a_min, a_max, j_max, t_s, nu_minus_sign, out):
    x, v, a = x0, v0, a0
    j = sliding_mode_jerk(x, v, a, x_d[0], 0.0, 0.0, v_min, v_max, a_min, a_max, j_max,
                          nu_minus_sign)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = x, v, a, j
    for k in range(1, x_d.shape[0]):
        x, v, a, j = online_step(x, v, a, j, x_d[k], 0.0, 0.0, v_min, v_max, a_min, a_max,
                                 j_max, t_s, nu_minus_sign)
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = x, v, a, j
    return out


class OnlineResult:
    """Samples of an :func:`online_run`: times ``t`` [s] and ``x, v, a, j`` arrays."""

    __slots__ = ("t", "x", "v", "a", "j")

    def __init__(self, t: NDArray, out: NDArray) -> None:
        self.t = t
        self.x, self.v, self.a, self.j = (out[:, i].copy() for i in range(4))
        for arr in (self.t, self.x, self.v, self.a, self.j):
            arr.setflags(write=False)


def online_run(x_d: ArrayLike, t_s: float, v_max: float, a_max: float, j_max: float, *,
               v_min: float | None = None, a_min: float | None = None, x0: float = 0.0,
               v0: float = 0.0, a0: float = 0.0, nu_minus_sign: float = 1.0) -> OnlineResult:
    """Run the online generator over the reference positions ``x_d[k]`` at ``t = k t_s``.

    Parameters
    ----------
    x_d : array_like
        Reference position [m] at each sample (its derivatives are taken as 0: a
        piecewise-constant target, as in Figure 3.11).
    t_s : float
        Sample time [s].
    v_max, a_max, j_max : float
        Upper velocity [m/s] and acceleration [m/s^2] bounds, jerk bound [m/s^3].
    v_min, a_min : float, optional
        Lower bounds (negative); default ``-v_max``, ``-a_max``.
    """
    v_min = -v_max if v_min is None else v_min
    a_min = -a_max if a_min is None else a_min
    for name, value in (("t_s", t_s), ("v_max", v_max), ("a_max", a_max), ("j_max", j_max),
                        ("-v_min", -v_min), ("-a_min", -a_min)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    xd = np.ascontiguousarray(np.asarray(x_d, dtype=np.float64).reshape(-1))
    if xd.size == 0 or not np.all(np.isfinite(xd)):
        raise ValueError("x_d must be a non-empty array of finite positions")
    out = np.empty((xd.size, 4))
    _run(float(x0), float(v0), float(a0), xd, float(v_min), float(v_max), float(a_min),
         float(a_max), float(j_max), float(t_s), float(nu_minus_sign), out)
    return OnlineResult(np.arange(xd.size) * t_s, out)
