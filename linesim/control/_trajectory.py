"""The reference trajectories of one positioning action and their updating (3.3.2, 4.2.2,
Algorithm 6; compiled helpers of :mod:`._kernel`).

``plan_kernel(x0, v0, a0, x_target, v_max, a_max, j_max, jerks, durations) -> status``
fills the seven phase jerks [m/s^3] and durations [s] of the time-optimal C2 trajectory
from the state ``(x0, v0, a0)`` to rest at ``x_target``; ``sample_kernel(x0, v0, a0,
jerks, durations, t) -> (x, v, a, j)`` evaluates it at ``t`` [s] after its start (3.24).
Both live in :mod:`linesim.motion`.  Here one axis's current trajectory is a
:data:`TRAJECTORY` record: where and when it started, its phases and its end point, which
:func:`trajectory_replan` moves (Algorithm 6, lines 8-9).

The loop samples the reference every T_s, about a thousand times per trajectory.
``sample_kernel`` integrates from the initial state through every phase before ``t`` at
each call; :func:`trajectory_plan` therefore stores the state at the start of every phase
and at the end, integrated exactly as ``sample_kernel`` integrates them (the same steps,
the same round-off snapping), so that :func:`trajectory_sample` evaluates one polynomial
and returns what ``sample_kernel`` returns, bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from linesim.motion import plan_kernel, sample_kernel
from linesim.motion.kernel import N_PHASES, REST_TOL_A, REST_TOL_V, _snap_acc, _step

__all__ = ["TRAJECTORY", "plan_kernel", "sample_kernel", "trajectory_plan",
           "trajectory_replan", "trajectory_sample"]

#: One axis's current reference trajectory.
TRAJECTORY = np.dtype([
    ("t0", np.float64),  # start [s] after the beginning of the action
    ("x0", np.float64),  # initial state: position [m], velocity [m/s], acceleration [m/s^2]
    ("v0", np.float64),
    ("a0", np.float64),
    ("target", np.float64),  # end point [m]
    ("duration", np.float64),  # [s]
    ("jerks", np.float64, (N_PHASES,)),  # phases: jerk [m/s^3] and duration [s]
    ("durations", np.float64, (N_PHASES,)),
    ("phase_x", np.float64, (N_PHASES,)),  # state at the start of each phase
    ("phase_v", np.float64, (N_PHASES,)),
    ("phase_a", np.float64, (N_PHASES,)),
    ("end_x", np.float64),  # state at and after the end (at rest)
    ("end_v", np.float64),
    ("end_a", np.float64),
], align=True)


@njit(cache=True)
def _phase_states(tr) -> None:
    """Fill the phase-start and end states of ``tr`` as ``sample_kernel`` integrates them."""
    x, v, a = tr.x0, tr.v0, tr.a0
    a_seen = abs(a)
    for k in range(N_PHASES):
        tr.phase_x[k] = x
        tr.phase_v[k] = v
        tr.phase_a[k] = a
        tk = tr.durations[k]
        if tk <= 0.0:
            continue
        x, v, a = _step(x, v, a, tr.jerks[k], tk)
        a, a_seen = _snap_acc(a, a_seen)
    if abs(v) <= REST_TOL_V and abs(a) <= REST_TOL_A:
        v = 0.0
        a = 0.0
    tr.end_x = x
    tr.end_v = v
    tr.end_a = a


@njit(cache=True)
def trajectory_plan(tr, t0: float, x0: float, v0: float, a0: float, target: float,
                    v_max: float, a_max: float, j_max: float) -> int:
    """Plan ``tr`` (:data:`TRAJECTORY`) from the state ``(x0, v0, a0)`` at ``t0`` to rest at
    ``target`` within the limits; returns plan_kernel's status (negative: failed, ``tr``
    then holds no valid trajectory)."""
    status = plan_kernel(x0, v0, a0, target, v_max, a_max, j_max, tr.jerks, tr.durations)
    if status < 0:
        return status
    tr.t0 = t0
    tr.x0 = x0
    tr.v0 = v0
    tr.a0 = a0
    tr.target = target
    tr.duration = tr.durations.sum()
    _phase_states(tr)
    return status


@njit(cache=True)
def trajectory_sample(tr, t: float) -> tuple[float, float, float]:
    """Reference ``(x, v, a)`` of ``tr`` at the action's time ``t`` [s] (Algorithm 6, lines
    11-13: the generator sampled every T_s); equal to ``sample_kernel``'s."""
    t = t - tr.t0
    if t < 0.0:
        return tr.x0, tr.v0, tr.a0
    for k in range(N_PHASES):
        tk = tr.durations[k]
        if tk <= 0.0:
            continue
        if t < tk:
            x, v, a = _step(tr.phase_x[k], tr.phase_v[k], tr.phase_a[k], tr.jerks[k], t)
            return x, v, a
        t -= tk
    return tr.end_x, tr.end_v, tr.end_a


@njit(cache=True)
def trajectory_replan(tr, t: float, x: float, v: float, a: float, target: float,
                      v_max: float, a_max: float, j_max: float) -> int:
    """Trajectory updating (Algorithm 6, line 8-9): re-plan ``tr`` at ``t`` from the
    reference's current state ``(x, v, a)``, so that the reference stays C2, to the new end
    point ``target``."""
    return trajectory_plan(tr, t, x, v, a, target, v_max, a_max, j_max)
