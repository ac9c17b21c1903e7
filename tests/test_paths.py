"""Path planning (3.2): validity, reported costs, optimality against Held-Karp, anytime."""

import itertools
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from linesim.config import AntColonyConfig, LocalSearchConfig, PathConfig, RecedingHorizonConfig
from linesim.config.path import THESIS_H_I, THESIS_H_O
from linesim.optimize import METHODS, cost_matrix, path_cost, plan_path, register_method
from linesim.optimize.paths import _kernels as K

CASES = int(os.environ.get("LINESIM_TEST_CASES", "20"))
BUILTIN = ["l2r", "nn", "aco", "ls", "lsrh"]


def held_karp(C: np.ndarray, s: int, e: int) -> float:
    """Exact minimum-cost Hamiltonian path s -> e by dynamic programming over subsets."""
    n = len(C)
    inner = [v for v in range(n) if v not in (s, e)]
    m = len(inner)
    if m == 0:
        return float(C[s, e])
    full = (1 << m) - 1
    dp = np.full((1 << m, m), np.inf)
    for k, v in enumerate(inner):
        dp[1 << k, k] = C[s, v]
    for mask in range(1, 1 << m):
        for k in range(m):
            if not mask & (1 << k) or not np.isfinite(dp[mask, k]):
                continue
            for q in range(m):
                if mask & (1 << q):
                    continue
                nm = mask | (1 << q)
                val = dp[mask, k] + C[inner[k], inner[q]]
                if val < dp[nm, q]:
                    dp[nm, q] = val
    return float(min(dp[full, k] + C[inner[k], e] for k in range(m)))


def brute_force(C, s, e):
    inner = [v for v in range(len(C)) if v not in (s, e)]
    return min(path_cost(C, (s, *p, e)) for p in itertools.permutations(inner))


def instances(count, n_lo, n_hi, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(n_lo, n_hi + 1))
        length = rng.uniform(0.3, 3.0)
        yield np.column_stack([rng.uniform(0, length, n), rng.uniform(0, 0.5, n)])


def _ends(xy):
    key = np.lexsort((np.arange(len(xy)), xy[:, 1], xy[:, 0]))
    return key[0], key[-1]


def test_held_karp_agrees_with_brute_force():
    for xy in instances(CASES, 3, 7, seed=11):
        C = cost_matrix(xy, "time")
        s, e = _ends(xy)
        assert held_karp(C, s, e) == pytest.approx(brute_force(C, s, e), rel=1e-12)


@pytest.mark.parametrize("cost", ["time", "euclid"])
@pytest.mark.parametrize("method", BUILTIN)
def test_valid_permutation_fixed_ends_and_reported_cost(method, cost):
    for xy in instances(CASES, 2, 60, seed=1):
        res = plan_path(xy, method, cost, rng=np.random.default_rng(5))
        s, e = _ends(xy)
        assert sorted(res.order.tolist()) == list(range(len(xy)))
        assert res.order[0] == s and res.order[-1] == e
        assert res.cost == pytest.approx(path_cost(cost_matrix(xy, cost), res.order), rel=1e-12)
        assert res.method == method and res.cost_kind == cost and res.computing_time >= 0


@pytest.mark.parametrize("cost", ["time", "euclid"])
def test_improving_methods_never_worse_than_start_solutions(cost):
    for xy in instances(CASES, 4, 50, seed=2):
        j = {m: plan_path(xy, m, cost, rng=np.random.default_rng(0)).cost for m in BUILTIN}
        tol = 1e-12 * j["l2r"]
        assert j["lsrh"] <= j["l2r"] + tol  # starts from l2r and only improves
        assert j["ls"] <= min(j["l2r"], j["nn"]) + tol
        assert j["aco"] <= min(j["l2r"], j["nn"]) + tol  # elitist ant starts from the better


def test_l2r_is_sorted_by_x_and_nn_is_greedy():
    for xy in instances(CASES, 3, 30, seed=3):
        order = plan_path(xy, "l2r").order
        assert np.all(np.diff(xy[order, 0]) >= 0)  # (3.8)
        C = cost_matrix(xy, "time")
        s, e = _ends(xy)
        p = plan_path(xy, "nn").order
        left = set(range(len(xy))) - {s, e}
        cur = s
        for v in p[1:-1]:  # (3.9): the next node is a cheapest unvisited one
            assert C[cur, v] == min(C[cur, u] for u in left)
            left.remove(v)
            cur = v


