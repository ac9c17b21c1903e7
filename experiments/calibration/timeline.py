"""Where the time from Handover Position 1 to Handover Position 2 goes (thesis 5.1, 6.3).

Runs a robot scenario (default: the Figure 3.9 panel at the design values) for each seed and
prints the breakdown of ``linesim.study.calibrate.handover_breakdown``: per part its count and
total, the interval itself, and the mean over the seeds; then the two handovers on linesim's
clock (from the panel's arrival at Conveyor 1's end) and on the clock of Figure 6.4's
interferometer record, which starts when the panel first interrupts Light Barrier 13 (6: "the
position of the interferometer is reset" then; 5.2.2: LB13 is interrupted T_z before
XY-Table 1 is elevated).

Run: PYTHONPATH=$PWD python experiments/calibration/timeline.py [LAYOUT] [--seeds 5 1 2 ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from linesim.api import resolve_layout
from linesim.study.calibrate import handover_breakdown, lb13_time, simulate

HERE = Path(__file__).parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("layout", nargs="?", default=str(HERE / "fig3_9_panel.yaml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="seeds (default: the layout's)")
    args = ap.parse_args()
    layout, source = resolve_layout(args.layout)
    seeds = args.seeds or [layout.seed]
    totals = []
    clocks = []
    for k, seed in enumerate(seeds):
        tables = simulate(layout, seed)
        b = handover_breakdown(tables)
        clocks.append(_handovers(tables, layout.robot.t_lift))
        parts = b.groupby(["step", "part"], sort=False)["seconds"].agg(["count", "sum"])
        totals.append(b["seconds"].sum())
        if k == 0:
            print(f"{source}, seed {seed}: Handover Position 1 -> Handover Position 2")
            with pd.option_context("display.width", 120, "display.precision", 3):
                print(parts.to_string())
            print(f"total {b['seconds'].sum():.2f} s")
    if len(seeds) > 1:
        s = pd.Series(totals)
        print(f"over seeds {seeds}: {s.mean():.2f} s mean, {s.std(ddof=1):.2f} s standard "
              f"deviation, {s.min():.2f}-{s.max():.2f} s")
    c = pd.DataFrame(clocks, index=pd.Index(seeds, name="seed"))
    print("\nhandovers [s]: linesim's clock (arrival) and Figure 6.4's (LB13 interrupted)")
    with pd.option_context("display.width", 120, "display.precision", 2):
        print(c.to_string())
    if len(seeds) > 1:
        print("mean " + ", ".join(f"{k} {v:.2f}" for k, v in c.mean().items()))


def _handovers(tables: dict, t_lift: float) -> dict[str, float]:
    """Ends of the Handover Position 1 and 2 actions from the arrival and from LB13."""
    pos = tables["positioning"]
    end = (pos["start"] + pos["duration"]).groupby(pos["kind"]).min()
    lb13 = lb13_time(tables, t_lift)
    return {"LB13": lb13, "HO1": end["ho1"], "HO2": end["ho2"],
            "HO1 from LB13": end["ho1"] - lb13, "HO2 from LB13": end["ho2"] - lb13}


if __name__ == "__main__":
    main()
