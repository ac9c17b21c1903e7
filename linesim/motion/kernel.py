"""Compiled core of the bang-bang trajectory generator (thesis 3.3.2): planning and sampling.

This module is the contract between :mod:`linesim.motion` and compiled callers (the 1 ms
control loop of :mod:`linesim.control`, trajectory updating 4.2.2):

* :func:`plan_kernel` computes the time-optimal, jerk-limited, C2 motion from an arbitrary
  state ``(x0, v0, a0)`` to rest at ``x_target`` and writes it as (at most) seven phases of
  constant jerk into two preallocated float64 arrays of length 7 (the parameter vector
  ``pi_x = [j_7, T_7]`` of (3.22)/(3.23)).  Unused trailing phases have zero jerk and zero
  duration.  It returns :data:`OK` (0) or a negative status code.
* :func:`sample_kernel` evaluates such a phase list exactly (the piecewise polynomials of
  (3.24)) at one time ``t``.

Both are ``@njit(cache=True)`` and allocate nothing but a small scratch array, so they can be
called from other numba code.  Python callers use :func:`linesim.motion.plan`, which checks the
inputs, names the offending quantity in its errors and wraps the result in a
:class:`~linesim.motion.trajectory.Trajectory`.

Algorithm (the A_t / V_t / X_t decomposition of 3.3.2, solved exactly)
---------------------------------------------------------------------
1. *Velocity brake.*  With ``|v0| <= v_max`` and ``|a0| <= a_max`` the velocity still exceeds
   ``v_max`` unavoidably when ``v0 + a0 |a0| / (2 j_max) > v_max`` (the velocity reached by
   removing the acceleration at once, 3.27 with the jerk of 3.25).  No trajectory then obeys
   the velocity limit.  Like Ruckig (``BrakeProfile::velocity_brake``) we first apply
   ``-j_max`` until the velocity is back at ``v_max`` (the acceleration is then negative), or
   earlier, at the moment when a switch to ``+j_max`` would just touch ``-v_max``, so that the
   brake does not push the velocity past the opposite limit; then we plan from that state
   (whose velocity may still be above ``v_max``, but whose inflection velocity is within the
   limits).  Mirror image for ``-v_max``.
2. *Stopping point.*  The time-optimal C1 velocity trajectory ``V_t(v0, a0, 0)`` (3.27-3.33)
   stops at ``x_stop``; a target within round-off (:data:`STOP_SNAP`) of it is served by that
   trajectory.  The sign of ``x_target - x_stop`` is the direction of the move: moves
   that must overshoot and come back, or whose initial velocity points away from the target,
   are the ones where it differs from the sign of ``v0``.  Everything below is written for a
   positive direction; the other one is its mirror image (the dynamics are symmetric, 3.3.2.1).
3. *Peak velocity* (the thesis's binary search on ``v*``, step 1-6 and (3.34)).  The move is
   ``V_t(v0, a0, v*)`` then ``V_t(v*, 0, 0)`` with a cruise at ``v*`` in between (3.35), whose
   distance ``D(v*)`` is continuous and increasing in ``v*``.  Instead of eleven bisection steps
   we solve ``D(v*) = x_target - x0`` on the bracket ``[max(v_inflection, 0), v_max]`` with a
   safeguarded Illinois (regula falsi) iteration to full double precision, so the target is
   hit to round-off and the duration is optimal to round-off.  If ``D(v_max)`` is short of the
   target, the cruise phase takes the rest (3.35).
4. *Decelerating start.*  When the initial acceleration is negative but the velocity at which
   it would vanish is still positive (``a0 < 0``, ``v0 - a0^2 / (2 j_max) > 0``), targets
   between ``x_stop`` and ``D(v_inflection)`` are reached by a short ``+j_max`` phase that
   lifts the acceleration from ``a0`` to some ``a1 <= 0`` followed by the stopping
   trajectory from there.  The velocity never returns to an ``a = 0`` peak, so this family is
   parametrised by ``a1`` in ``[a0, 0]`` and solved the same way.  (The thesis's search on
   ``v*`` alone cannot represent these moves; it is an extension needed for time-optimality.)
5. Phases of equal jerk that follow each other are merged and empty ones dropped, which
   leaves at most seven phases in every case (after a brake, the move either starts with
   the brake's jerk, which merges, or has at most six phases).

The same planner (:func:`_plan`) builds the sine-square trajectories of A.1
(:func:`sine_plan_kernel`): their transient phases are half sines of peak jerk ``j_max``,
whose mean jerk ``2 j_max / pi`` takes the place of ``j_max`` in the velocity sub-problem
(A.4-A.9) and whose position integral differs; consecutive half sines are not merged.

Numerics: all tolerances are named constants below.  For the thesis's limits and any
ratio ``a_max / j_max`` up to seconds, targets are hit to 1e-9 m and durations agree with
Ruckig to 1e-11 s (tests); for absurd ratios (stopping distances of kilometres) the
position error grows with the travelled distance, as double precision allows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

#: Status codes of :func:`plan_kernel` (negative = failure).
OK = 0
#: ``v_max``, ``a_max`` or ``j_max`` is not a positive finite number.
ERR_LIMITS = -1
#: ``x0``, ``v0``, ``a0`` or ``x_target`` is not finite.
ERR_NOT_FINITE = -2
#: ``|v0| > v_max`` (beyond :data:`STATE_TOL`).
ERR_VELOCITY = -3
#: ``|a0| > a_max`` (beyond :data:`STATE_TOL`).
ERR_ACCELERATION = -4
#: ``jerks`` or ``durations`` has fewer than 7 elements.
ERR_BUFFER = -5
#: the root solve did not converge (not observed in 10^6 random cases; kept as a guard).
ERR_NO_CONVERGENCE = -6
#: more phases than the output holds after merging (not observed; kept as a guard).
ERR_PHASES = -7

#: Number of phases of a trajectory (3.22).
N_PHASES = 7

#: Relative tolerance on the initial state: ``|v0| <= v_max (1 + STATE_TOL)`` and
#: ``|a0| <= a_max (1 + STATE_TOL)`` are accepted (and clamped onto the limit), so that a
#: state sampled from a previous trajectory, which may exceed a limit by round-off, can be
#: re-planned from (trajectory updating, 4.2.2).
STATE_TOL = 1e-9

#: After the end of a trajectory, :func:`sample_kernel` reports ``v = a = 0`` exactly when the
#: integrated final ``|v| <= REST_TOL_V`` [m/s] and ``|a| <= REST_TOL_A`` [m/s^2]; the planned
#: trajectories end at rest up to round-off (about 1e-15).
REST_TOL_V = 1e-9
REST_TOL_A = 1e-9

_EPS = 2.220446049250313e-16

#: Round-off snapping.  (a) A target within ``STOP_SNAP`` [m] (or ``SNAP_ULPS`` ulps of
#: the positions involved) of the stopping point is served by the stopping trajectory;
#: (b) a velocity change ``V_t(v0, a0, v_d)`` whose ``v_d`` is within ``VEL_SNAP`` [m/s]
#: (or ``SNAP_ULPS`` ulps) of the velocity reached by removing ``a0`` at once is exactly that
#: single jerk phase.  Near these points the optimal duration grows like the cube root (a)
#: or square root (b) of the excess (a micro back-and-forth move), so without snapping the
#: round-off error of a state sampled from a previous trajectory (about 1e-16 times the
#: size of that move) would cost microseconds when re-planning from it (trajectory
#: updating, 4.2.2).  The end-state error that snapping allows (1e-12 m, 1e-12 m/s) is far
#: below the 1e-9 m accuracy requirement.  Ruckig does the same with its position
#: precision of 1e-8.
STOP_SNAP = 1e-12
VEL_SNAP = 1e-12
SNAP_ULPS = 64.0

#: Maximum iterations of the root solve (Illinois steps with bisection safeguard; typically
#: 10-40 are needed for full double precision).
MAX_ITER = 200

#: Accepted distance residual of the root solve, relative to the magnitude of the distances
#: involved (target distance plus the residuals at the bracket ends); in practice the
#: residual is a few ulps of them, because the solve runs to a bracket of a few ulps.
RESIDUAL_TOL = 1e-12

_SCRATCH = 12


@njit(cache=True)
def _step(x, v, a, j, t):
    """State after ``t`` seconds of constant jerk ``j`` (3.24)."""
    return (
        x + t * (v + t * (a / 2.0 + t * j / 6.0)),
        v + t * (a + t * j / 2.0),
        a + j * t,
    )


#: Phase shapes: constant jerk (bang-bang, 3.22) or half-sine jerk ``j sin(pi t / T)``
#: (sine-square, A.1), whose acceleration transient is ``sin^2``.
SHAPE_BANG = 0
SHAPE_SINE = 1


@njit(cache=True)
def _j_eff(shape, j_max):
    """Mean jerk of a transient phase: ``j_max`` (bang-bang) or ``2 j_max / pi`` (sine-square,
    whose acceleration changes by ``2 j T / pi`` over a phase of length T, (A.3))."""
    if shape == SHAPE_SINE:
        return 2.0 * j_max / math.pi
    return j_max


@njit(cache=True)
def _phase(shape, x, v, a, j, t):
    """State after a whole phase of length ``t`` with (peak) jerk ``j``.

    Bang-bang: (3.24).  Sine-square: integrating ``j sin(pi tau / t)`` (A.1) gives
    ``da = 2 j t / pi``, ``dv = a t + j t^2 / pi`` (A.4) and
    ``dx = v t + a t^2 / 2 + j t^3 (1 / (2 pi) - 2 / pi^3)``.
    """
    if shape == SHAPE_SINE and j != 0.0:
        return (
            x + t * (v + t * (a / 2.0 + t * j * (0.5 / math.pi - 2.0 / math.pi**3))),
            v + t * (a + t * j / math.pi),
            a + 2.0 * j * t / math.pi,
        )
    return _step(x, v, a, j, t)


@njit(cache=True)
def velocity_profile(v0, a0, v_d, a_max, j_max, shape=SHAPE_BANG):
    """Time-optimal C1 velocity trajectory ``V_t(v0, a0, v_d)`` to ``(v_d, a = 0)``.

    Thesis (3.27)-(3.33): returns ``(j1, T1, T2, j3, T3)``, phase P1 with jerk ``j1``,
    P2 at constant acceleration ``a*``, P3 with jerk ``j3 = -j1``.  ``a*`` is (3.31)
    clipped to ``a_max`` (3.32), T2 is (3.33).  The decision (3.28) uses the velocity
    ``v0 + a0 |a0| / (2 j_max)`` reached by removing the acceleration at once.  For the
    sine-square shape the same holds with the mean jerk ``2 j_max / pi`` ((A.4)-(A.9));
    the returned jerks are the peak values ``+-j_max``.
    """
    je = _j_eff(shape, j_max)
    da = a0 * abs(a0) / (2.0 * je)
    v_inf = v0 + da
    if abs(v_d - v_inf) <= VEL_SNAP + SNAP_ULPS * _EPS * (abs(v0) + abs(v_d) + abs(da)):
        # A_t(a0, 0) alone (3.25, 3.26): remove the acceleration at once
        return (-j_max if a0 > 0.0 else j_max), abs(a0) / je, 0.0, 0.0, 0.0
    s = 1.0 if v_d >= v_inf else -1.0
    a0s = s * a0
    dv = s * (v_d - v0)
    ap2 = je * dv + 0.5 * a0s * a0s  # (3.31) with j1 = -j3 = s j_max
    ap = math.sqrt(ap2) if ap2 > 0.0 else 0.0
    th = 0.0
    if ap > a_max:  # (3.32), then (3.33)
        ap = a_max
        th = (dv - (2.0 * ap * ap - a0s * a0s) / (2.0 * je)) / ap
        if th < 0.0:
            th = 0.0
    t1 = (ap - a0s) / je
    if t1 < 0.0:
        t1 = 0.0
    return s * j_max, t1, th, -s * j_max, ap / je


@njit(cache=True)
def _profile_end(shape, x, v, a, j1, t1, t2, j3, t3):
    x, v, a = _phase(shape, x, v, a, j1, t1)
    x, v, a = _step(x, v, a, 0.0, t2)
    return _phase(shape, x, v, a, j3, t3)


@njit(cache=True)
def _dist_peak(shape, v0, a0, vp, a_max, j_max):
    """Distance of ``V_t(v0, a0, vp)`` followed by ``V_t(vp, 0, 0)`` (no cruise)."""
    j1, t1, t2, j3, t3 = velocity_profile(v0, a0, vp, a_max, j_max, shape)
    x, v, a = _profile_end(shape, 0.0, v0, a0, j1, t1, t2, j3, t3)
    j1, t1, t2, j3, t3 = velocity_profile(vp, 0.0, 0.0, a_max, j_max, shape)
    x, v, a = _profile_end(shape, x, vp, 0.0, j1, t1, t2, j3, t3)
    return x


@njit(cache=True)
def _dist_lift(shape, v0, a0, a1, a_max, j_max):
    """Distance of ``+j_max`` from ``a0`` to ``a1 <= 0`` followed by the stop ``V_t(., ., 0)``."""
    t = (a1 - a0) / _j_eff(shape, j_max)
    if t < 0.0:
        t = 0.0
    x, v, a = _phase(shape, 0.0, v0, a0, j_max, t)
    j1, t1, t2, j3, t3 = velocity_profile(v, a, 0.0, a_max, j_max, shape)
    x, v, a = _profile_end(shape, x, v, a, j1, t1, t2, j3, t3)
    return x


@njit(cache=True)
def _dist(shape, kind, v0, a0, p, a_max, j_max):
    if kind == 0:
        return _dist_peak(shape, v0, a0, p, a_max, j_max)
    return _dist_lift(shape, v0, a0, p, a_max, j_max)


@njit(cache=True)
def _solve(shape, kind, v0, a0, d, lo, hi, a_max, j_max):
    """Root of the increasing ``_dist(kind, ., p) = d`` on ``[lo, hi]``; (p, status).

    Illinois regula falsi (superlinear on smooth pieces) with a bisection step whenever
    the bracket does not shrink by half in two iterations, so it always converges; it stops
    when the bracket is a few ulps wide or the residual is exactly zero.
    """
    flo = _dist(shape, kind, v0, a0, lo, a_max, j_max) - d
    fhi = _dist(shape, kind, v0, a0, hi, a_max, j_max) - d
    if flo >= 0.0:
        return lo, OK
    if fhi <= 0.0:
        return hi, OK
    # magnitude of the distances involved, for the round-off level of the residual
    scale = abs(d) + abs(flo) + abs(fhi)
    side = 0
    width_prev = hi - lo
    for it in range(MAX_ITER):
        width = hi - lo
        if width <= 2.0 * _EPS * max(abs(lo), abs(hi)):
            break
        if it % 2 == 0 and it > 0 and width > 0.5 * width_prev:
            p = 0.5 * (lo + hi)  # safeguard: the last two steps did not halve the bracket
        else:
            p = hi - fhi * (hi - lo) / (fhi - flo)
        if it % 2 == 0:
            width_prev = width
        if not (lo < p < hi):
            p = 0.5 * (lo + hi)
        fp = _dist(shape, kind, v0, a0, p, a_max, j_max) - d
        if fp == 0.0:
            return p, OK
        if fp < 0.0:
            lo, flo = p, fp
            if side == -1:
                fhi *= 0.5  # Illinois: halve the stale end's weight
            side = -1
        else:
            hi, fhi = p, fp
            if side == 1:
                flo *= 0.5
            side = 1
    # the end of the bracket with the smaller residual (flo, fhi may be Illinois-scaled)
    flo = _dist(shape, kind, v0, a0, lo, a_max, j_max) - d
    fhi = _dist(shape, kind, v0, a0, hi, a_max, j_max) - d
    if -flo <= fhi:
        p, fp = lo, flo
    else:
        p, fp = hi, fhi
    if abs(fp) > RESIDUAL_TOL * scale + 1e-300:
        return p, ERR_NO_CONVERGENCE
    return p, OK


@njit(cache=True)
def _push(js, ts, n, j, t):
    if t > 0.0:
        js[n] = j
        ts[n] = t
        return n + 1
    return n


@njit(cache=True)
def _push_profile(js, ts, n, s, j1, t1, t2, j3, t3):
    n = _push(js, ts, n, s * j1, t1)
    n = _push(js, ts, n, 0.0, t2)
    return _push(js, ts, n, s * j3, t3)


@njit(cache=True)
def plan_kernel(x0: float, v0: float, a0: float, x_target: float, v_max: float, a_max: float,
                j_max: float, jerks: NDArray[np.float64], durations: NDArray[np.float64]) -> int:
    """Time-optimal jerk-limited motion from ``(x0, v0, a0)`` to rest at ``x_target``.

    Parameters
    ----------
    x0, v0, a0 : float
        Initial position [m], velocity [m/s] (``|v0| <= v_max``), acceleration [m/s^2]
        (``|a0| <= a_max``), each within the relative tolerance :data:`STATE_TOL`.
    x_target : float
        Target position [m]; the motion ends there with ``v = a = 0``.
    v_max, a_max, j_max : float
        Limits [m/s], [m/s^2], [m/s^3], positive.
    jerks, durations : float64 arrays, length >= 7
        Output: jerk [m/s^3] and duration [s] of each phase; trailing unused phases get 0.

    Returns
    -------
    int
        :data:`OK` or one of the ``ERR_*`` codes of this module.

    Notes
    -----
    A state sampled (:func:`sample_kernel`) from a trajectory of this kernel that started
    within the limits is always accepted again (trajectory updating, 4.2.2): such
    trajectories never brake past ``v_max``, and round-off above a limit is within
    :data:`STATE_TOL`.
    """
    if jerks.shape[0] < N_PHASES or durations.shape[0] < N_PHASES:
        return ERR_BUFFER
    return _plan(SHAPE_BANG, True, N_PHASES, x0, v0, a0, x_target, v_max, a_max, j_max,
                 jerks, durations)


@njit(cache=True)
def _plan(shape, merge, nmax, x0, v0, a0, x_target, v_max, a_max, j_max, jerks, durations):
    """Shared planner of the bang-bang and sine-square generators (see module docstring)."""
    for k in range(jerks.shape[0]):
        jerks[k] = 0.0
        durations[k] = 0.0
    if not (
        math.isfinite(v_max) and math.isfinite(a_max) and math.isfinite(j_max)
        and v_max > 0.0 and a_max > 0.0 and j_max > 0.0
    ):
        return ERR_LIMITS
    if not (
        math.isfinite(x0) and math.isfinite(v0) and math.isfinite(a0) and math.isfinite(x_target)
    ):
        return ERR_NOT_FINITE
    if abs(v0) > v_max * (1.0 + STATE_TOL):
        return ERR_VELOCITY
    if abs(a0) > a_max * (1.0 + STATE_TOL):
        return ERR_ACCELERATION
    v0 = min(max(v0, -v_max), v_max)
    a0 = min(max(a0, -a_max), a_max)

    js = np.zeros(_SCRATCH)
    ts = np.zeros(_SCRATCH)
    n = 0
    x, v, a = x0, v0, a0

    # 1. velocity brake (Ruckig's velocity_brake): the velocity will exceed the limit anyway.
    je = _j_eff(shape, j_max)
    v_inf = v + a * abs(a) / (2.0 * je)
    if v_inf > v_max or v_inf < -v_max:
        s = 1.0 if v_inf > v_max else -1.0
        vs, as_ = s * v, s * a  # as_ > 0 here
        # Brake to the acceleration a_b < 0 at which the velocity is back at v_max ...
        disc = as_ * as_ - 2.0 * je * (v_max - vs)
        ab = -math.sqrt(disc if disc > 0.0 else 0.0)
        # ... or earlier, at the a_b from which removing it would just reach -v_max,
        # whichever comes first (a strong brake must not overshoot the other limit;
        # Ruckig's t_to_v_min).
        disc = as_ * as_ / 2.0 + je * (vs + v_max)
        ab2 = -math.sqrt(disc if disc > 0.0 else 0.0)
        if ab2 > ab:
            ab = ab2
        # (-a_max is not reached first: with vs <= v_max and as_ <= a_max, |a_b| <= as_.)
        tb = (as_ - ab) / je
        n = _push(js, ts, n, -s * j_max, tb)
        x, v, a = _phase(shape, x, v, a, -s * j_max, tb)
        a = min(max(a, -a_max), a_max)

    # 2. stopping point and direction
    j1, t1, t2, j3, t3 = velocity_profile(v, a, 0.0, a_max, j_max, shape)
    xs, _, _ = _profile_end(shape, 0.0, v, a, j1, t1, t2, j3, t3)
    d = x_target - x
    if abs(d - xs) <= STOP_SNAP + SNAP_ULPS * _EPS * (abs(x_target) + abs(x) + abs(xs)):
        n = _push_profile(js, ts, n, 1.0, j1, t1, t2, j3, t3)
    else:
        s = 1.0 if d > xs else -1.0
        vn, an, dn = s * v, s * a, s * d
        v_inf = vn + an * abs(an) / (2.0 * je)
        done = False
        if an < 0.0 and v_inf > 0.0:
            # 4. decelerating start: lift the acceleration to a1 in [a0, 0], then stop
            if dn < _dist_lift(shape, vn, an, 0.0, a_max, j_max):
                a1, status = _solve(shape, 1, vn, an, dn, an, 0.0, a_max, j_max)
                if status != OK:
                    return status
                tl = (a1 - an) / je
                n = _push(js, ts, n, s * j_max, tl)
                xl, vl, al = _phase(shape, 0.0, vn, an, j_max, tl)
                j1, t1, t2, j3, t3 = velocity_profile(vl, al, 0.0, a_max, j_max, shape)
                n = _push_profile(js, ts, n, s, j1, t1, t2, j3, t3)
                done = True
        if not done:
            # 3. peak velocity v* in [max(v_inflection, 0), v_max], then cruise (3.35)
            lo = min(max(v_inf, 0.0), v_max)
            d_full = _dist_peak(shape, vn, an, v_max, a_max, j_max)
            if dn >= d_full:
                vp = v_max
                t_cruise = (dn - d_full) / v_max
            else:
                vp, status = _solve(shape, 0, vn, an, dn, lo, v_max, a_max, j_max)
                if status != OK:
                    return status
                t_cruise = 0.0
            j1, t1, t2, j3, t3 = velocity_profile(vn, an, vp, a_max, j_max, shape)
            n = _push_profile(js, ts, n, s, j1, t1, t2, j3, t3)
            n = _push(js, ts, n, 0.0, t_cruise)
            j1, t1, t2, j3, t3 = velocity_profile(vp, 0.0, 0.0, a_max, j_max, shape)
            n = _push_profile(js, ts, n, s, j1, t1, t2, j3, t3)

    # 5. merge equal neighbouring jerks (bang-bang only: two half-sines are not one)
    m = 0
    for k in range(n):
        if merge and m > 0 and js[k] == js[m - 1]:
            ts[m - 1] += ts[k]
        else:
            js[m] = js[k]
            ts[m] = ts[k]
            m += 1
    if m > nmax:
        return ERR_PHASES
    for k in range(m):
        jerks[k] = js[k]
        durations[k] = ts[k]
    return OK


#: At phase boundaries an acceleration below ``ACC_SNAP_ULPS`` ulps of the largest
#: acceleration so far is round-off of a phase meant to end at ``a = 0``; it is set to 0
#: exactly, because it would otherwise grow quadratically in position over a long
#: following cruise (1e-15 m/s^2 over 2000 s is 2e-9 m).
ACC_SNAP_ULPS = 64.0


@njit(cache=True)
def _snap_acc(a, a_seen):
    if abs(a) > a_seen:
        a_seen = abs(a)
    if abs(a) <= ACC_SNAP_ULPS * _EPS * a_seen:
        a = 0.0
    return a, a_seen


@njit(cache=True)
def sample_kernel(x0: float, v0: float, a0: float, jerks: NDArray[np.float64],
                  durations: NDArray[np.float64], t: float) -> tuple[float, float, float, float]:
    """State ``(x, v, a, j)`` at time ``t`` [s] of the phases ``jerks``, ``durations`` (3.24).

    Exact piecewise-polynomial evaluation from the initial state.  Before ``t = 0`` the
    initial state is held with ``j = 0``; at and after the end the final state is held with
    ``j = 0``, and ``v``, ``a`` are reported as exactly 0 when the end state is rest up to
    :data:`REST_TOL_V`, :data:`REST_TOL_A`.  Phase boundaries belong to the later phase.
    """
    x, v, a = x0, v0, a0
    if t < 0.0:
        return x, v, a, 0.0
    n = jerks.shape[0]
    a_seen = abs(a0)
    for k in range(n):
        tk = durations[k]
        if tk <= 0.0:
            continue
        if t < tk:
            x, v, a = _step(x, v, a, jerks[k], t)
            return x, v, a, jerks[k]
        x, v, a = _step(x, v, a, jerks[k], tk)
        a, a_seen = _snap_acc(a, a_seen)
        t -= tk
    if abs(v) <= REST_TOL_V and abs(a) <= REST_TOL_A:
        v = 0.0
        a = 0.0
    return x, v, a, 0.0


@njit(cache=True)
def sample_many(x0, v0, a0, jerks, durations, t, out):
    """Vectorised :func:`sample_kernel`: ``out[i] = (x, v, a, j)`` at ``t[i]``."""
    return sample_many_shape(SHAPE_BANG, x0, v0, a0, jerks, durations, t, out)


# --- sine-square generator (A.1) --------------------------------------------------------

#: Phases of a sine-square trajectory from an arbitrary state: as the bang-bang one, plus
#: one, because consecutive half-sine phases of equal sign are not merged (a brake followed
#: by a full seven-phase move).
N_PHASES_SINE = 8


@njit(cache=True)
def sine_plan_kernel(x0: float, v0: float, a0: float, x_target: float, v_max: float,
                     a_max: float, j_max: float, jerks: NDArray[np.float64],
                     durations: NDArray[np.float64]) -> int:
    """Sine-square (C3) motion from ``(x0, v0, a0)`` (zero initial jerk) to rest at
    ``x_target`` (A.1): the X_t construction of :func:`plan_kernel` with half-sine jerk
    phases (A.1)-(A.9).  ``jerks`` holds the *peak* jerk of each phase; arrays of length
    >= :data:`N_PHASES_SINE`.  Same status codes as :func:`plan_kernel`.
    """
    if jerks.shape[0] < N_PHASES_SINE or durations.shape[0] < N_PHASES_SINE:
        return ERR_BUFFER
    return _plan(SHAPE_SINE, False, N_PHASES_SINE, x0, v0, a0, x_target, v_max, a_max, j_max,
                 jerks, durations)


@njit(cache=True)
def _sine_partial(x, v, a, j, T, tau):
    """State ``tau`` into a half-sine jerk phase ``j sin(pi tau / T)`` of length ``T``."""
    if T < 1e-150:  # negligible phase (pi / T would overflow)
        return x + v * tau, v, a, 0.0
    w = math.pi / T
    c = j / w
    wt = w * tau
    return (
        x + v * tau + a * tau * tau / 2.0 + c * (tau * tau / 2.0 - (1.0 - math.cos(wt)) / (w * w)),
        v + a * tau + c * (tau - math.sin(wt) / w),
        a + c * (1.0 - math.cos(wt)),
        j * math.sin(wt),
    )


@njit(cache=True)
def sample_many_shape(shape, x0, v0, a0, jerks, durations, t, out):
    """``out[i] = (x, v, a, j)`` at ``t[i]`` for phases of the given shape; the final state
    is held after the end (and reported as rest within :data:`REST_TOL_V`, ``_A``)."""
    n = jerks.shape[0]
    starts = np.zeros(n + 1)
    xs = np.zeros(n + 1)
    vs = np.zeros(n + 1)
    as_ = np.zeros(n + 1)
    x, v, a = x0, v0, a0
    tc = 0.0
    a_seen = abs(a0)
    for k in range(n):
        starts[k] = tc
        xs[k], vs[k], as_[k] = x, v, a
        if durations[k] > 0.0:
            x, v, a = _phase(shape, x, v, a, jerks[k], durations[k])
            a, a_seen = _snap_acc(a, a_seen)
            tc += durations[k]
    starts[n] = tc
    if abs(v) <= REST_TOL_V and abs(a) <= REST_TOL_A:
        v = 0.0
        a = 0.0
    xs[n], vs[n], as_[n] = x, v, a
    for i in range(t.shape[0]):
        ti = t[i]
        if ti < 0.0:
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = x0, v0, a0, 0.0
            continue
        if ti >= tc:
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = xs[n], vs[n], as_[n], 0.0
            continue
        for k in range(n):
            if durations[k] > 0.0 and ti < starts[k] + durations[k]:
                tau = ti - starts[k]
                if shape == SHAPE_SINE and jerks[k] != 0.0:
                    xx, vv, aa, jj = _sine_partial(xs[k], vs[k], as_[k], jerks[k],
                                                   durations[k], tau)
                else:
                    xx, vv, aa = _step(xs[k], vs[k], as_[k], jerks[k], tau)
                    jj = jerks[k]
                out[i, 0], out[i, 1], out[i, 2], out[i, 3] = xx, vv, aa, jj
                break
    return out