def _three_optimal(C, p):
    """No 2- or pure 3-exchange of the kernel's neighbourhood improves p (brute force)."""
    j0 = path_cost(C, p)
    m = len(p)
    for i, j in itertools.combinations(range(m - 1), 2):
        q = p[: i + 1] + p[i + 1 : j + 1][::-1] + p[j + 1 :]
        if path_cost(C, q) < j0 * (1 - 1e-9):
            return False
        for k in range(j + 1, m - 1):
            A, B, Cs, D = p[: i + 1], p[i + 1 : j + 1], p[j + 1 : k + 1], p[k + 1 :]
            for q in (
                A + Cs + B + D,
                A + Cs + B[::-1] + D,
                A + Cs[::-1] + B + D,
                A + B[::-1] + Cs[::-1] + D,
            ):
                if path_cost(C, q) < j0 * (1 - 1e-9):
                    return False
    return True


def test_local_search_kernel_reaches_a_three_optimal_path():
    for xy in instances(CASES, 4, 14, seed=4):
        C = cost_matrix(xy, "euclid")
        s, e = _ends(xy)
        p = np.array([s, *[v for v in range(len(xy)) if v not in (s, e)], e], dtype=np.int64)
        status, _ = K.local_search(C, p, 10_000, np.array([7], np.uint64), np.inf)
        assert status == K.CONVERGED
        assert sorted(p.tolist()) == list(range(len(xy))) and p[0] == s and p[-1] == e
        assert _three_optimal(C, p.tolist())


def _hit_rate(method, config, count, seed):
    hits = total = 0
    for xy in instances(count, 4, 10, seed=seed):
        for cost in ("time", "euclid"):
            C = cost_matrix(xy, cost)
            opt = held_karp(C, *_ends(xy))
            res = plan_path(xy, method, cost, config=config, rng=np.random.default_rng(total))
            assert res.cost >= opt * (1 - 1e-12)  # nothing beats the exact optimum
            hits += res.cost <= opt * (1 + 1e-9)
            total += 1
    return hits / total


def test_lsrh_reaches_the_exact_optimum_on_small_instances():
    # One window covers n <= h_o + 2 nodes; kicked restarts make the window search reach
    # the optimum; the thesis's plain LSRH (restarts=0) is checked for its hit rate below.
    cfg = PathConfig(lsrh=RecedingHorizonConfig(restarts=20))
    assert _hit_rate("lsrh", cfg, CASES, seed=21) == 1.0


def test_aco_reaches_the_exact_optimum_with_enough_ants():
    # 3.2.1: the probability of finding the optimum tends to 1 with more ants / slower
    # evaporation; Table 3.1's beta = 5 and elitist ant are kept.
    cfg = PathConfig(aco=AntColonyConfig(ants=200, rho=0.01))
    assert _hit_rate("aco", cfg, CASES, seed=22) == 1.0


@pytest.mark.parametrize(("method", "rate"), [("lsrh", 0.95), ("ls", 0.95), ("aco", 0.8)])
def test_thesis_defaults_find_the_optimum_on_most_small_instances(method, rate):
    # Measured on 400 instances: lsrh 99 %, ls 99.8 %, aco 93 % (Table 3.1 converges fast).
    assert _hit_rate(method, PathConfig(), max(CASES, 30), seed=23) >= rate


def test_same_seed_same_path_different_seed_may_differ():
    xy = next(instances(1, 120, 120, seed=5))
    for method in ("aco", "ls", "lsrh"):
        cfg = PathConfig(aco=AntColonyConfig(iterations=3))
        a = plan_path(xy, method, config=cfg, rng=np.random.default_rng(9)).order
        b = plan_path(xy, method, config=cfg, rng=np.random.default_rng(9)).order
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("method", "n"), [("aco", 300), ("ls", 800), ("lsrh", 3000)])
def test_time_budget_returns_best_so_far(method, n):
    rng = np.random.default_rng(6)
    xy = np.column_stack([rng.uniform(0, n / 20, n), rng.uniform(0, 0.5, n)])
    plan_path(xy[:30], method, time_budget=1.0)  # compile outside the budget
    budget = 0.02 if method != "lsrh" else 0.002
    res = plan_path(xy, method, "euclid", time_budget=budget, rng=np.random.default_rng(1))
    assert res.status == "time_budget"
    assert sorted(res.order.tolist()) == list(range(n))
    # generous slack: the budget is checked once per ant / LS iteration (no timing test)
    assert res.computing_time < budget + 1.0
    assert res.cost <= plan_path(xy, "l2r", "euclid").cost * (1 + 1e-12)


