"""The arbitrary-state bang-bang generator (3.3.2) against Ruckig, plus explicit edge cases.

Ruckig (PyPI ``ruckig``) solves the same problem (target velocity and acceleration 0) with
an independent algorithm; we require equal durations to ``DURATION_TOL`` and our
trajectory to end on the target at rest.  The number of seeded random cases per test is
``LINESIM_TEST_CASES`` (default 1,500; the issue's 10,000 is
``LINESIM_TEST_CASES=10000``).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import ruckig

from linesim.motion import (
    ERR_ACCELERATION,
    ERR_BUFFER,
    ERR_LIMITS,
    ERR_NOT_FINITE,
    ERR_VELOCITY,
    OK,
    Trajectory,
    p2p_duration,
    p2p_trajectory,
    plan,
    plan_kernel,
    sample_kernel,
)

N_CASES = int(os.environ.get("LINESIM_TEST_CASES", "1500"))

#: Agreement of durations with Ruckig [s] (the issue's requirement).
DURATION_TOL = 1e-6
#: End position [m]: 1e-9 m, relaxed by 1e-12 per metre of travelled path for the rare
#: random cases (long brakes and cruises of hundreds of metres), where the double-precision
#: round-off of the phase durations themselves is of that order.
POS_TOL = 1e-9
POS_TOL_PER_M = 1e-12

LIMITS_X = (1.0, 7.898, 394.9)  # Symbols chapter / chapter 6
LIMITS_Y = (0.5, 2.896, 144.8)
LIMITS_FIG = (1.5, 2.0, 10.0)  # Figure 3.10


def _ruckig(x0, v0, a0, xt, v_max, a_max, j_max):
    inp = ruckig.InputParameter(1)
    inp.current_position = [x0]
    inp.current_velocity = [v0]
    inp.current_acceleration = [a0]
    inp.target_position = [xt]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [v_max]
    inp.max_acceleration = [a_max]
    inp.max_jerk = [j_max]
    traj = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, traj)
    (x_end,), _, _ = traj.at_time(traj.duration)
    return traj.duration, abs(x_end - xt)


def ruckig_duration(x0, v0, a0, xt, v_max, a_max, j_max):
    """Duration of Ruckig's time-optimal single-DoF trajectory to rest at ``xt``, or None.

    Ruckig works to an absolute position precision of about 1e-8, which is coarse for the
    sub-micrometre moves we test.  The problem is invariant under a change of the length
    unit (x, v, a, j and the limits all scale by k, the durations do not), so we first hand
    it to Ruckig relative to ``x0`` in a unit where the move's length scale is 1.  Ruckig
    rarely fails in its step 1 (``RuckigError``) on some inputs; then we retry in the
    original unit.  A Ruckig trajectory that misses the target by more than
    ``RUCKIG_MISS`` times the move's length scale is no reference either.  In both cases
    we return None (the callers count these).
    """
    stop = abs(v0) * (abs(v0) / a_max + a_max / j_max) + abs(a0) ** 3 / j_max**2
    scale = max(abs(xt - x0), stop)
    if 0.0 < scale < 1.0:
        try:
            k = 1.0 / scale
            duration, miss = _ruckig(0.0, k * v0, k * a0, k * (xt - x0), k * v_max,
                                     k * a_max, k * j_max)
            if miss <= RUCKIG_MISS:
                return duration
        except ruckig.RuckigError:
            pass
    try:
        duration, miss = _ruckig(x0, v0, a0, xt, v_max, a_max, j_max)
    except ruckig.RuckigError:
        return None
    return duration if miss <= RUCKIG_MISS * min(scale, 1.0) else None


#: Accepted end-position miss of a Ruckig reference, relative to the move's length scale.
RUCKIG_MISS = 1e-9


#: Largest accepted fraction of random cases on which Ruckig itself fails.
MAX_RUCKIG_FAILURES = 0.005


def path_length(tr: Trajectory) -> float:
    t = np.linspace(0, tr.duration, 2001)
    _, v, _, _ = tr.sample(t)
    return float(np.sum(np.abs(v)) * (t[1] - t[0]))


def assert_ends_at_rest(tr: Trajectory, x_target: float) -> None:
    x, v, a, j = tr.sample(tr.duration + 1.0)
    assert v == 0.0 and a == 0.0 and j == 0.0
    xe, ve, ae = _integrate_end(tr)
    tol = POS_TOL + POS_TOL_PER_M * path_length(tr)
    assert abs(xe - x_target) <= tol, (xe, x_target)
    assert abs(x - x_target) <= tol
    assert abs(ve) <= 1e-9 and abs(ae) <= 1e-9


def _integrate_end(tr: Trajectory) -> tuple[float, float, float]:
    """End state by exact integration in extended precision (independent of the kernel)."""
    x, v, a = np.longdouble(tr.x0), np.longdouble(tr.v0), np.longdouble(tr.a0)
    for j, t in zip(tr.jerks.astype(np.longdouble), tr.durations.astype(np.longdouble),
                    strict=True):
        x += v * t + a * t**2 / 2 + j * t**3 / 6
        v += a * t + j * t**2 / 2
        a += j * t
    return float(x), float(v), float(a)


def random_limits(rng: np.random.Generator) -> tuple[float, float, float]:
    if rng.random() < 0.2:
        return (LIMITS_X, LIMITS_Y, LIMITS_FIG)[rng.integers(3)]
    v = 10 ** rng.uniform(-1.0, 0.7)
    a = 10 ** rng.uniform(-0.5, 1.2)
    j = a * 10 ** rng.uniform(-0.5, 2.5)  # a / j from 3 s to 3 ms (thesis: 20 ms)
    return v, a, j


def random_state(rng: np.random.Generator, v_max: float, a_max: float) -> tuple:
    """Random (x0, v0, a0, x_target) mixing the interior with the limits and tiny moves."""
    x0 = rng.uniform(-2, 2)
    r = rng.random()
    if r < 0.7:
        xt = rng.uniform(-2, 2)
    elif r < 0.85:
        xt = x0 + rng.choice([-1, 1]) * 10 ** rng.uniform(-6, -2)
    else:
        xt = x0
    v0 = rng.uniform(-v_max, v_max) if rng.random() < 0.8 else rng.choice([-v_max, 0.0, v_max])
    a0 = rng.uniform(-a_max, a_max) if rng.random() < 0.8 else rng.choice([-a_max, 0.0, a_max])
    return x0, float(v0), float(a0), xt


def test_arbitrary_state_matches_ruckig():
    rng = np.random.default_rng(20261213)
    worst, failed = 0.0, 0
    for _ in range(N_CASES):
        lim = random_limits(rng)
        x0, v0, a0, xt = random_state(rng, lim[0], lim[1])
        tr = plan(x0, v0, a0, xt, *lim)
        assert_ends_at_rest(tr, xt)
        ref = ruckig_duration(x0, v0, a0, xt, *lim)
        if ref is None:
            failed += 1
            continue
        assert abs(tr.duration - ref) <= DURATION_TOL, (x0, v0, a0, xt, lim, tr.duration, ref)
        worst = max(worst, abs(tr.duration - ref))
    assert failed <= MAX_RUCKIG_FAILURES * N_CASES
    print(f"{N_CASES} arbitrary-state cases, worst |T - T_ruckig| = {worst:.3g} s, "
          f"ruckig failed on {failed}")


def test_p2p_matches_ruckig():
    rng = np.random.default_rng(7)
    worst, failed = 0.0, 0
    for _ in range(N_CASES):
        lim = random_limits(rng)
        x0 = rng.uniform(-2, 2)
        xt = x0 + rng.choice([-1, 1]) * 10 ** rng.uniform(-7, 0.5)
        tr = p2p_trajectory(x0, xt, *lim)
        assert_ends_at_rest(tr, xt)
        # the general generator from rest agrees with the closed form
        assert abs(plan(x0, 0.0, 0.0, xt, *lim).duration - tr.duration) <= 1e-9
        assert p2p_duration(xt - x0, *lim) == pytest.approx(tr.duration, rel=1e-14)
        ref = ruckig_duration(x0, 0.0, 0.0, xt, *lim)
        if ref is None:
            failed += 1
            continue
        assert abs(tr.duration - ref) <= DURATION_TOL
        worst = max(worst, abs(tr.duration - ref))
    assert failed <= MAX_RUCKIG_FAILURES * N_CASES
    print(f"{N_CASES} p2p cases, worst |T - T_ruckig| = {worst:.3g} s, ruckig failed on {failed}")


def _stop_distance(v0: float, a_max: float, j_max: float) -> float:
    """Distance to stop from ``v0 >= a_max^2 / j_max`` at ``a0 = 0``: the symmetric
    velocity ramp averages ``v0 / 2`` over ``T = v0 / a_max + a_max / j_max``."""
    assert v0 >= a_max**2 / j_max
    return v0 / 2 * (v0 / a_max + a_max / j_max)


V, A, J = LIMITS_FIG
EDGE_CASES = {
    # overshoot and come back: full speed towards a target 1 mm ahead
    "overshoot": (0.0, V, 0.0, 1e-3),
    "overshoot_accelerating": (0.0, 0.8 * V, A, 1e-3),
    # initial velocity pointing away from the target
    "away": (0.0, -V, 0.0, 1.0),
    "away_braking": (0.0, -0.5 * V, A, 0.3),
    # a0 will push the velocity past v_max unless braking starts now (and even then)
    "push_past_vmax": (0.0, 0.9 * V, A, 5.0),
    "push_past_vmax_back": (0.0, 0.9 * V, A, -5.0),
    "push_past_vmax_at_limit": (0.0, V, A, 5.0),
    "push_past_minus_vmax": (0.0, -0.95 * V, -0.9 * A, 0.0),
    # a0 reaches v_max if braking starts within a few ms
    "brake_almost_now": (0.0, V - 1.05 * A**2 / (2 * J), A, 5.0),
    # targets 1 um away
    "micro_from_rest": (0.0, 0.0, 0.0, 1e-6),
    "micro_moving": (0.0, 0.01, -0.5, 1e-6),
    "micro_back": (0.3, 0.0, 0.0, 0.3 - 1e-6),
    # target equal to the current position with v0, a0 not zero
    "same_position": (0.2, 0.4, 1.0, 0.2),
    "same_position_neg": (0.2, -0.4, 1.5, 0.2),
    # decelerating start, target between the stopping point and D(v_inflection)
    "lift": (0.0, 1.0, -1.5, 0.60),
    # exactly at the stopping point
    "stop_point": (0.0, 1.2, 0.0, _stop_distance(1.2, A, J)),
    # cruising at v_max, far target: pure cruise then braking
    "cruise": (0.0, V, 0.0, 10.0),
    "at_limits": (0.0, -V, -A, -3.0),
}


@pytest.mark.parametrize("case", list(EDGE_CASES), ids=list(EDGE_CASES))
def test_edge_cases_match_ruckig(case):
    x0, v0, a0, xt = EDGE_CASES[case]
    tr = plan(x0, v0, a0, xt, V, A, J)
    ref = ruckig_duration(x0, v0, a0, xt, V, A, J)
    assert ref is not None
    assert abs(tr.duration - ref) <= DURATION_TOL
    assert_ends_at_rest(tr, xt)
    assert np.count_nonzero(tr.durations) <= 7


def test_stop_point_is_the_stopping_trajectory():
    x_stop = _stop_distance(1.2, A, J)
    tr = plan(0.0, 1.2, 0.0, x_stop, V, A, J)
    # Near the stopping point the optimal time grows like the cube root of the extra
    # distance (as p2p Case 3), so an ulp of x_stop (1e-16 m) may cost up to
    # (1e-16 / j)^(1/3) ~ 2e-6 s: that is the conditioning, not an error.
    assert tr.duration == pytest.approx(1.2 / A + A / J, abs=DURATION_TOL)
    assert tr.durations[0] == pytest.approx(A / J, abs=DURATION_TOL)


def test_overshoot_really_overshoots():
    tr = plan(*EDGE_CASES["overshoot"], V, A, J)
    x, v, _, _ = tr.sample(np.linspace(0, tr.duration, 5001))
    assert x.max() > 1e-3 + 0.1  # goes well past the target ...
    assert v.min() < 0  # ... and comes back


def test_away_reverses_first():
    tr = plan(*EDGE_CASES["away"], V, A, J)
    x, v, _, _ = tr.sample(np.linspace(0, tr.duration, 5001))
    assert x.min() < 0 and v.max() > 0


BRAKE_NOW = (0.0, V - A**2 / (2 * J), A, 5.0)


@pytest.mark.parametrize("state", [BRAKE_NOW, EDGE_CASES["brake_almost_now"]],
                         ids=["now", "almost_now"])
def test_brake_now_touches_vmax_without_passing_it(state):
    x0, v0, a0, xt = state
    tr = plan(x0, v0, a0, xt, V, A, J)
    _, v, _, _ = tr.sample(np.linspace(0, tr.duration, 20001))
    assert v.max() <= V * (1 + 1e-12)
    assert v.max() == pytest.approx(V, rel=1e-6)  # and cruises at it


def test_brake_now_closed_form():
    """v0 + a0^2 / (2 j) = v_max exactly: -j_max at once for a0 / j_max reaches v_max, then
    cruise and the symmetric stop.  (Ruckig 0.19 returns 6.48 s here instead of 3.82 s:
    at this exact boundary its brake test fires on round-off; with 5 % slack, in
    EDGE_CASES, the two agree.)"""
    x0, v0, a0, xt = BRAKE_NOW
    tr = plan(x0, v0, a0, xt, V, A, J)
    t1 = a0 / J
    x1 = v0 * t1 + a0 * t1**2 / 2 - J * t1**3 / 6
    x_stop = _stop_distance(V, A, J)
    expected = t1 + (xt - x0 - x1 - x_stop) / V + (V / A + A / J)
    assert tr.duration == pytest.approx(expected, abs=1e-12)
    assert tr.jerks[0] == -J


def test_push_past_vmax_brakes_immediately():
    x0, v0, a0, xt = EDGE_CASES["push_past_vmax"]
    tr = plan(x0, v0, a0, xt, V, A, J)
    assert tr.jerks[0] == -J
    _, v, _, _ = tr.sample(np.linspace(0, tr.duration, 20001))
    # the unavoidable overshoot is the one of immediate braking, v0 + a0^2 / (2 j)
    assert v.max() == pytest.approx(v0 + a0**2 / (2 * J), rel=1e-6)


def test_kernel_equals_python_wrapper():
    rng = np.random.default_rng(3)
    jerks, durations = np.empty(7), np.empty(7)
    for _ in range(300):
        lim = random_limits(rng)
        x0, v0, a0, xt = random_state(rng, lim[0], lim[1])
        assert plan_kernel(x0, v0, a0, xt, *lim, jerks, durations) == OK
        tr = plan(x0, v0, a0, xt, *lim)
        np.testing.assert_array_equal(jerks, tr.jerks)
        np.testing.assert_array_equal(durations, tr.durations)
        ts = rng.uniform(-0.1, tr.duration + 0.1, 20)
        xs, vs, as_, js = tr.sample(ts)
        for k, t in enumerate(ts):
            ref = sample_kernel(x0, v0, a0, jerks, durations, t)
            got = (xs[k], vs[k], as_[k], js[k])
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def _acc_limited_duration(d: float, v0: float, v_max: float, a_max: float) -> float:
    """Time-optimal duration with infinite jerk (double integrator, bang-bang acceleration):
    from velocity ``v0`` to rest ``d`` ahead (mirrored if the stop is past the target)."""
    if d < v0 * abs(v0) / (2 * a_max):
        d, v0 = -d, -v0
    vp = min(math.sqrt(a_max * d + v0 * v0 / 2), v_max)
    cruise = (d - (vp * vp - v0 * v0) / (2 * a_max) - vp * vp / (2 * a_max)) / vp if vp else 0
    return (vp - v0) / a_max + vp / a_max + max(cruise, 0.0)


def test_jerk_limited_not_faster_than_acceleration_limited():
    rng = np.random.default_rng(11)
    for _ in range(500):
        v_max, a_max, j_max = random_limits(rng)
        x0, v0, _, xt = random_state(rng, v_max, a_max)
        t_acc = _acc_limited_duration(xt - x0, v0, v_max, a_max)
        assert plan(x0, v0, 0.0, xt, v_max, a_max, j_max).duration >= t_acc - 1e-9
        # and tends to it as j_max -> infinity (the difference is O(a_max / j_max))
        t_big = plan(x0, v0, 0.0, xt, v_max, a_max, 1e7 * a_max).duration
        assert t_big == pytest.approx(t_acc, abs=1e-4 * (1 + t_acc))


def test_p2p_trajectory_phases_are_symmetric():
    tr = p2p_trajectory(1.0, -0.5, *LIMITS_X)
    assert tr.jerks[0] == -LIMITS_X[2] and tr.jerks[-1] == -LIMITS_X[2]
    d = tr.durations
    assert d[0] == d[2] == d[4] == d[6] and d[1] == d[5]


def test_trajectory_is_immutable():
    tr = plan(0, 0, 0, 1, *LIMITS_X)
    with pytest.raises(AttributeError):
        tr.x0 = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        tr.durations[0] = 1.0


def test_sample_shapes_and_hold():
    tr = plan(0.1, 0.2, 0.3, 0.7, *LIMITS_Y)
    assert isinstance(tr.sample(0.1)[0], float)
    t = np.linspace(-1, tr.duration + 1, 24).reshape(4, 6)
    x, v, a, j = tr.sample(t)
    assert x.shape == v.shape == a.shape == j.shape == (4, 6)
    assert tr.sample(-1.0)[:3] == (0.1, 0.2, 0.3)
    assert tr.sample(tr.duration + 5.0)[1:] == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"v0": 1.5}, r"initial velocity v0 = 1\.5 m/s exceeds the velocity limit v_max = 1\.0"),
        ({"v0": -1.1}, "velocity limit v_max"),
        ({"a0": 8.0}, r"initial acceleration a0 = 8\.0 .* acceleration limit a_max = 7\.898"),
        ({"v_max": 0.0}, r"v_max must be a positive finite number \[m/s\], got 0\.0"),
        ({"a_max": -1.0}, "a_max must be a positive"),
        ({"j_max": float("inf")}, "j_max must be a positive"),
        ({"x_target": float("nan")}, "x_target must be finite"),
        ({"x0": float("inf")}, "x0 must be finite"),
    ],
)
def test_bad_inputs_raise(kwargs, match):
    args = {"x0": 0.0, "v0": 0.0, "a0": 0.0, "x_target": 1.0, "v_max": 1.0, "a_max": 7.898,
            "j_max": 394.9} | kwargs
    with pytest.raises(ValueError, match=match):
        plan(**args)


def test_kernel_status_codes():
    js, ts = np.empty(7), np.empty(7)
    assert plan_kernel(0, 2.0, 0, 1, 1.0, 1.0, 1.0, js, ts) == ERR_VELOCITY
    assert plan_kernel(0, 0, -2.0, 1, 1.0, 1.0, 1.0, js, ts) == ERR_ACCELERATION
    assert plan_kernel(0, 0, 0, 1, 1.0, 0.0, 1.0, js, ts) == ERR_LIMITS
    assert plan_kernel(0, 0, 0, np.nan, 1.0, 1.0, 1.0, js, ts) == ERR_NOT_FINITE
    assert plan_kernel(0, 0, 0, 1, 1.0, 1.0, 1.0, np.empty(6), ts) == ERR_BUFFER
    # round-off above a limit (a state sampled from a previous trajectory) is accepted
    assert plan_kernel(0, 1.0 + 1e-13, 0, 1, 1.0, 1.0, 1.0, js, ts) == OK


def test_kernels_are_callable_from_compiled_code():
    """The contract of the control loop: plan and sample inside an njit function."""
    from numba import njit

    @njit
    def track(x0, targets, v_max, a_max, j_max, dt, steps):
        jerks = np.zeros(7)
        durations = np.zeros(7)
        x, v, a = x0, 0.0, 0.0
        status = 0
        for k in range(steps):
            if k % 100 == 0:  # re-plan every 100 steps from the current state (4.2.2)
                status = plan_kernel(x, v, a, targets[k // 100], v_max, a_max, j_max,
                                     jerks, durations)
                if status != OK:
                    return x, v, a, status
            x, v, a, _ = sample_kernel(x, v, a, jerks, durations, dt)
            # and re-plan from the sampled state every step: the same trajectory (Bellman)
            status = plan_kernel(x, v, a, targets[k // 100], v_max, a_max, j_max,
                                 jerks, durations)
        return x, v, a, status

    targets = np.array([0.5, -0.2, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3])
    x, v, a, status = track(0.0, targets, *LIMITS_X, 1e-3, 800)
    assert status == OK
    assert abs(x - 0.3) < 1e-9 and abs(v) < 1e-9 and abs(a) < 1e-9
