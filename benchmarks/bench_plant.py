"""Speed of a whole plant run (issue #7): an 8-hour shift of the envisaged plant.

Runs ``configs/envisaged.yaml`` for a shift four times in one process: (1) kinematic
fidelity, cold program cache (a fresh one): the optimisation stack computes every side's
program in worker processes ahead of the clock, as a user's first run pays; (2) kinematic,
warm cache: the DES alone, as every later scenario or replication of a study over the same
panels pays; (3) dynamic fidelity, warm cache; (4) dynamic fidelity, cold cache (another
fresh one).  Then times regenerating the report from the results store.  Prints wall
seconds, simulated seconds per wall second and the panels and positioning actions.

Run:  PYTHONPATH=$PWD python benchmarks/bench_plant.py [--hours 8] [--config envisaged]
Targets (issue #7): kinematic shift < 30 s, dynamic < 2 min, report < 10 s.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import linesim
from linesim.report import report_from_store


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--config", default="envisaged")
    ap.add_argument("--skip-dynamic", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "programs.sqlite"
        cases = [("kinematic, cold cache", "kinematic", cache),
                 ("kinematic, warm cache", "kinematic", cache)]
        if not args.skip_dynamic:
            cases += [("dynamic, warm cache", "dynamic", cache),
                      ("dynamic, cold cache", "dynamic", Path(tmp) / "programs-2.sqlite")]
        print(f"{args.config}, {args.hours} h shift")
        print(f"{'run':24s} {'wall [s]':>9s} {'sim-s/wall-s':>13s} {'panels out':>11s} "
              f"{'scanned':>8s} {'actions':>8s} {'programs computed':>18s}")
        out = None
        for k, (label, fid, db) in enumerate(cases):
            out = Path(tmp) / f"run{k}"
            t = time.perf_counter()
            res = linesim.run(args.config, hours=args.hours, fidelity=fid, out=out,
                              cache=db, report=False)
            wall = time.perf_counter() - t
            k = res.kpis
            scanned = int(res.tables["panels"]["scanned"].notna().sum())
            print(f"{label:24s} {wall:9.1f} {k['simulated_seconds'] / wall:13.0f} "
                  f"{k['throughput']['panels_out']:11d} {scanned:8d} "
                  f"{len(res.tables['positioning']):8d} {k['programs_computed']:18d}")
        assert out is not None
        t = time.perf_counter()
        report_from_store(out)
        print(f"report from the results store: {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
