"""Speed of study sweeps: Dask speed-up over serial, and Dask's per-run overhead.

1. A 16-run sweep (2 scenarios x 8 replications of the prototype plant, 0.4 h) run
   serially in this process and on a local Dask cluster of 2 workers, both from a program
   cache filled beforehand (so both do the same work: simulation only).  The speed-up is
   serial / Dask, with and without the cluster's start-up.
2. The overhead Dask adds per run: 200 trivial tasks (a no-op) through ``client.submit`` +
   ``as_completed`` on 1 worker, and a 16-run sweep of trivial linesim runs (one panel,
   0.02 h) on a 1-worker cluster against the same sweep serially.  Workers and this process
   are warmed up by an untimed sweep first (imports, numba cache, program cache).

Usage: ``PYTHONPATH=$PWD python benchmarks/bench_study.py [--runs 16] [--workers 2]``.
The machine is shared: timings are noisy, compare the ratios measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import textwrap
import time
from pathlib import Path


def _study(folder: Path, name: str, reps: int, body: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(textwrap.dedent(body).format(name=name, reps=reps), encoding="utf-8")
    return path


SWEEP = """\
    name: {name}
    base: prototype
    factors:
      scenarios:
        - {{name: fifo, set: {{buffer.policy: fifo}}}}
        - {{name: spt, set: {{buffer.policy: spt}}}}
    replications: {reps}
    seed: 5
    horizon: 0.4
    warmup: 0.05
    kpis: [throughput.panels_per_hour, lead_time.mean]
    """

TRIVIAL = """\
    name: {name}
    base: prototype
    factors:
      scenarios:
        - {{name: a, set: {{}}}}
        - {{name: b, set: {{buffer.capacity: 5}}}}
    set: {{source.count: 1}}
    replications: {reps}
    seed: 5
    horizon: 0.02
    warmup: 0.005
    kpis: [throughput.panels_per_hour]
    """


def _noop(i: int) -> int:
    return i


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16, help="runs of the sweep (even)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tasks", type=int, default=200, help="no-op tasks for the overhead")
    args = ap.parse_args()
    from distributed import Client, LocalCluster, as_completed

    from linesim.study import run_study

    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        reps = args.runs // 2
        study = _study(tmp, "bench16", reps, SWEEP)
        cache = tmp / "programs.sqlite"
        t0 = time.perf_counter()
        run_study(study, tmp / "warm", executor="serial", cache=cache, progress=False,
                  report=False)
        print(f"warm-up (fills the program cache): {time.perf_counter() - t0:.1f} s")

        t0 = time.perf_counter()
        ser = run_study(study, tmp / "serial", executor="serial", cache=cache,
                        progress=False, report=False)
        t_serial = time.perf_counter() - t0

        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        client = Client(cluster)
        client.wait_for_workers(args.workers)
        t_start = time.perf_counter() - t0
        # a worker's first run imports the plant and loads the numba cache; an untimed sweep
        # of trivial runs on every worker keeps that out of the figure
        triv = _study(tmp, "trivial", args.runs // 2, TRIVIAL)
        run_study(triv, tmp / "tw0", client=client, cache=cache, progress=False, report=False)
        t0 = time.perf_counter()
        par = run_study(study, tmp / "dask", client=client, cache=cache, progress=False,
                        report=False)
        t_dask = time.perf_counter() - t0
        client.close()
        cluster.close()
        same = ser.summary.equals(par.summary)
        per_run = ser.runs["wall_time"].mean()
        print(f"\n{args.runs}-run sweep (mean run {per_run:.2f} s in-process):")
        print(f"  serial                 {t_serial:7.1f} s")
        print(f"  dask, {args.workers} workers         {t_dask:7.1f} s  (+ {t_start:.1f} s "
              "cluster start-up)")
        print(f"  speed-up               {t_serial / t_dask:7.2f} x  "
              f"({t_serial / (t_dask + t_start):.2f} x with start-up; ideal {args.workers})")
        print(f"  same statistics        {same}")

        # --- per-run overhead -------------------------------------------------------------
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        client = Client(cluster)
        client.wait_for_workers(1)
        run_study(triv, tmp / "tw1", client=client, cache=cache, progress=False,
                  report=False)  # warm the worker (imports, numba cache), untimed
        t0 = time.perf_counter()
        futs = [client.submit(_noop, i, pure=False) for i in range(args.tasks)]
        for _ in as_completed(futs):
            pass
        t_noop = (time.perf_counter() - t0) / args.tasks
        run_study(triv, tmp / "tw", executor="serial", cache=cache, progress=False,
                  report=False)  # warm this process the same way
        t0 = time.perf_counter()
        run_study(triv, tmp / "ts", executor="serial", cache=cache, progress=False,
                  report=False)
        t_ts = time.perf_counter() - t0
        t0 = time.perf_counter()
        run_study(triv, tmp / "td", client=client, cache=cache, progress=False, report=False)
        t_td = time.perf_counter() - t0
        client.close()
        cluster.close()
        print(f"\nper-run overhead of Dask (1 worker, {os.cpu_count()} cores):")
        print(f"  no-op task round trip  {1e3 * t_noop:7.2f} ms per task ({args.tasks} tasks)")
        print(f"  trivial linesim runs   serial {1e3 * t_ts / args.runs:7.1f} ms/run, "
              f"dask {1e3 * t_td / args.runs:7.1f} ms/run -> overhead "
              f"{1e3 * (t_td - t_ts) / args.runs:+.1f} ms/run")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
