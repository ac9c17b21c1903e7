"""Where a cold run's CPU goes: the simulating process and the program workers, part by part.

One ``linesim.run`` of the envisaged plant (8 h, seed 5, kinematic, no report) with a fresh
program cache and, unless ``--warm-stock``, a fresh panel stock (what a user's first run
pays, and ``bench_plant.py``'s cold case), in this process with its worker pool.  The
program stack's functions are wrapped with CPU clocks (``time.process_time``, the calling
process's own CPU time), so the figures split

* the simulating process: its whole CPU time, of which the programs' JSON parse
  (``Program.from_json``), the kernels' warm-up before the pool forks, the scheduling (cache
  look-ups, keys, submitting; panel generation for a fresh stock happens in it), and the
  wall time it waited for a worker's result;
* each worker: its whole CPU time, of which making the panel (a fresh panel arrives
  pickled, a panel of a known stock is regenerated from its recipe), the sanity check,
  the patch placement, path planning and program building, the program's JSON, and the
  rest (the pool's messages, pickling, the loop).

The wrappers cost a few microseconds per call; the figures are CPU times, so a loaded
machine inflates them less than wall times, but they are not quiet-machine figures.

Run:  PYTHONPATH=$PWD python benchmarks/bench_cold.py [--hours 8] [--seed 5] [--warm-stock]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path


def _cpu() -> float:
    return time.process_time()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--config", default="envisaged")
    ap.add_argument("--warm-stock", action="store_true",
                    help="generate the panel stock first, so that only the programs are cold")
    args = ap.parse_args()

    import linesim.optimize.placement as PL
    import linesim.optimize.sanity as SA
    import linesim.plant.programs as PP
    from linesim import api
    from linesim.optimize import program as PG

    tmp = Path(tempfile.mkdtemp(prefix="linesim_cold_"))
    stats = tmp / "stats"
    stats.mkdir()
    acc: dict[str, float] = {}

    def add(key: str, dt: float) -> None:
        acc[key] = acc.get(key, 0.0) + dt

    def timed(key: str, fn):
        def wrapper(*a, **kw):
            c0 = _cpu()
            try:
                return fn(*a, **kw)
            finally:
                add(key, _cpu() - c0)
        return wrapper

    # the worker's parts (the wrappers are module attributes the workers inherit at fork;
    # compute_program imports the stack's functions from their modules when called)
    PP.materialise = timed("panel", PP.materialise)
    PL.place_patches = timed("placement", PL.place_patches)
    SA.sanity_check = timed("sanity", SA.sanity_check)
    PG.build_program = timed("build", PG.build_program)
    to_json = PG.Program.to_json
    from_json = PG.Program.from_json.__func__
    PG.Program.to_json = timed("json", to_json)
    PG.Program.from_json = classmethod(timed("parse", from_json))
    many = PP._compute_many
    main_pid = os.getpid()

    def compute_many(items, optimizer):
        if acc.get("pid") != os.getpid() and os.getpid() != main_pid:
            acc.clear()  # a worker's first task: forget what the parent had counted
            acc["pid"] = os.getpid()
        out = many(items, optimizer)
        acc["sides"] = acc.get("sides", 0) + len(out)
        acc["cpu"] = _cpu()
        (stats / f"worker-{os.getpid()}.json").write_text(json.dumps(acc))
        return out

    # (the pool sends the task's function by name: this one stands in for the module's)
    compute_many.__module__, compute_many.__qualname__ = PP.__name__, "_compute_many"
    PP._compute_many = compute_many
    # the simulating process's parts
    PG.warm_up = timed("warm_up", PG.warm_up)
    PP.ProgramProvider._schedule = timed("schedule", PP.ProgramProvider._schedule)
    get = PP.ProgramProvider.get

    def get_waiting(self, panel_id):
        fut = self._futures.get(panel_id)
        if fut is not None and not fut.done():
            t0 = time.perf_counter()
            fut.result()
            add("waited", time.perf_counter() - t0)
        return get(self, panel_id)

    PP.ProgramProvider.get = get_waiting

    os.environ["LINESIM_CACHE"] = str(tmp / "programs.sqlite")
    run = dict(hours=args.hours, seed=args.seed, fidelity="kinematic", report=False)
    if args.warm_stock:  # the run's panels generated into its stock index beforehand
        layout, _ = api.resolve_layout(args.config)
        n = api._panel_count(layout, args.hours, None)
        stock = api.make_panels(layout, n, args.seed, index=tmp / "panels")
        stock[n - 1]
        stock.close()
    acc.clear()
    t0, c0 = time.perf_counter(), _cpu()
    api.run(args.config, **run, out=tmp / "run")
    wall, main_cpu = time.perf_counter() - t0, _cpu() - c0
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    workers = [json.loads(p.read_text()) for p in sorted(stats.glob("worker-*.json"))]
    shutil.rmtree(tmp)

    print(f"{args.config}, {args.hours:g} h, seed {args.seed}, kinematic, cold program cache, "
          f"{'warm' if args.warm_stock else 'fresh'} panel stock; load {os.getloadavg()[0]:.1f}")
    print(f"wall {wall:.1f} s; CPU: simulating process {main_cpu:.1f} s, workers "
          f"{kids.ru_utime + kids.ru_stime:.1f} s (user {kids.ru_utime:.1f}, sys "
          f"{kids.ru_stime:.1f})")
    print("simulating process [CPU s]: "
          + ", ".join(f"{k} {acc.get(k, 0.0):.2f}" for k in ("parse", "warm_up", "schedule"))
          + f"; waited for workers {acc.get('waited', 0.0):.1f} s wall")
    parts = ("panel", "sanity", "placement", "paths+program", "json", "rest")
    print(f"{'worker':8s} {'sides':>6s} {'CPU [s]':>8s} " + " ".join(f"{p:>14s}" for p in parts)
          + f" {'ms/side':>8s}")
    for i, w in enumerate(workers):
        paths = w.get("build", 0.0) - w.get("sanity", 0.0) - w.get("placement", 0.0)
        known = (w.get("panel", 0.0) + w.get("build", 0.0) + w.get("json", 0.0))
        vals = (w.get("panel", 0.0), w.get("sanity", 0.0), w.get("placement", 0.0), paths,
                w.get("json", 0.0), w["cpu"] - known)
        print(f"{i:<8d} {int(w['sides']):6d} {w['cpu']:8.1f} "
              + " ".join(f"{v:8.2f} ({v / w['cpu']:3.0%})" for v in vals)
              + f" {1e3 * w['cpu'] / w['sides']:8.2f}")


if __name__ == "__main__":
    main()
