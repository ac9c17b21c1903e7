"""The sine-square generator (A.1) and the discretised online generator (A.2).

Independent references: the bang-bang generator's optimality (every sine-square trajectory
is jerk-, acceleration- and velocity-feasible, so it cannot be faster than the time-optimal
one); the closed form (A.10)-(A.13) against the general planner from rest; exact numerical
differentiation for C3 continuity; and, for the online generator, the offline trajectory.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

from linesim.motion import (
    SineSquareTrajectory,
    online_run,
    online_step,
    plan,
    sine_square_p2p,
    sine_square_p2p_duration,
    sine_square_p2p_phases,
    sine_square_plan,
)
from linesim.motion.p2p import p2p_phases

N_CASES = int(os.environ.get("LINESIM_TEST_CASES", "1500"))
LIMITS_FIG = (1.5, 2.0, 10.0)  # Figure A.1 / 3.10
LIMITS_311 = (3.0, 4.0, 15.0)  # Figure 3.11
LIMIT_RTOL = 1e-9


# --- sine-square --------------------------------------------------------------------------


def test_sine_p2p_cases_closed_form():
    v, a, j = LIMITS_FIG
    # Case 3 (A.13a): a_M00 = (2 d)^(1/3) (j / pi)^(2/3), T = 2 T_j = 2 pi a_M00 / j
    d = 1e-4
    a00 = (2 * d) ** (1 / 3) * (j / math.pi) ** (2 / 3)
    assert sine_square_p2p_duration(d, v, a, j) == pytest.approx(2 * math.pi * a00 / j)
    # cruise: T = d / v + v / a + T_j / 2 with T_j = pi a / j (A.10)
    assert sine_square_p2p_duration(5.0, v, a, j) == pytest.approx(5 / v + v / a + math.pi * a
                                                                   / (2 * j))
    # Case 1 (A.11): v_max before a_max
    a0 = math.sqrt(2 * j * 0.1 / math.pi)
    assert sine_square_p2p_duration(5.0, 0.1, a, j) == pytest.approx(5 / 0.1 + math.pi * a0 / j)


def test_sine_p2p_is_bang_bang_with_mean_jerk():
    """(A.10)-(A.13) are Algorithm 5 with j_max replaced by the mean jerk 2 j_max / pi of a
    half-sine phase: an algebraic identity, checked on all three cases."""
    v, a, j = LIMITS_FIG
    d = np.concatenate([np.geomspace(1e-7, 10, 400)])
    got = sine_square_p2p_phases(d, v, a, j)
    ref = p2p_phases(d, v, a, 2 * j / math.pi)
    for g, r in zip(got, ref, strict=True):
        np.testing.assert_allclose(g, r, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("limits", [LIMITS_FIG, LIMITS_311, (1.0, 7.898, 394.9)])
def test_sine_plan_from_rest_equals_closed_form(limits):
    rng = np.random.default_rng(5)
    for d in np.concatenate([10 ** rng.uniform(-6, 0.7, 60), -(10 ** rng.uniform(-6, 0.7, 60))]):
        closed = sine_square_p2p(0.3, 0.3 + d, *limits)
        general = sine_square_plan(0.3, 0.0, 0.0, 0.3 + d, *limits)
        assert general.duration == pytest.approx(closed.duration, rel=1e-12, abs=1e-12)
        t = np.linspace(0, closed.duration, 101)
        np.testing.assert_allclose(general.sample(t)[0], closed.sample(t)[0], atol=1e-9)


@st.composite
def problems(draw):
    v_max = draw(st.floats(0.05, 5.0))
    a_max = draw(st.floats(0.2, 20.0))
    j_max = a_max * draw(st.floats(0.5, 300.0))
    fv = draw(st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0])))
    fa = draw(st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0])))
    x0 = draw(st.floats(-3.0, 3.0))
    mag = draw(st.one_of(st.just(0.0), st.floats(-6.0, 0.6).map(lambda e: 10.0**e)))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    return x0, fv * v_max, fa * a_max, x0 + sign * mag, v_max, a_max, j_max


@given(problems())
# an initial acceleration whose half-sine brake must pass v_max, the peak between the
# uniform samples (found by hypothesis): not comparable with the bang-bang motion
@example((0.0, 0.0, -7.0, -3.1622776601683795, 0.05078125, 7.0, 546.0))
def test_sine_square_properties(problem):
    x0, v0, a0, xt, v_max, a_max, j_max = problem
    tr = sine_square_plan(*problem)
    # every phase sampled densely too: a velocity peak inside a short phase (the brake of
    # an initial acceleration) falls between the uniform samples of a long move
    b = tr.boundaries
    phases = [np.linspace(b[i], b[i + 1], 65) for i in range(len(b) - 1)]
    t = np.concatenate([np.linspace(0, tr.duration, 2001), b, *phases])
    x, v, a, j = tr.sample(t)
    # ends at the target at rest (1e-9 m, plus 1e-11 per metre travelled: round-off of the
    # trigonometric phase integrals on the long brake moves that extreme states need)
    path = np.sum(np.abs(v[:2001])) * tr.duration / 2000
    xe, ve, ae, je_ = tr.sample(tr.duration + 1.0)
    assert abs(xe - xt) <= 1e-9 + 1e-11 * path and ve == 0 and ae == 0 and je_ == 0
    assert np.max(np.abs(a)) <= a_max * (1 + LIMIT_RTOL)
    assert np.max(np.abs(j)) <= j_max * (1 + LIMIT_RTOL)
    je = 2 * j_max / math.pi
    no_brake = abs(v0 + a0 * abs(a0) / (2 * je)) <= v_max
    if no_brake and a0 == 0:
        assert np.max(np.abs(v)) <= v_max * (1 + LIMIT_RTOL)
    elif no_brake:
        # A half-sine phase that reverses a0 crosses a = 0 later than the mean jerk
        # predicts, so the velocity may pass v_max by up to |a0| times that phase's length
        # (a property of A.1's construction, see sinesquare module docstring).
        assert np.max(np.abs(v)) <= v_max * (1 + LIMIT_RTOL) + abs(a0) * (abs(a0) + a_max) / je
    if no_brake and np.max(np.abs(v)) <= v_max * (1 + LIMIT_RTOL):
        # feasible for the bang-bang problem, so not faster than the time-optimal motion.
        # Without no_brake the motion must pass v_max: the fastest ramp of a0 to zero, a
        # half-sine jerk phase of peak j_max, changes the velocity by a0 |a0| / (2 je)
        # exactly, while the bang-bang motion's ramp (a0 |a0| / (2 j_max)) may stay within
        assert tr.duration >= plan(*problem).duration - 1e-9
    # C3: the jerk is continuous (zero at every phase boundary, as is the initial jerk)
    b = tr.boundaries[1:-1]
    _, _, _, jb = tr.sample(b)
    assert np.all(np.abs(jb) <= j_max * 1e-6)


def test_sine_square_is_c3_by_finite_differences():
    tr = sine_square_plan(0.0, 0.4, -1.0, 1.2, *LIMITS_FIG)
    t = np.linspace(0, tr.duration, 200001)
    x, v, a, j = tr.sample(t)
    h = t[1] - t[0]
    # derivatives of the samples agree with the evaluated derivatives everywhere
    inner = slice(1, -1)  # np.gradient is one-sided (first order) at the ends
    np.testing.assert_allclose(np.gradient(x, h)[inner], v[inner], atol=1e-6)
    np.testing.assert_allclose(np.gradient(v, h)[inner], a[inner], atol=1e-5)
    np.testing.assert_allclose(np.gradient(a, h)[inner], j[inner], atol=1e-3)
    assert np.max(np.abs(np.diff(j))) <= LIMITS_FIG[2] * math.pi / (tr.durations[
        tr.durations > 0].min()) * h * 1.01  # no jump in the jerk


def test_sine_square_bad_inputs():
    with pytest.raises(ValueError, match="velocity limit v_max"):
        sine_square_plan(0, 2.0, 0, 1, *LIMITS_FIG)
    with pytest.raises(ValueError, match="j_max must be a positive"):
        sine_square_p2p(0, 1, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="equal length"):
        SineSquareTrajectory(0, 0, 0, np.zeros(9), np.zeros(9))


# --- online generator -----------------------------------------------------------------------


def _settle_time(res, target, band):
    out = np.nonzero(np.abs(res.x - target) > band)[0]
    return res.t[out[-1] + 1] if out.size else 0.0


@pytest.mark.parametrize("d", [5.0, -5.0, 0.3, -0.02, 1e-3])
def test_online_converges_to_offline_as_sampling_shrinks(d):
    """The online generator is the discretisation of the same time-optimal law (3.3.3):
    as t_s -> 0 it follows the offline trajectory ever closer, and at 1 ms it is already
    within millimetres and settles (to 2 mm) within 0.1 s of the offline end."""
    off = plan(0.0, 0.0, 0.0, d, *LIMITS_311)
    dev = {}
    for t_s in (1e-3, 1e-4, 1e-5):
        res = online_run(np.full(int((off.duration + 0.5) / t_s), d), t_s, *LIMITS_311)
        dev[t_s] = np.max(np.abs(res.x - off.sample(res.t)[0]))
        assert abs(res.x[-1] - d) <= 1e-5
        if t_s == 1e-3:
            band = 1e-3 * abs(d) + 2e-3
            assert _settle_time(res, d, band) <= off.duration + 0.1
    # switching only at sample instants shifts the motion by up to a sample: v_max t_s
    v_max = LIMITS_311[0]
    assert dev[1e-3] <= 2 * v_max * 1e-3
    assert dev[1e-5] <= 2 * v_max * 1e-5
    assert dev[1e-5] <= dev[1e-3] / 20


def test_online_respects_bounds_up_to_one_sample():
    v, a, j = LIMITS_311
    for t_s in (1e-3, 5e-3):
        res = online_run(np.full(int(4 / t_s), 5.0), t_s, v, a, j)
        assert np.all(np.abs(res.j) <= j)
        assert np.max(np.abs(res.a)) <= a + j * t_s * (1 + 1e-9)
        assert np.max(np.abs(res.v)) <= v + 2 * a * t_s


def test_online_asymmetric_bounds():
    res_up = online_run(np.full(8000, 6.0), 1e-3, 2.0, 4.0, 15.0, v_min=-1.0, a_min=-1.5)
    res_dn = online_run(np.full(8000, -6.0), 1e-3, 2.0, 4.0, 15.0, v_min=-1.0, a_min=-1.5)
    assert res_up.v.max() == pytest.approx(2.0, abs=0.01)
    assert res_dn.v.min() == pytest.approx(-1.0, abs=0.01)
    # accelerating upwards uses a_max, braking from upwards uses a_min, and vice versa
    assert res_up.a.max() == pytest.approx(4.0, abs=0.02)
    assert res_up.a.min() == pytest.approx(-1.5, abs=0.02)
    assert res_dn.a.min() == pytest.approx(-1.5, abs=0.02)
    # braking from -1 m/s: a_max = 4 is not reached, the peak is sqrt(j |v_min|) (3.42)
    assert res_dn.a.max() == pytest.approx(math.sqrt(15.0 * 1.0), abs=0.03)
    assert abs(res_up.x[-1] - 6.0) < 1e-5 and abs(res_dn.x[-1] + 6.0) < 1e-5


def test_online_mirror_symmetry():
    a = online_run(np.full(3000, 2.5), 5e-3, *LIMITS_311)
    b = online_run(np.full(3000, -2.5), 5e-3, *LIMITS_311)
    np.testing.assert_allclose(a.x, -b.x, atol=1e-12)
    np.testing.assert_allclose(a.j, -b.j)


def test_online_5ms_chatters_more_than_1ms():
    """3.3.3: with 5 ms sampling the acceleration chatters and the velocity overshoots."""
    v, a, j = LIMITS_311
    r5 = online_run(np.full(int(4 / 5e-3), 5.0), 5e-3, v, a, j)
    r1 = online_run(np.full(4000, 5.0), 1e-3, v, a, j)
    assert r5.v.max() - v > r1.v.max() - v > 0
    switches = np.count_nonzero(np.diff(np.sign(r5.j)))
    assert switches > 7  # more than the seven phases of the continuous-time profile


def test_online_step_matches_run():
    res = online_run(np.full(50, 1.0), 1e-3, *LIMITS_311)
    x, v, a = 0.0, 0.0, 0.0
    j = res.j[0]
    for k in range(1, 50):
        x, v, a, j = online_step(x, v, a, j, 1.0, 0.0, 0.0, -3.0, 3.0, -4.0, 4.0, 15.0, 1e-3)
        assert (x, v, a, j) == (res.x[k], res.v[k], res.a[k], res.j[k])


def test_online_bad_inputs():
    with pytest.raises(ValueError, match="t_s must be a positive"):
        online_run([1.0], 0.0, *LIMITS_311)
    with pytest.raises(ValueError, match="-v_min must be a positive"):
        online_run([1.0], 1e-3, *LIMITS_311, v_min=0.5)
    with pytest.raises(ValueError, match="x_d must be"):
        online_run([np.nan], 1e-3, *LIMITS_311)


@given(st.floats(-8, 8), st.floats(0.5, 4), st.floats(1, 6), st.floats(5, 50))
def test_online_converges(d, v, a, j):
    assume(abs(d) > 1e-3)
    off = plan(0.0, 0.0, 0.0, d, v, a, j)
    res = online_run(np.full(int((off.duration + 1.5) / 1e-3), d), 1e-3, v, a, j)
    assert abs(res.x[-1] - d) <= 1e-4
