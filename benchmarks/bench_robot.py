"""Speed of the patching robot as a DES: simulated panels per wall-clock second.

One robot runs through N panels of the generated mix (linesim.panels defaults, real programs
from the optimisation stack computed beforehand and not timed), with kinematic and with
dynamic positioning fidelity.  Prints the wall time of the DES alone, panels per wall second,
simulated seconds per wall second, positioning actions per second and, for the dynamic
fidelity, the share of the wall time spent in the positioning sub-simulations.

Run:  PYTHONPATH=$PWD python benchmarks/bench_robot.py [--panels 100] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from linesim.config import ProgramConfig
from linesim.control import simulate_positioning
from linesim.optimize import build_program
from linesim.panels import generate_panels
from linesim.plant import job_from_program, simulate_robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--panels", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    panels = generate_panels(args.panels + 20, np.random.default_rng(args.seed))
    t0 = time.perf_counter()
    jobs = []
    for p in panels:
        prog = build_program(p, "top", ProgramConfig())
        if prog.accepted:
            jobs.append(job_from_program(prog, p.mass))
        if len(jobs) == args.panels:
            break
    t_prog = time.perf_counter() - t0
    n_patches = sum(sum(s.kind == "patch" for s in j.steps) for j in jobs)
    print(f"{len(jobs)} panels, {n_patches} patches; programs computed in {t_prog:.1f} s "
          "(not part of the figures below)")

    # warm up the compiled kernels so that compilation is not timed
    for fid in ("kinematic", "dynamic"):
        simulate_positioning("table1", (0.0, 0.25), (0.3, 0.2), fidelity=fid,
                             rng=np.random.default_rng(0))

    in_positioning = [0.0]

    def timed(mode, start, target, **kw):
        t = time.perf_counter()
        try:
            return simulate_positioning(mode, start, target, **kw)
        finally:
            in_positioning[0] += time.perf_counter() - t

    print(f"{'fidelity':10s} {'wall [s]':>9s} {'panels/s':>9s} {'sim-s/wall-s':>13s} "
          f"{'actions/s':>10s} {'in positioning':>15s}")
    for fid in ("kinematic", "dynamic"):
        from linesim.config import RobotConfig

        in_positioning[0] = 0.0
        t = time.perf_counter()
        run = simulate_robot(jobs, cfg=RobotConfig(), seed=args.seed, positioner=timed,
                             fidelity=fid)
        wall = time.perf_counter() - t
        n_act = len(run.frames()["positioning"])
        print(f"{fid:10s} {wall:9.2f} {len(jobs) / wall:9.1f} {run.end / wall:13.0f} "
              f"{n_act / wall:10.0f} {100 * in_positioning[0] / wall:14.0f}%")


if __name__ == "__main__":
    main()
