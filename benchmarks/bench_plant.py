"""Speed and memory of a whole plant run: an 8-hour shift of the envisaged plant, each case
as the whole ``linesim run`` process a user starts.

Cases, in order, over one program cache in a temporary folder: (1) kinematic fidelity,
cold program cache (a fresh one): the optimisation stack computes every side's program in
worker processes ahead of the clock, as a user's first run pays; (2) kinematic, warm cache:
the DES alone, as every later scenario or replication of a study over the same panels pays;
(3) dynamic fidelity, warm cache.  ``--week`` adds a 168 h kinematic run (its memory must
not grow with the horizon; its progress bar is shown, as it takes minutes, more with its
programs to compute); ``--curve 1,8,24`` adds kinematic runs of those horizons, for the
peak memory by horizon (over the same cache: the part of a horizon beyond the first case's
is computed cold, so run the longest first or twice).  Each case is a child process
(``python -m linesim run``, report included); the figures are its wall time and its peak
resident memory (``wait4``'s ``ru_maxrss``: the largest of the process and of its program
workers).  ``--cache FILE`` uses (and keeps) that program cache instead of a fresh one.

Run:  PYTHONPATH=$PWD python benchmarks/bench_plant.py [--hours 8] [--config envisaged]
      [--seed 5] [--warmup H] [--skip-dynamic] [--week] [--curve 1,8,24] [--cache FILE]
Targets (8 h envisaged shift): kinematic cold <= 12 s, warm <= 6 s, dynamic warm <= 15 s,
peak memory of any process <= 400 MB; the 168 h kinematic run under 1 GB.  On a shared
machine, compare against a reference commit in the same invocation (farm-bench --vs).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_case(args: list[str], env: dict[str, str], *, progress: bool = False
             ) -> tuple[float, float]:
    """Wall seconds and peak resident MB of one ``linesim run`` process (``progress``: its
    progress bar on standard error)."""
    t = time.perf_counter()
    quiet = [] if progress else ["--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "linesim", "run", *args, *quiet],
                            env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"linesim run {' '.join(args)} failed ({proc.returncode})")
    return wall, usage.ru_maxrss / 1024.0  # KiB on Linux


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=8.0)
    ap.add_argument("--config", default="envisaged")
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--warmup", type=float, help="warm-up hours (default: the layout's)")
    ap.add_argument("--skip-dynamic", action="store_true")
    ap.add_argument("--week", action="store_true", help="add a 168 h kinematic run")
    ap.add_argument("--curve", type=lambda s: [float(h) for h in s.split(",")], default=[],
                    help="add kinematic runs of these horizons [h], e.g. 1,8,24")
    ap.add_argument("--cache", type=Path, help="program cache to use (default: a fresh one)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache or Path(tmp) / "programs.sqlite"
        env = {**os.environ, "LINESIM_CACHE": str(cache)}
        first = "kinematic, given cache" if args.cache else "kinematic, cold cache"
        cases = [(first, "kinematic", args.hours),
                 ("kinematic, warm cache", "kinematic", args.hours)]
        if not args.skip_dynamic:
            cases.append(("dynamic, warm cache", "dynamic", args.hours))
        cases += [(f"kinematic, {h:g} h", "kinematic", h) for h in args.curve]
        if args.week:
            cases.append(("kinematic, 168 h", "kinematic", 168.0))
        print(f"{args.config}, seed {args.seed}, whole `linesim run` processes")
        print(f"{'run':24s} {'hours':>6s} {'wall [s]':>9s} {'peak [MB]':>10s} "
              f"{'panels out':>11s} {'events':>9s} {'programs computed':>18s}")
        for k, (label, fid, hours) in enumerate(cases):
            out = Path(tmp) / f"run{k}"
            warmup = [] if args.warmup is None else ["--warmup", str(args.warmup)]
            wall, peak = run_case([args.config, "--hours", str(hours), "--seed",
                                   str(args.seed), "--fidelity", fid, "--out", str(out),
                                   *warmup], env, progress=hours > 24)
            kpis = json.loads((out / "kpis.json").read_text())
            print(f"{label:24s} {hours:6.1f} {wall:9.1f} {peak:10.0f} "
                  f"{kpis['throughput']['panels_out']:11d} {kpis['events']:9d} "
                  f"{kpis['programs_computed']:18d}", flush=True)


if __name__ == "__main__":
    main()
