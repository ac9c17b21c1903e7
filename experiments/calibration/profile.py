"""The calibrated profile beside the measurements and the design values (thesis chapter 6).

Evaluates every target of ``thesis_prototype.csv`` twice over the same seeds (common random
numbers): at the design values (the layouts as shipped in this folder) and with the
calibrated parameters of ``configs/fig6_4.yaml`` set on every layout the targets were
measured on, through the layout's one override function.  Prints a Markdown table: measured,
design, calibrated (mean and standard deviation over the seeds, and the range), and the
residual in tolerances; then the other numbers of Figure 6.4's timeline.

Run: PYTHONPATH=$PWD python experiments/calibration/profile.py [--seeds 1 2 ... 8]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from linesim.api import resolve_layout
from linesim.config import apply_overrides, get_path
from linesim.study.calibrate import evaluate, read_targets, simulate

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
#: The parameters calibrated in configs/fig6_4.yaml (experiments/calibration/README.md).
FITTED = ("robot.t_patch", "robot.t_controller_on", "control.slip.gain_accel",
          "control.slip.gain_brake")


def _cell(v: np.ndarray, scale: float) -> str:
    v = v * scale
    if len(v) == 1:
        return f"{v[0]:.3g}"
    return f"{v.mean():.3g} ± {v.std(ddof=1):.2g} ({v.min():.3g} to {v.max():.3g})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default=str(ROOT / "configs" / "fig6_4.yaml"))
    ap.add_argument("--targets", default=str(HERE / "thesis_prototype.csv"))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)))
    args = ap.parse_args()
    profile = resolve_layout(args.profile)[0]
    values = {p: get_path(profile, p) for p in FITTED}
    targets = read_targets(args.targets)
    base = resolve_layout(HERE / "fig3_9_panel.yaml")[0]
    design = {None: base}
    for t in targets:
        if t.layout is not None:
            design[t.layout] = resolve_layout(t.layout)[0]
    calibrated = {k: apply_overrides(v, values) for k, v in design.items()}
    d = evaluate(design, targets, args.seeds)
    c = evaluate(calibrated, targets, args.seeds)
    print(f"seeds {args.seeds}; calibrated: "
          + ", ".join(f"{p} = {v:.6g}" for p, v in values.items()) + "\n")
    print("| target | source | measured | design values | calibrated | residual |")
    print("|---|---|---|---|---|---|")
    for t, dv, cv in zip(targets, d, c, strict=True):
        mm = 1e3 if abs(t.measured) < 0.05 and t.measured != 0 else 1.0
        unit = " mm" if mm == 1e3 else ""
        r = (cv.mean() - t.measured) / t.tolerance
        print(f"| `{t.target} {t.statistic}`{' @ ' + t.layout.name if t.layout else ''} "
              f"| {t.source.split(':')[0]} | {t.measured * mm:g}{unit} ± {t.tolerance * mm:g} "
              f"| {_cell(dv, mm)} | {_cell(cv, mm)} | {r:+.2f} |")
    # the rest of Figure 6.4's timeline, on the profile's own seed
    print()
    for name, lay in (("design values", base), ("calibrated", calibrated[None])):
        pos = simulate(lay, profile.seed)["positioning"]
        end = (pos["start"] + pos["duration"]).groupby(pos["kind"]).max()
        moves = pos[pos["kind"] != "empty"]
        coupled = pos[(pos["mode"] == "coupled") & (pos["kind"] == "patch")]
        span = end["ho2"] - end["ho1"]
        print(f"{name}, seed {profile.seed}: Handover Position 1 at {end['ho1']:.2f} s, "
              f"Handover Position 2 at {end['ho2']:.2f} s (interval "
              f"{span:.2f} s, {span / (len(coupled) + 1):.2f} s per coupled action); "
              f"trajectories median {moves['trajectory'].median():.2f} s, "
              f"max {moves['trajectory'].max():.2f} s; largest final error "
              f"{1e3 * moves[['error_x', 'error_y']].abs().max().max():.3f} mm")


if __name__ == "__main__":
    main()