def test_explicit_start_and_end():
    for xy in instances(CASES, 4, 20, seed=7):
        for method in BUILTIN:
            res = plan_path(xy, method, start=1, end=2)
            assert res.order[0] == 1 and res.order[-1] == 2
            assert sorted(res.order.tolist()) == list(range(len(xy)))


def test_clusters_are_visited_consecutively_and_cost_is_of_the_full_path():
    rng = np.random.default_rng(8)
    for _ in range(CASES):
        k = int(rng.integers(3, 12))
        centres = np.column_stack([rng.uniform(0, 2, k), rng.uniform(0.05, 0.45, k)])
        sizes = rng.integers(1, 10, k)  # up to 9 patches: exact and LS expansion
        xy = np.vstack(
            [c + rng.normal(0, 0.01, (s, 2)) for c, s in zip(centres, sizes, strict=True)]
        )
        labels = np.repeat(np.arange(k), sizes)
        for method in BUILTIN:
            res = plan_path(xy, method, clusters=labels, rng=np.random.default_rng(0))
            s, e = _ends(xy)
            o = res.order
            assert sorted(o.tolist()) == list(range(len(xy))) and o[0] == s and o[-1] == e
            runs = [labels[o[0]]] + [
                labels[b] for a, b in zip(o[:-1], o[1:], strict=True) if labels[a] != labels[b]
            ]
            split = {labels[s]} if labels[s] == labels[e] else set()
            assert len(runs) - len(set(runs)) <= len(split) * sizes.max()
            if not split:
                assert len(runs) == len(set(runs))  # each cluster is one run
            assert res.cost == pytest.approx(path_cost(cost_matrix(xy), o), rel=1e-12)


def test_cluster_expansion_orders_a_cluster_optimally_between_its_neighbours():
    # two single nodes around one cluster of 5 patches: the expansion is exact
    rng = np.random.default_rng(10)
    for _ in range(CASES):
        xy = np.vstack([[0.0, 0.2], rng.uniform([0.4, 0.0], [0.6, 0.5], (5, 2)), [1.0, 0.3]])
        labels = [0, 1, 1, 1, 1, 1, 2]
        res = plan_path(xy, "lsrh", clusters=labels)
        C = cost_matrix(xy)
        assert res.cost == pytest.approx(brute_force(C, 0, 6), rel=1e-12)


def test_registry_and_protocol():
    def backwards(problem, config, rng):
        inner = [v for v in range(problem.n) if v not in (problem.start, problem.end)]
        return np.array([problem.start, *inner[::-1], problem.end]), "complete"

    register_method("test_backwards", backwards)
    try:
        with pytest.raises(ValueError, match="'test_backwards' is already registered"):
            register_method("test_backwards", backwards)
        res = plan_path(np.array([[0, 0], [1, 0], [2, 0], [3, 0]]), "test_backwards")
        assert res.order.tolist() == [0, 2, 1, 3]
    finally:
        METHODS.pop("test_backwards")


def test_bad_arguments_name_the_quantity():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    with pytest.raises(ValueError, match=r"path method must be one of .* got 'tabu'"):
        plan_path(xy, "tabu")
    with pytest.raises(
        ValueError, match="time_budget must be a positive number of seconds, got -1"
    ):
        plan_path(xy, time_budget=-1)
    with pytest.raises(ValueError, match="start and end node must differ for n=3 nodes, got 1"):
        plan_path(xy, start=1, end=1)
    with pytest.raises(ValueError, match=r"end node must be in \[0, 2\], got 5"):
        plan_path(xy, end=5)
    with pytest.raises(ValueError, match=r"clusters must give one label per node, shape \(3,\)"):
        plan_path(xy, clusters=[0, 1])


def test_config_checks_its_ranges():
    with pytest.raises(ValidationError, match="h_i=20 must be smaller than the optimisation"):
        RecedingHorizonConfig(h_o=20, h_i=20)
    with pytest.raises(ValidationError, match="rho"):
        AntColonyConfig(rho=1.5)
    with pytest.raises(ValidationError, match="iterations_per_node"):
        LocalSearchConfig(iterations_per_node=0)
    with pytest.raises(ValidationError, match="cost"):
        PathConfig(cost="manhattan")
    d = AntColonyConfig()
    assert (d.alpha, d.beta, d.rho, d.ants, d.iterations, d.elitist_weight) == (
        1,
        5,
        0.2,
        None,
        70,
        1.0,
    )
    # h_o, h_i: 30, 8 instead of the thesis's 20, 4 (documented at RecedingHorizonConfig)
    assert (RecedingHorizonConfig().h_o, RecedingHorizonConfig().h_i) == (30, 8)
    assert (THESIS_H_O, THESIS_H_I) == (20, 4)


