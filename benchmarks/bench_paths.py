"""Path-planning quality and speed (3.2.5) against LKH (elkai) as the oracle.

For each instance family, arc cost and method this prints the mean cost relative to the
oracle, relative to the from-left-to-right path, and the median computing time, after a
compilation warm-up.  Instances (seeded):

* ``side2m-N``: a 2 m x 0.5 m panel side with N = 10, 20, 40 uniformly random patches;
* ``exB-1000``: the thesis's Example B, 50 m x 0.5 m with 1000 uniform nodes (3.2.5: l2r
  185.1 m in 0.012 s, LSRH 128.0 m in 0.050 s, LS 149.9 m after 105 s; Euclidean).

The oracle (``tests/lkh_oracle.py``) solves the open path with fixed ends as a closed tour
through a dummy node joined to the start and end node at zero cost and to every other node at
a prohibitive cost; the tour is checked to pass start - dummy - end.  Costs go to LKH as
integers; the oracle's path cost is then evaluated in floating point.

Target (travel-time costs (3.5), the plant's): LSRH at its default settings within 2 % of LKH
on the Example-B-sized instances, in at most 50 ms.  Times are the process's CPU time
(``time.process_time``: on a loaded machine the wall time also counts the time the process
waited for a core; on a quiet one both agree), the median of ``--reps`` runs of each instance
(``cpu ms``) and the wall time of the plan (``wall ms``); the default LSRH's time is also given
as the ratio to the thesis's horizons (20, 4) on the same instances, paired run by run.

Run: ``PYTHONPATH=. python benchmarks/bench_paths.py [--quick] [--target]``
(``--target``: only the Example-B-sized instances with travel-time costs and the LSRH
settings, six instances)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from linesim.config import AntColonyConfig, PathConfig, RecedingHorizonConfig
from linesim.config.path import THESIS_H_I, THESIS_H_O
from linesim.optimize import cost_matrix, path_cost, plan_path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from lkh_oracle import lkh_open_path  # noqa: E402  (the oracle lives with the tests)


def instances(quick: bool, target: bool = False):
    seeds = 2 if quick else 5
    if not target:
        for n in (10, 20, 40):
            yield f"side2m-{n}", [_uniform(n, 2.0, 0.5, s) for s in range(seeds)]
    n_b = 1 if quick else 6 if target else 3
    yield "exB-1000", [_uniform(1000, 50.0, 0.5, s if s < 3 else 97 + s) for s in range(n_b)]


def _uniform(n, length, width, seed):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, length, n), rng.uniform(0, width, n)])


def methods(n: int, target: bool = False):
    """(label, method, config, time_budget): the thesis defaults, budgets for the slow ones."""
    big = n > 200
    out = [] if target else [
        ("l2r", "l2r", PathConfig(), None),
        ("nn", "nn", PathConfig(), None),
        ("aco", "aco", PathConfig(), 2.0 if big else None),
        ("ls", "ls", PathConfig(), 10.0 if big else None),
    ]
    out += [
        ("lsrh", "lsrh", PathConfig(), None),
        (f"lsrh {THESIS_H_O}/{THESIS_H_I} thesis", "lsrh",
         PathConfig(lsrh=RecedingHorizonConfig(h_o=THESIS_H_O, h_i=THESIS_H_I)), None),
        ("lsrh 30/4", "lsrh", PathConfig(lsrh=RecedingHorizonConfig(h_o=30, h_i=4)), None),
        ("lsrh+3kicks", "lsrh", PathConfig(lsrh=RecedingHorizonConfig(restarts=3)), None),
    ]
    if not big and not target:
        out.insert(
            3,
            ("aco M=200,rho=.01", "aco", PathConfig(aco=AntColonyConfig(ants=200, rho=0.01)), None),
        )
    return out


def _timed(xy, m, cost, cfg, budget, reps):
    """The plan and the median CPU / wall time of ``reps`` runs (one run with a budget)."""
    cpu, wall = [], []
    for _ in range(1 if budget else reps):
        t = time.process_time()
        res = plan_path(xy, m, cost, config=cfg, time_budget=budget, rng=np.random.default_rng(0))
        cpu.append(time.process_time() - t)
        wall.append(res.computing_time)
    return res, statistics.median(cpu), statistics.median(wall)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds")
    ap.add_argument("--target", action="store_true",
                    help="only Example B with travel times and the LSRH settings (six instances)")
    ap.add_argument("--reps", type=int, default=3, help="runs per instance (median time)")
    args = ap.parse_args()
    warm = _uniform(30, 1.0, 0.5, 99)
    for _, m, cfg, _ in methods(30):
        for cost in ("time", "euclid"):
            plan_path(warm, m, cost, config=cfg)
    print(
        f"{'instance':<10} {'cost':<6} {'method':<18} {'J/LKH':>7} {'J/l2r':>7} "
        f"{'cpu ms':>8} {'wall ms':>8} {'LKH ms':>8}  J (mean)"
    )
    target = None
    for name, xys in instances(args.quick, args.target):
        n = len(xys[0])
        for cost in ("time",) if args.target else ("euclid", "time"):
            oracle, otimes = [], []
            l2r = []
            for xy in xys:
                C = cost_matrix(xy, cost)
                base = plan_path(xy, "l2r", cost)
                l2r.append(base.cost)
                p, dt = lkh_open_path(
                    C, int(base.order[0]), int(base.order[-1]), base.cost, runs=1 if n > 200 else 5
                )
                oracle.append(path_cost(C, p))
                otimes.append(dt)
            cpu_of = {}
            for label, m, cfg, budget in methods(n, args.target):
                r_or, r_l2r, cpus, walls, js = [], [], [], [], []
                for xy, jo, jl in zip(xys, oracle, l2r, strict=True):
                    res, cpu, wall = _timed(xy, m, cost, cfg, budget, args.reps)
                    r_or.append(res.cost / jo)
                    r_l2r.append(res.cost / jl)
                    cpus.append(cpu)
                    walls.append(wall)
                    js.append(res.cost)
                cpu_of[label] = np.array(cpus)
                unit = "s" if cost == "time" else "m"
                flag = " (budget)" if budget else ""
                print(
                    f"{name:<10} {cost:<6} {label:<18} {np.mean(r_or):7.4f} "
                    f"{np.mean(r_l2r):7.4f} {1e3 * statistics.median(cpus):8.2f} "
                    f"{1e3 * statistics.median(walls):8.2f} "
                    f"{1e3 * statistics.median(otimes):8.1f}  {np.mean(js):.3f} {unit}{flag}",
                    flush=True,
                )
                if name.startswith("exB") and cost == "time" and label == "lsrh":
                    target = (max(r_or), float(np.mean(r_or)), max(cpus))
            print(
                f"{name:<10} {cost:<6} {'LKH (oracle)':<18} {1.0:7.4f} "
                f"{np.mean(np.array(oracle) / np.array(l2r)):7.4f} "
                f"{1e3 * statistics.median(otimes):8.2f}",
                flush=True,
            )
            thesis = f"lsrh {THESIS_H_O}/{THESIS_H_I} thesis"
            ratio = cpu_of["lsrh"] / cpu_of[thesis]
            print(f"{name:<10} {cost:<6} lsrh CPU time / thesis horizons' (paired per instance): "
                  f"median {np.median(ratio):.2f}, range {ratio.min():.2f}-{ratio.max():.2f}")

    if target is not None:
        worst, mean, slowest = target
        ok = worst <= 1.02 and slowest <= 0.05
        print(f"target (travel times, Example B size, default LSRH): J/LKH <= 1.02 and <= 50 ms;"
              f" worst instance {worst:.4f} (mean {mean:.4f}), slowest {1e3 * slowest:.1f} ms"
              f" CPU: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
