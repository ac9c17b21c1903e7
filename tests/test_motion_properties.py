"""Property-based tests (hypothesis) of the bang-bang generator's trajectories (3.3.2).

Invariants, for any admissible state and limits: the jerk is one of ``-j_max, 0, j_max``;
``|a| <= a_max`` and ``|v| <= v_max`` everywhere (checked on a grid plus every interior
extremum of ``v``, where ``a = 0``); position, velocity and acceleration are continuous at
every phase boundary; the motion ends on the target at rest and then holds still.  When the
initial acceleration makes exceeding ``v_max`` unavoidable, the velocity bound is the
overshoot of braking at once, ``|v0 + a0 |a0| / (2 j_max)|``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from linesim.motion import Trajectory, plan

#: Relative tolerance on the limits (round-off of the exact evaluation).
LIMIT_RTOL = 1e-9
#: Continuity: the state may change by at most (bound of its derivative) * 2 delta
#: across a boundary sampled at +-delta; plus this absolute round-off allowance.
CONT_ATOL = 1e-12
#: Re-planned remaining duration vs the rest of the original plan [s per s of duration].
BELLMAN_TOL = 1e-9
#: Target accuracy [m].
POS_TOL = 1e-9


@st.composite
def problems(draw):
    v_max = draw(st.floats(0.05, 5.0))
    a_max = draw(st.floats(0.2, 20.0))
    j_max = a_max * draw(st.floats(0.5, 300.0))
    fv = draw(st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0])))
    fa = draw(st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0])))
    x0 = draw(st.floats(-3.0, 3.0))
    mag = draw(st.one_of(st.just(0.0), st.floats(-7.0, 0.6).map(lambda e: 10.0**e)))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    return x0, fv * v_max, fa * a_max, x0 + sign * mag, v_max, a_max, j_max


def _phase_states(tr: Trajectory):
    b = tr.boundaries
    x, v, a, _ = tr.sample(b)
    return b, x, v, a


@given(problems())
def test_limits_continuity_and_rest(problem):
    x0, v0, a0, xt, v_max, a_max, j_max = problem
    tr = plan(*problem)
    assert np.all(np.isin(tr.jerks, [-j_max, 0.0, j_max]))
    assert np.all(tr.durations >= 0) and tr.durations.shape == (7,)

    b, xb, vb, ab = _phase_states(tr)
    # interior extrema of v: where a = 0 inside a phase of non-zero jerk
    crit = []
    for k in range(7):
        if tr.durations[k] > 0 and tr.jerks[k] != 0:
            tau = -ab[k] / tr.jerks[k]
            if 0 < tau < tr.durations[k]:
                crit.append(b[k] + tau)
    t = np.concatenate([np.linspace(0, tr.duration, 1001), b, crit])
    x, v, a, j = tr.sample(t)
    v_inf = v0 + a0 * abs(a0) / (2 * j_max)
    v_bound = max(v_max, abs(v_inf))
    assert np.max(np.abs(v)) <= v_bound * (1 + LIMIT_RTOL)
    assert np.max(np.abs(a)) <= a_max * (1 + LIMIT_RTOL)
    assert np.max(np.abs(j)) <= j_max
    if abs(v_inf) > v_max:  # braking at once is what bounds the overshoot
        assert np.max(np.abs(v)) >= abs(v_inf) * (1 - 1e-9)
        assert tr.jerks[0] == -np.sign(v_inf) * j_max

    # continuity at each boundary: left and right samples at +-delta
    delta = 1e-7 * max(tr.duration, 1e-3)
    xl, vl, al, _ = tr.sample(b - delta)
    xr, vr, ar, _ = tr.sample(b + delta)
    inner = (b - delta > 0) & (b + delta < tr.duration)
    assert np.all(np.abs(xr - xl)[inner] <= 2 * delta * v_bound * (1 + 1e-6) + CONT_ATOL)
    assert np.all(np.abs(vr - vl)[inner] <= 2 * delta * a_max * (1 + 1e-6) + CONT_ATOL)
    assert np.all(np.abs(ar - al)[inner] <= 2 * delta * j_max * (1 + 1e-6) + CONT_ATOL)

    # ends at the target at rest, and holds
    xe, ve, ae, je = tr.sample(np.array([tr.duration, tr.duration + 0.5, tr.duration + 1e3]))
    assert np.all(np.abs(xe - xt) <= POS_TOL)
    assert np.all(ve == 0) and np.all(ae == 0) and np.all(je == 0)
    # the start is the initial state
    np.testing.assert_allclose(tr.sample(0.0)[:3], (x0, v0, a0), rtol=0, atol=1e-12)


@given(problems())
def test_replanning_from_a_sampled_state_keeps_the_end_time(problem):
    """Bellman: re-planning from the trajectory's own state at time t to the same target
    (trajectory updating, 4.2.2) gives the remaining duration of the original plan."""
    tr = plan(*problem)
    _, v0, a0, xt, v_max, a_max, j_max = problem
    assume(abs(v0 + a0 * abs(a0) / (2 * j_max)) <= v_max)  # no brake: states stay in limits
    # Moves far above the round-off snapping thresholds (kernel.STOP_SNAP, VEL_SNAP), which
    # are deliberate discontinuities at the 1e-12 level.
    _, v, _, _ = tr.sample(np.linspace(0, tr.duration, 201))
    assume(np.max(np.abs(v)) * tr.duration > 1e-8)
    for frac in (0.1, 0.5, 0.9):
        t = frac * tr.duration
        x, v, a, _ = tr.sample(t)
        rest = plan(x, v, a, xt, v_max, a_max, j_max)
        assert abs(rest.duration - (tr.duration - t)) <= BELLMAN_TOL * (1 + tr.duration)
