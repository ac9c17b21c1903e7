"""The rest-to-rest generator (3.3.2.1, Algorithm 5) against an independent check.

The reference integrates the phase durations from ``p2p_phases`` exactly (piecewise
polynomials) and checks that the move ends at rest on the target within the limits;
the durations themselves are checked against textbook closed forms per case.
"""

import numpy as np
import pytest

from linesim.motion import p2p_duration, p2p_phases

LIMITS_X = (1.0, 7.898, 394.9)
LIMITS_Y = (0.5, 2.896, 144.8)


def _integrate(tj, ta, tv, j):
    """Exact end state of the 7-phase jerk sequence (+j, 0, -j, 0, -j, 0, +j)."""
    x = v = a = 0.0
    phases = [(tj / 2, j), (ta, 0), (tj / 2, -j), (tv, 0), (tj / 2, -j), (ta, 0), (tj / 2, j)]
    peak_v = peak_a = 0.0
    for T, jj in phases:
        x += v * T + a * T**2 / 2 + jj * T**3 / 6
        v += a * T + jj * T**2 / 2
        a += jj * T
        peak_v, peak_a = max(peak_v, abs(v)), max(peak_a, abs(a))
    return x, v, a, peak_v, peak_a


@pytest.mark.parametrize("limits", [LIMITS_X, LIMITS_Y, (1.5, 2.0, 10.0), (0.1, 5.0, 10.0)])
def test_phases_reach_target_at_rest_within_limits(limits):
    v_max, a_max, j_max = limits
    rng = np.random.default_rng(1)
    d = np.concatenate([rng.uniform(0, 3, 300), 10.0 ** rng.uniform(-7, 0, 300)])
    tj, ta, tv = p2p_phases(d, *limits)
    assert np.all(tj >= 0) and np.all(ta >= 0) and np.all(tv >= 0)
    for k in range(d.size):
        x, v, a, pv, pa = _integrate(tj[k], ta[k], tv[k], j_max)
        assert x == pytest.approx(d[k], rel=1e-9, abs=1e-12)
        assert abs(v) < 1e-9 and abs(a) < 1e-9
        assert pv <= v_max * (1 + 1e-9) and pa <= a_max * (1 + 1e-9)


def test_cases_closed_form():
    v, a, j = LIMITS_X
    # Case "cruise": T = d/v + v/a + a/j
    assert p2p_duration(2.0, v, a, j) == pytest.approx(2.0 / v + v / a + a / j)
    # Case 3 (no limit reached): d = 2 j (T/4)^3
    d = 1e-6
    assert p2p_duration(d, v, a, j) == pytest.approx(4 * (d / (2 * j)) ** (1 / 3))
    # Case 1 (v_max before a_max): a_peak = sqrt(j v), T = d/v + 2 sqrt(v/j)
    assert p2p_duration(1.0, 0.1, 5.0, 10.0) == pytest.approx(1.0 / 0.1 + 2 * np.sqrt(0.1 / 10))


def test_shapes_sign_and_zero():
    v, a, j = LIMITS_Y
    assert p2p_duration(0.0, v, a, j) == 0.0
    assert isinstance(p2p_duration(0.3, v, a, j), float)
    assert p2p_duration(-0.3, v, a, j) == p2p_duration(0.3, v, a, j)
    d = np.linspace(-1, 1, 24).reshape(2, 3, 4)
    out = p2p_duration(d, v, a, j)
    assert out.shape == d.shape
    np.testing.assert_array_equal(out, p2p_duration(-d, v, a, j))


def test_duration_monotone_and_continuous_across_cases():
    v, a, j = LIMITS_X
    d = np.linspace(1e-3, 0.5, 200001)  # spans all three cases of Algorithm 5
    t = p2p_duration(d, v, a, j)
    step = np.diff(t)
    assert np.all(step > 0)
    # no jump at the case boundaries: each step is bounded by the slope at 1 mm
    assert np.max(step) <= step[0] * 1.0001


@pytest.mark.parametrize("bad", [{"v_max": 0}, {"a_max": -1}, {"j_max": float("nan")}])
def test_bad_limits_name_the_limit(bad):
    kw = dict(v_max=1.0, a_max=1.0, j_max=1.0) | bad
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        p2p_duration(1.0, **kw)


def test_nan_distance_rejected():
    with pytest.raises(ValueError, match="distance"):
        p2p_duration(np.array([0.1, np.nan]), *LIMITS_X)
