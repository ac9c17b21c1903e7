"""LKH-3 (elkai) as the oracle of the open-path problem (3.6): a test and benchmark helper."""

from __future__ import annotations

import time

import elkai
import numpy as np

#: LKH reads integer weights and multiplies them by its PRECISION (100) in 32-bit ints:
#: costs are scaled so that the dummy node's prohibitive arcs weigh this much.
BIG_WEIGHT = 10_000_000


def lkh_open_path(C: np.ndarray, s: int, e: int, j_upper: float, runs: int):
    """Fixed-end open path by LKH: a closed tour through a dummy node joined to s and e.

    The dummy's arcs to s and e cost 0, all its other arcs ``BIG_WEIGHT``, which is twice
    the cost ``j_upper`` of a known path (l2r): a tour not passing s - dummy - e costs more
    than that path, so LKH's tour does pass it; this is checked.  Returns (path, seconds).
    """
    n = len(C)
    scale = BIG_WEIGHT / (2.0 * j_upper)
    D = np.full((n + 1, n + 1), BIG_WEIGHT, dtype=np.int64)
    D[:n, :n] = np.rint(C * scale).astype(np.int64)
    D[n, n] = 0
    D[n, s] = D[s, n] = D[n, e] = D[e, n] = 0
    t0 = time.perf_counter()
    tour = elkai.DistanceMatrix(D.tolist()).solve_tsp(runs=runs)[:-1]
    dt = time.perf_counter() - t0
    k = tour.index(n)
    tour = tour[k + 1 :] + tour[:k]  # the path between the dummy's two neighbours
    if tour[0] != s:
        tour = tour[::-1]
    if tour[0] != s or tour[-1] != e or sorted(tour) != list(range(n)):
        raise RuntimeError(f"LKH tour does not pass start - dummy - end ({s}, {e})")
    return np.array(tour), dt
