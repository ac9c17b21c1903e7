"""Compiled kernels of the path-planning methods (3.2.2 - 3.2.4).

Private: the Python wrappers in :mod:`linesim.optimize.paths.methods` check the inputs and
turn the status codes into results.  Every kernel works on a path array ``p`` whose first
and last entries are the fixed start and end node (3.6c, 3.6d) and never moves them.

Randomness comes from a splitmix64 generator whose one-word state the caller seeds from a
numpy Generator, so a run is reproducible and no global state is touched.  The anytime
budget is an absolute ``time.perf_counter`` deadline, read through ``objmode`` (about 1 us)
once per Local Search iteration or ant.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit, objmode

from linesim.optimize.costs import arc_cost

# Status codes (STYLE practice 3: kernels return codes, wrappers raise / report).
CONVERGED = 0  # no improving exchange is left (3-optimal) / all iterations done
ITERATION_LIMIT = 1  # the iteration limit (I = 4n, Theta) was reached
TIME_BUDGET = 2  # the deadline passed; the best path so far is returned
STATUS = {CONVERGED: "converged", ITERATION_LIMIT: "iteration_limit", TIME_BUDGET: "time_budget"}

#: An exchange counts as an improvement only if it lowers the cost by more than this
#: relative amount of the removed arcs (guards against cycling on round-off).
IMPROVEMENT_RTOL = 1e-12
#: Heuristic values eta = 1 / c (3.11) use at least this fraction of the largest arc cost,
#: so that coincident nodes (c = 0) do not give infinite desirability.
ETA_FLOOR_REL = 1e-9

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True)
def _next_u64(state):
    state[0] = state[0] + _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def _uniform(state) -> float:
    """Uniform in [0, 1) with 53 random bits."""
    return float(_next_u64(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _randint(state, n: int) -> int:
    k = int(_uniform(state) * n)
    return k if k < n else n - 1


@njit(cache=True)
def _now() -> float:
    with objmode(t="float64"):
        t = time.perf_counter()
    return t


@njit(cache=True)
def _expired(deadline: float) -> bool:
    return deadline < np.inf and _now() > deadline


@njit(cache=True)
def nearest_neighbour(C, start: int, end: int):
    """(3.9): from ``start`` to the cheapest unvisited node, ``end`` last; ties: lowest index."""
    n = C.shape[0]
    p = np.empty(n, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    p[0] = start
    used[start] = True
    used[end] = True
    cur = start
    for h in range(1, n - 1):
        best = -1
        bc = np.inf
        for j in range(n):
            if not used[j] and C[cur, j] < bc:
                bc = C[cur, j]
                best = j
        p[h] = best
        used[best] = True
        cur = best
    p[n - 1] = end
    return p


@njit(cache=True)
def path_cost_kernel(C, p) -> float:
    s = 0.0
    for i in range(p.size - 1):
        s += C[p[i], p[i + 1]]
    return s


@njit(cache=True)
def _reverse(p, i: int, j: int) -> None:
    while i < j:
        t = p[i]
        p[i] = p[j]
        p[j] = t
        i += 1
        j -= 1


@njit(cache=True)
def _apply3(p, buf, i: int, j: int, k: int, move: int) -> None:
    """Reconnect B = p[i+1..j], C = p[j+1..k] (A B C D -> the move's order), in place."""
    nb = j - i
    nc = k - j
    w = 0
    if move == 1 or move == 2:  # A C B D, A C B' D
        for q in range(j + 1, k + 1):
            buf[w] = p[q]
            w += 1
        if move == 1:
            for q in range(i + 1, j + 1):
                buf[w] = p[q]
                w += 1
        else:
            for q in range(j, i, -1):
                buf[w] = p[q]
                w += 1
    elif move == 3:  # A C' B D
        for q in range(k, j, -1):
            buf[w] = p[q]
            w += 1
        for q in range(i + 1, j + 1):
            buf[w] = p[q]
            w += 1
    else:  # move 4: A B' C' D
        for q in range(j, i, -1):
            buf[w] = p[q]
            w += 1
        for q in range(k, j, -1):
            buf[w] = p[q]
            w += 1
    for q in range(nb + nc):
        p[i + 1 + q] = buf[q]


@njit(cache=True)
def local_search(C, p, max_iter: int, state, deadline: float):
    """3-exchange Local Search on the path ``p`` (3.2.4), in place; returns (status, iterations).

    One iteration scans the exchanges in a random cyclic order of the first removed arc and
    applies the first improving one (first improvement, "randomly performing 3-exchanges").
    The neighbourhood is every 2-exchange (a path inversion, Figure 3.5) and every pure
    3-exchange of the arcs (i, i+1), (j, j+1), (k, k+1): with A B C D the path cut there,
    A C B D and A C B' D, A C' B D (insertions of a segment, reversed or not) and A B' C' D.
    ``p[0]`` and ``p[-1]`` stay fixed.  Costs are assumed symmetric (3.2.2).
    """
    m = p.size
    if m <= 3:
        return CONVERGED, 0
    buf = np.empty(m, dtype=np.int64)
    ne = m - 1  # arcs; arc e joins positions e and e + 1
    it = 0
    while it < max_iter:
        if _expired(deadline):
            return TIME_BUDGET, it
        r = _randint(state, ne)
        move = 0
        mi = 0
        mj = 0
        mk = 0
        for ii in range(ne):
            i = (r + ii) % ne
            a = p[i]
            b = p[i + 1]
            cab = C[a, b]
            for j in range(i + 1, ne):
                c = p[j]
                d = p[j + 1]
                ccd = C[c, d]
                if j > i + 1:  # 2-exchange: invert p[i+1..j]
                    old = cab + ccd
                    if C[a, c] + C[b, d] - old < -IMPROVEMENT_RTOL * old:
                        move = 5
                        mi = i
                        mj = j
                        break
                for k in range(j + 1, ne):
                    e = p[k]
                    f = p[k + 1]
                    old = cab + ccd + C[e, f]
                    tol = -IMPROVEMENT_RTOL * old
                    cad = C[a, d]
                    ccf = C[c, f]
                    if cad + C[e, b] + ccf - old < tol:
                        move = 1
                    elif cad + C[e, c] + C[b, f] - old < tol:
                        move = 2
                    elif C[a, e] + C[d, b] + ccf - old < tol:
                        move = 3
                    elif C[a, c] + C[b, e] + C[d, f] - old < tol:
                        move = 4
                    if move != 0:
                        mi = i
                        mj = j
                        mk = k
                        break
                if move != 0:
                    break
            if move != 0:
                break
        if move == 0:
            return CONVERGED, it
        if move == 5:
            _reverse(p, mi + 1, mj)
        else:
            _apply3(p, buf, mi, mj, mk, move)
        it += 1
    return ITERATION_LIMIT, it


@njit(cache=True)
def _kick(src, dst, state) -> None:
    """Random 4-exchange A B C D E -> A D C B E of the interior (a "double bridge")."""
    m = src.size
    dst[:] = src
    inner = m - 2
    if inner < 4:
        for q in range(inner - 1, 0, -1):  # Fisher-Yates on positions 1..m-2
            r = _randint(state, q + 1)
            t = dst[1 + q]
            dst[1 + q] = dst[1 + r]
            dst[1 + r] = t
        return
    # cut points 1 <= c1 < c2 < c3 < c4 <= m - 1: B = [c1, c2), C = [c2, c3), D = [c3, c4)
    while True:
        c1 = 1 + _randint(state, inner)
        c2 = 1 + _randint(state, inner)
        c3 = 1 + _randint(state, inner)
        c4 = 1 + _randint(state, inner + 1)
        if c1 < c2 < c3 < c4:
            break
    w = c1
    for q in range(c3, c4):
        dst[w] = src[q]
        w += 1
    for q in range(c2, c3):
        dst[w] = src[q]
        w += 1
    for q in range(c1, c2):
        dst[w] = src[q]
        w += 1


@njit(cache=True)
def refine(C, p, max_iter: int, restarts: int, state, deadline: float):
    """:func:`local_search`, then ``restarts`` kicked restarts keeping the best (ILS).

    ``restarts = 0`` is the thesis's Local Search.  Returns (status, cost).
    """
    status, _ = local_search(C, p, max_iter, state, deadline)
    best = path_cost_kernel(C, p)
    if restarts <= 0 or p.size < 4:
        return status, best
    trial = np.empty_like(p)
    for _ in range(restarts):
        if status == TIME_BUDGET:
            break
        _kick(p, trial, state)
        status, _ = local_search(C, trial, max_iter, state, deadline)
        j = path_cost_kernel(C, trial)
        if j < best * (1.0 - IMPROVEMENT_RTOL):
            best = j
            p[:] = trial
    return status, best


@njit(cache=True)
def receding_horizon(
    xy,
    no_y,
    kind: int,
    lim,
    p,
    h_o: int,
    h_i: int,
    iters_per_node: int,
    restarts: int,
    state,
    deadline: float,
):
    """Local Search Receding Horizon (3.2.4, Algorithm 4) on the path ``p``, in place.

    ``p`` is the from-left-to-right path (the initial guess, Algorithm 4 line 5).  Windows
    of h_o + 2 positions [iS, iE] with both ends fixed are refined by :func:`local_search`
    (at most ``iters_per_node`` times the window size iterations) on their own cost matrix
    CSub (lines 15-21), computed here from the coordinates; the whole refined window is
    written back (line 27, "the entire solution of the subproblem is taken") and the window
    moves on by h_i (lines 35-36) until it reaches the end (3.21).  ``restarts > 0`` adds
    kicked Local Search restarts per window (an extension; 0 is the thesis's algorithm).
    Returns (status, windows solved).
    """
    n = p.size
    cs = np.empty((h_o + 2, h_o + 2))
    prev = np.empty((h_o + 2, h_o + 2))
    glb = np.empty(h_o + 2, dtype=np.int64)
    # Consecutive windows share all but h_i of their nodes: an arc whose both ends were in
    # the previous window takes its cost from the previous CSub (the same number), so only
    # the arcs of the nodes entering the window are computed.  ``slot[u]`` is node u's
    # index in the previous CSub, -1 when it was not in the previous window.
    slot = np.full(n, -1, dtype=np.int64)
    pglb = np.empty(h_o + 2, dtype=np.int64)
    pw = 0
    i_s = 0
    i_e = n - 1 if h_o + 2 > n else h_o + 1
    windows = 0
    while True:
        w = i_e - i_s + 1
        for a in range(w):
            glb[a] = p[i_s + a]
        for a in range(w):
            cs[a, a] = 0.0
            u = glb[a]
            su = slot[u]
            for b in range(a + 1, w):
                v = glb[b]
                sv = slot[v]
                if su >= 0 and sv >= 0:
                    c = prev[su, sv]
                else:
                    c = arc_cost(xy[u, 0], xy[u, 1], xy[v, 0], xy[v, 1], no_y[u] or no_y[v],
                                 kind, lim)
                cs[a, b] = c
                cs[b, a] = c
        loc = np.arange(w)
        status, _ = refine(cs[:w, :w], loc, iters_per_node * w, restarts, state, deadline)
        for a in range(1, w - 1):
            p[i_s + a] = glb[loc[a]]
        for a in range(pw):
            slot[pglb[a]] = -1
        for a in range(w):
            slot[glb[a]] = a
            pglb[a] = glb[a]
        pw = w
        cs, prev = prev, cs
        windows += 1
        if status == TIME_BUDGET:
            return TIME_BUDGET, windows
        if i_e >= n - 1:
            break
        i_s = min(i_s + h_i, n - 1)
        i_e = min(i_e + h_i, n - 1)
    return CONVERGED, windows


@njit(cache=True)
def _deposit(T, p, amount: float) -> None:
    for i in range(p.size - 1):
        a = p[i]
        b = p[i + 1]
        T[a, b] += amount
        T[b, a] += amount  # symmetric problem (3.2.2)


@njit(cache=True)
def ant_colony(
    C,
    starts,
    alpha: int,
    beta: int,
    rho: float,
    n_ants: int,
    n_iter: int,
    eps: float,
    start_deposit: bool,
    state,
    deadline: float,
    best,
):
    """Ant Colony Algorithm (3.2.3, Algorithm 3); the best path ends up in ``best``.

    ``starts`` holds the start solutions (l2r and nn, rows); the better one is the first
    elitist path (lines 7-12) and tau0 = M / J0 (3.16).  Each iteration: numerator matrix
    I = tau^alpha eta^beta (line 20), M ants build paths by roulette-wheel selection over
    the feasible neighbourhood (3.10, 3.14, 3.15), the elitist ant is updated (lines 30-34),
    then evaporation (3.12), deposition (3.13) and the elitist deposition (3.17).
    Returns (status, best cost, iterations done).
    """
    n = C.shape[0]
    start = starts[0, 0]
    end = starts[0, n - 1]
    j_best = np.inf
    for s in range(starts.shape[0]):
        js = path_cost_kernel(C, starts[s])
        if js < j_best:
            j_best = js
            best[:] = starts[s]
    if n <= 3 or j_best <= 0.0:  # (costs are >= 0: a start path of cost 0 is optimal)
        return CONVERGED, j_best, 0
    cmax = 0.0
    for a in range(n):
        for b in range(n):
            if C[a, b] > cmax:
                cmax = C[a, b]
    floor = max(cmax * ETA_FLOOR_REL, 1e-300)
    H = np.empty((n, n))  # eta^beta (3.11)
    for a in range(n):
        for b in range(n):
            H[a, b] = (1.0 / max(C[a, b], floor)) ** beta
    T = np.full((n, n), n_ants / j_best)  # (3.16)
    if start_deposit:
        for s in range(starts.shape[0]):
            _deposit(T, starts[s], 1.0 / max(path_cost_kernel(C, starts[s]), floor))
    numer = np.empty((n, n))
    path = np.empty(n, dtype=np.int64)
    it_best = np.empty(n, dtype=np.int64)
    paths = np.empty((n_ants, n), dtype=np.int64)
    costs = np.empty(n_ants)
    cand = np.empty(n, dtype=np.int64)
    for t in range(n_iter):
        for a in range(n):
            for b in range(n):
                numer[a, b] = T[a, b] ** alpha * H[a, b]
        j_it = np.inf
        for m in range(n_ants):
            if _expired(deadline):
                return TIME_BUDGET, j_best, t
            # local memory (3.14): start and end are visited; cand holds N_h (3.15)
            nc = 0
            for v in range(n):
                if v != start and v != end:
                    cand[nc] = v
                    nc += 1
            path[0] = start
            cur = start
            for h in range(1, n - 1):
                tot = 0.0
                for q in range(nc):
                    tot += numer[cur, cand[q]]
                q = 0
                if tot > 0.0 and np.isfinite(tot):
                    u = _uniform(state) * tot  # roulette wheel (3.10)
                    acc = numer[cur, cand[0]]
                    while acc <= u and q < nc - 1:
                        q += 1
                        acc += numer[cur, cand[q]]
                else:  # all weights underflowed: uniform choice
                    q = _randint(state, nc)
                nxt = cand[q]
                cand[q] = cand[nc - 1]
                nc -= 1
                path[h] = nxt
                cur = nxt
            path[n - 1] = end
            jm = path_cost_kernel(C, path)
            paths[m] = path
            costs[m] = jm
            if jm < j_it:
                j_it = jm
                it_best[:] = path
        if j_it < j_best:  # elitist ant (lines 30-34)
            j_best = j_it
            best[:] = it_best
        for a in range(n):  # evaporation (3.12)
            for b in range(n):
                T[a, b] *= 1.0 - rho
        for m in range(n_ants):  # deposition (3.13)
            _deposit(T, paths[m], 1.0 / max(costs[m], floor))
        _deposit(T, best, eps / max(j_best, floor))  # elitist deposition (3.17)
    return CONVERGED, j_best, n_iter
