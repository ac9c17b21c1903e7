"""Profile of the slip targets over the two slip gains (identifiability, thesis 6.4).

The slip gains (``control.slip.gain_accel``, ``gain_brake``) act only on the three
trajectory-updating targets of ``thesis_prototype.csv`` (Figure 6.8's two corrections,
Figure 6.7's end offset) and Figure 6.6's update count; the time targets are carried by
``robot.t_patch`` and ``robot.t_controller_on``.  This evaluates those targets on a grid of
the two gains over the same seeds (common random numbers) and prints, per grid point, the
means and the chi-square of the slip targets: where the minimum lies, how wide it is and
whether a ridge couples the gains.

Run: PYTHONPATH=$PWD python experiments/calibration/slip_scan.py [--seeds 1 ... 8]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from linesim.api import resolve_layout
from linesim.config import apply_overrides
from linesim.study.calibrate import evaluate, read_targets

HERE = Path(__file__).parent
PATHS = ("control.slip.gain_accel", "control.slip.gain_brake")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)))
    ap.add_argument("--accel", type=float, nargs="+",
                    default=[0.003, 0.0035, 0.004, 0.0045, 0.005])
    ap.add_argument("--brake", type=float, nargs="+",
                    default=[0.006, 0.007, 0.008, 0.009, 0.010, 0.012])
    args = ap.parse_args()
    targets = [t for t in read_targets(HERE / "thesis_prototype.csv")
               if "correction" in t.statistic or "end_offset" in t.statistic
               or "updates" in t.statistic]
    bases = {None: resolve_layout(HERE / "fig3_9_panel.yaml")[0]}
    for t in targets:
        if t.layout is not None:
            bases[t.layout] = resolve_layout(t.layout)[0]
    names = [t.statistic.split("(")[1].rstrip(")") for t in targets]
    print("gain_accel gain_brake " + " ".join(f"{n:>12}" for n in names) + "   chi2")
    for ga, gb in itertools.product(args.accel, args.brake):
        lays = {k: apply_overrides(v, dict(zip(PATHS, (ga, gb), strict=True)))
                for k, v in bases.items()}
        sim = evaluate(lays, targets, args.seeds).mean(axis=1)
        r = (sim - [t.measured for t in targets]) / [t.tolerance for t in targets]
        cells = " ".join(f"{v * (1e3 if abs(t.measured) < 0.05 else 1):12.3f}"
                         for v, t in zip(sim, targets, strict=True))
        print(f"{ga:10.4g} {gb:10.4g} {cells} {np.sum(r**2):6.2f}", flush=True)


if __name__ == "__main__":
    main()
