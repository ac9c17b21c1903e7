"""Cost matrix (3.5): against the scalar generator, symmetry, triangle inequality."""

import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from linesim.config import AxisLimits, RobotLimits
from linesim.motion import p2p_duration_scalar
from linesim.optimize import cost_matrix, pair_costs, path_cost
from linesim.optimize.costs import COSTS, arc_cost, limits_array

CASES = int(os.environ.get("LINESIM_TEST_CASES", "20"))
coords = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
points = st.lists(st.tuples(coords, coords), min_size=3, max_size=8)


def _reference(xy, limits):
    """Element by element with the compiled scalar generator, an independent route."""
    n = len(xy)
    c = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            tx = p2p_duration_scalar(abs(xy[i][0] - xy[j][0]), *limits.x.as_tuple())
            ty = p2p_duration_scalar(abs(xy[i][1] - xy[j][1]), *limits.y.as_tuple())
            c[i, j] = max(tx, ty)
    return c


@given(points)
def test_time_matrix_equals_elementwise_max_of_axis_times(xy):
    limits = RobotLimits()
    np.testing.assert_allclose(
        cost_matrix(xy, "time", limits), _reference(xy, limits), rtol=1e-12, atol=1e-15
    )


@given(points)
def test_time_costs_symmetric_zero_diagonal_triangle(xy):
    c = cost_matrix(xy, "time")
    assert np.all(np.diag(c) == 0.0)
    np.testing.assert_array_equal(c, c.T)
    # c_ik <= c_ij + c_jk for all i, j, k: a move can be split into two rest-to-rest moves
    lhs = c[:, None, :]
    rhs = c[:, :, None] + c[None, :, :]
    assert np.all(lhs <= rhs + 1e-12)


@given(points)
def test_euclid_is_distance(xy):
    a = np.asarray(xy)
    ref = np.sqrt(((a[:, None, :] - a[None, :, :]) ** 2).sum(-1))
    np.testing.assert_allclose(cost_matrix(a, "euclid"), ref, rtol=1e-12, atol=1e-15)


def test_time_cost_is_slower_axis_and_uses_limits():
    slow_y = RobotLimits(y=AxisLimits(v_max=0.1, a_max=1.0, j_max=10.0))
    c = cost_matrix([[0.0, 0.0], [0.0, 0.3]], "time", slow_y)
    assert c[0, 1] == pytest.approx(p2p_duration_scalar(0.3, 0.1, 1.0, 10.0))
    assert c[0, 1] > cost_matrix([[0.0, 0.0], [0.0, 0.3]], "time")[0, 1]


def test_y_free_node_costs_only_its_x_move():
    xy = np.array([[0.0, 0.0], [0.2, 0.4], [0.5, 0.1]])
    c = cost_matrix(xy, "time", y_free=[False, True, False])
    assert c[0, 1] == pytest.approx(p2p_duration_scalar(0.2, 1.0, 7.898, 394.9))
    full = cost_matrix(xy, "time")
    assert c[0, 2] == full[0, 2]


def test_kernel_arc_cost_matches_matrix():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 2, (CASES, 2))
    lim = limits_array(None)
    for kind, code in COSTS.items():
        c = cost_matrix(xy, kind)
        for i in range(len(xy)):
            for j in range(len(xy)):
                assert arc_cost(xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1], False, code, lim) == (
                    pytest.approx(c[i, j], rel=1e-12, abs=1e-15)
                )


def test_pair_costs_and_path_cost_agree_with_matrix():
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 2, (12, 2))
    order = rng.permutation(12)
    c = cost_matrix(xy)
    j = pair_costs(xy[order[:-1]], xy[order[1:]]).sum()
    assert path_cost(c, order) == pytest.approx(j, rel=1e-12)


def test_bad_inputs_name_the_quantity():
    with pytest.raises(
        ValueError, match=r"cost must be one of \['euclid', 'time'\], got 'manhattan'"
    ):
        cost_matrix([[0, 0], [1, 1]], "manhattan")
    with pytest.raises(ValueError, match=r"xy must be an \(n, 2\) array .* got shape \(3,\)"):
        cost_matrix([0, 1, 2])
    with pytest.raises(ValueError, match="xy must be finite"):
        cost_matrix([[0, np.nan], [1, 1]])
    with pytest.raises(ValueError, match=r"y_free must have shape \(2,\), got \(3,\)"):
        cost_matrix([[0, 0], [1, 1]], y_free=[True, False, True])
