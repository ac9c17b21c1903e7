"""Speed of the per-side optimisation stack (the cold program cache).

``build_program`` on both sides of seeded generated panels: sanity check (3.1.4), patch
placement (3.1) and path planning (3.2) with the default configuration, as the plant's worker
processes run it.  Prints the CPU time per side (mean, median, p90) and the split into the
three stages (summed over all sides).  CPU time (``time.process_time``) rather than wall time,
since the machine is shared; still expect some noise.

To compare with another version, run the same command with that version's checkout on
``PYTHONPATH`` (the figures are comparable only when both runs are on the same machine at
about the same time).

Run:  PYTHONPATH=$PWD python benchmarks/bench_program.py [--panels 120] [--seed 7] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from linesim.optimize import build_program, place_patches, program_from_placements, sanity_check
from linesim.panels import generate_panels


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--panels", type=int, default=120)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=3, help="passes; the best one is printed")
    args = ap.parse_args()
    panels = generate_panels(args.panels, np.random.default_rng(args.seed))
    build_program(panels[0], "top")  # load the compiled kernels
    best = None
    for _ in range(args.repeat):
        ts = []
        for p in panels:
            for s in ("top", "bottom"):
                t = time.process_time()
                build_program(p, s)
                ts.append(time.process_time() - t)
        ts = np.array(ts)
        if best is None or ts.sum() < best.sum():
            best = ts
    assert best is not None
    stages = np.zeros(3)
    for p in panels:
        for s in ("top", "bottom"):
            t0 = time.process_time()
            defects = sanity_check(list(p.side(s)))
            t1 = time.process_time()
            groups = [(d.id, place_patches(d.polygon, p.outline).centers) for d in defects]
            t2 = time.process_time()
            program_from_placements(p.length, p.width, groups)
            stages += [t1 - t0, t2 - t1, time.process_time() - t2]
    ms = 1e3 * best
    print(f"build_program, {len(best)} sides of generate_panels({args.panels}, "
          f"default_rng({args.seed})), best of {args.repeat} passes, CPU time")
    print(f"per side: mean {ms.mean():.2f} ms, median {np.median(ms):.2f} ms, "
          f"p90 {np.percentile(ms, 90):.2f} ms, total {best.sum():.2f} s")
    tot = stages.sum()
    print(f"stages: sanity {stages[0]:.2f} s ({stages[0] / tot:.0%}), placement "
          f"{stages[1]:.2f} s ({stages[1] / tot:.0%}), paths + program {stages[2]:.2f} s "
          f"({stages[2] / tot:.0%})")


if __name__ == "__main__":
    main()