def test_lsrh_on_travel_times_is_near_lkh():
    # LKH-3 (elkai) is the oracle; the benchmark holds the 2 % target on 1000 nodes
    # (Example B), this a 400-node strip of the same density: the default horizon is
    # within 2.5 %, and not worse than the thesis's horizons (20, 4) by more than rounding.
    from lkh_oracle import lkh_open_path

    rng = np.random.default_rng(41)
    xy = np.column_stack([rng.uniform(0, 20.0, 400), rng.uniform(0, 0.5, 400)])
    C = cost_matrix(xy, "time")
    base = plan_path(xy, "l2r", "time")
    ref, _ = lkh_open_path(C, int(base.order[0]), int(base.order[-1]), base.cost, runs=1)
    j_lkh = path_cost(C, ref)
    j = plan_path(xy, "lsrh", "time", rng=np.random.default_rng(0)).cost
    j20 = plan_path(xy, "lsrh", "time", rng=np.random.default_rng(0),
                    config=PathConfig(lsrh=RecedingHorizonConfig(h_o=THESIS_H_O,
                                                                 h_i=THESIS_H_I))).cost
    assert j <= 1.025 * j_lkh
    assert j <= j20 * (1 + 1e-3)


def test_warm_up_runs_every_builtin_method():
    from linesim.optimize.paths import warm_up

    assert warm_up() >= 0.0


_grid = st.sampled_from([0.0, 0.1, 0.25, 0.5, 1.0, 1.7])  # coarse: coincident nodes, ties
_xy = st.lists(st.tuples(_grid, _grid), min_size=1, max_size=12)


@settings(max_examples=60)
@given(_xy, st.sampled_from(BUILTIN), st.sampled_from(["time", "euclid"]))
def test_any_input_gives_a_valid_path_with_its_true_cost(pts, method, cost):
    xy = np.array(pts, dtype=float)
    res = plan_path(xy, method, cost, rng=np.random.default_rng(0))
    assert sorted(res.order.tolist()) == list(range(len(xy)))
    if len(xy) > 1:
        s, e = _ends(xy)
        assert res.order[0] == s and res.order[-1] == e
    assert res.cost == pytest.approx(
        path_cost(cost_matrix(xy, cost), res.order), rel=1e-12, abs=1e-15
    )


@settings(max_examples=60, deadline=None)
@given(labels=st.lists(st.integers(-3, 6), min_size=2, max_size=14), data=st.data())
def test_clusters_of_integer_labels_are_numpys_grouping(labels, data):
    # integer labels are grouped in Python; numpy's np.unique grouping (what float labels
    # take) is the reference: the same groups, in the same order, members ascending
    from linesim.optimize.paths.planner import _clusters

    n = len(labels)
    s = data.draw(st.integers(0, n - 1))
    e = data.draw(st.integers(0, n - 1).filter(lambda v: v != s))
    got = _clusters(np.array(labels, dtype=np.int64), n, s, e)
    want = _clusters(np.array(labels, dtype=np.float64), n, s, e)
    assert [g.tolist() for g in got] == [g.tolist() for g in want]
    assert all(g.dtype == np.intp for g in got)


@settings(max_examples=60, deadline=None)
@given(xy=st.lists(st.tuples(st.floats(0, 3), st.floats(0, 0.6)), min_size=2, max_size=12),
       data=st.data())
def test_left_to_right_is_the_ascending_x_order_between_the_ends(xy, data):
    # (3.8) against a plain sort: interior nodes by x, then y, then index
    from linesim.optimize.paths.methods import PathProblem, left_to_right

    pts = np.array(xy, dtype=np.float64)
    n = len(pts)
    s = data.draw(st.integers(0, n - 1))
    e = data.draw(st.integers(0, n - 1).filter(lambda v: v != s))
    inner = sorted((i for i in range(n) if i not in (s, e)),
                   key=lambda i: (pts[i, 0], pts[i, 1], i))
    got = left_to_right(PathProblem(pts, s, e))
    assert got.tolist() == [s, *inner, e] and got.dtype == np.int64
