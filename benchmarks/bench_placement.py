"""Patch placement speed and quality (thesis 3.1.3, Figure 3.4).

Prints:
1. time per defect (median, p90) over the defects of seeded generated panels, for the
   default method ("reduce") and the thesis's ("hex"), and the full 9360-pose lattice search
   alone on the multi-patch defects of up to 50 vertices;
2. time per 2 m panel side (sanity check + placement of all its defects);
3. the vertex-count experiment of Figure 3.4: polygons refined by (3.3) with factors
   F = 2..1000, the normalised time t_F / t_1 and the fitted growth exponent, beside the
   thesis's quadratic fit (3.4);
4. a reference: the thesis's intersection/difference loop (Algorithm 1 lines 15-29, with
   shapely) on the same defects, measured on one rotation and scaled to 9360 poses;
5. patch counts of the lattice search vs after the reduction (how many defects saved one);
6. the exact method (``method="exact"``): on the 23 published optimal coverings of squares
   and discs by 1..12 circles with the constraints lifted (``tests/coverings.py``: counts of
   hex, reduce and exact against the optimum, the proved lower bounds, time per defect;
   targets: every case <= optimum + 1, total excess <= 5, <= 0.5 s per defect); under the
   default constraints on the generated defects against hex (never more patches, no more
   rejected defects, multi-patch median <= 20 ms); with the overlap allowance 0.3 (total
   patches of the multi-patch defects <= 0.85 x hex);
7. rescue before reject (the default method): the defects that ``reduce`` without the rescue
   rejects, how many the rescue patches, the kinds of reason of the rest (the packing proof,
   the solid-wood depth proof, the exact search), the placement time of all defects with and
   without it, and the time per rescue.

Run: ``PYTHONPATH=$PWD python benchmarks/bench_placement.py [--panels N] [--quick] [--exact]
[--rescue]`` (``--exact``: section 6 only; ``--rescue``: section 7 only).
Timings are wall-clock on a shared machine: expect noise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from linesim.config import PlacementConfig
from linesim.optimize import place_patches, sanity_check
from linesim.optimize.placement import _best_lattice, _search, _WoodArea
from linesim.panels import generate_panels, rectangle_outline
from linesim.panels.generate import PanelGenerator

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from coverings import cases as published_cases  # noqa: E402  (the reference lives with tests)

R = 0.015
#: Constraints lifted for the published coverings.
FREE = {"max_overlap_fraction": 1.0, "min_solid_fraction": 0.0, "max_patches": 1000,
        "centers_on_panel": False}


def pct(a, q):
    return float(np.percentile(np.asarray(a), q))


def timed(f, *a, **k):
    t = time.perf_counter()
    out = f(*a, **k)
    return out, time.perf_counter() - t


def search_only(defect: Polygon, outline: Polygon, cfg: PlacementConfig):
    """The full lattice search with the constraint screening (the thesis's work, 3.1.2)."""
    s = _search(defect, cfg, None)
    return _best_lattice(s, defect, outline, cfg, None, _WoodArea(defect, outline))


def thesis_loop(defect: Polygon, cfg: PlacementConfig, n_rot: int = 1) -> tuple[float, int]:
    """Algorithm 1 lines 10-38 literally with shapely, over n_rot rotations; (time, poses)."""
    g = np.array(defect.centroid.coords[0])
    ring = shapely.get_coordinates(defect.exterior) - g
    a = np.arange(6) * math.pi / 3
    i, j = np.meshgrid(np.arange(-5, 6), np.arange(-5, 6))  # nHL = 11 * 11
    cx = 1.5 * R * i.ravel()
    cy = math.sqrt(3) * R * (j.ravel() + i.ravel() / 2)
    hexes = [Polygon(np.c_[x + R * np.cos(a), y + R * np.sin(a)])
             for x, y in zip(cx, cy, strict=True)]
    centres = np.c_[cx, cy]
    cover = np.ones(len(hexes), bool)
    _, n_y, n_x = cfg.grid_shape
    t0 = time.perf_counter()
    poses = 0
    for ip in range(n_rot):
        phi = ip * cfg.step_phi
        c, s = math.cos(phi), math.sin(phi)
        rot = ring @ np.array([[c, s], [-s, c]])
        for iy in range(n_y):
            xs = range(n_x) if iy % 2 == 0 else range(n_x - 1, -1, -1)  # smooth moveList
            for k in xs:
                dm = Polygon(rot + [k * cfg.step_x, iy * cfg.step_y])
                covered = False
                for h in range(len(hexes)):
                    if cover[h]:
                        if hexes[h].intersection(dm).area == 0:
                            cover[h] = False
                        else:
                            dm = dm.difference(hexes[h])
                            if dm.area <= 0:
                                cover[h + 1:] = False
                                covered = True
                                break
                if not covered:
                    for part in shapely.get_parts(dm):
                        cc = np.array(part.centroid.coords[0])
                        cover[np.argmin(np.hypot(*(centres - cc).T))] = True
                poses += 1
    return time.perf_counter() - t0, poses


def refine_polygon(p: Polygon, factor: int) -> Polygon:
    """(3.3): insert F - 1 nodes on every edge, same shape."""
    xy = shapely.get_coordinates(p.exterior)[:-1]
    nxt = np.roll(xy, -1, axis=0)
    f = np.arange(factor)[None, :, None] / factor
    pts = xy[:, None, :] + f * (nxt - xy)[:, None, :]
    return Polygon(pts.reshape(-1, 2))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--panels", type=int, default=40)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and factors")
    ap.add_argument("--plot", help="write the Figure 3.4 reproduction to this PNG")
    ap.add_argument("--exact", action="store_true", help="only the exact method (section 6)")
    ap.add_argument("--rescue", action="store_true", help="only the rescue (section 7)")
    args = ap.parse_args()
    if args.rescue:
        place_patches(shapely.Point(1, 0.25).buffer(0.03), rectangle_outline(2.015, 0.515),
                      method="exact")
        rescue_section(args.panels)
        return
    if args.exact:
        # compile (or load) both paths first: with the limit (the separated bound) and without
        for over in ({}, FREE):
            place_patches(shapely.box(1.0, 0.2, 1.0 + 2.2 * R, 0.2 + 1.4 * R),
                          rectangle_outline(2.015, 0.515), method="exact", **over)
        exact_section(args.panels)
        return
    rng = np.random.default_rng(2024)
    cfg = PlacementConfig()
    panels = generate_panels(args.panels, rng)
    # warm up the compiled kernels
    place_patches(shapely.Point(1, 0.25).buffer(0.03), rectangle_outline(2.015, 0.515))

    # 1 + 5: per defect over the generated panels ----------------------------------------
    rows = []
    side_times = []
    for p in panels:
        for side in ("top", "bottom"):
            t0 = time.perf_counter()
            defects = sanity_check(p.side(side))
            for d in defects:
                r, tr = timed(place_patches, d.polygon, p.outline)
                h, th = timed(place_patches, d.polygon, p.outline, method="hex")
                nv = len(d.polygon.exterior.coords) - 1
                rows.append((nv, r.count, h.count, r.feasible, h.feasible, tr, th,
                             r.lattice_count))
            if abs(p.length - 2.015) < 1e-9:
                side_times.append((len(defects), time.perf_counter() - t0))
    a = np.array(rows, dtype=float)
    nv, rc, hc, rf, hf, tr, th = (a[:, i] for i in range(7))
    print(f"== placement per defect: {len(a)} defects of {args.panels} panels (after the "
          f"sanity check), vertices {int(nv.min())}..{int(nv.max())}")
    for name, t in (("reduce (default)", tr), ("hex (thesis)    ", th)):
        print(f"{name}: median {np.median(t) * 1e3:.3f} ms, p90 {pct(t, 90) * 1e3:.3f} ms, "
              f"mean {t.mean() * 1e3:.3f} ms, max {t.max() * 1e3:.1f} ms")
    multi = (a[:, 7] > 1) & (nv <= 50)
    print(f"multi-patch defects <= 50 vertices: {int(multi.sum())}; reduce median "
          f"{np.median(tr[multi]) * 1e3:.2f} ms p90 {pct(tr[multi], 90) * 1e3:.2f} ms; "
          f"hex median {np.median(th[multi]) * 1e3:.2f} ms p90 {pct(th[multi], 90) * 1e3:.2f} ms")
    # the full 9360-pose search alone, on every defect of <= 50 vertices
    ts = []
    sel = [d for p in panels[:10] for s in ("top", "bottom") for d in sanity_check(p.side(s))
           if len(d.polygon.exterior.coords) - 1 <= 50]
    for d in sel:
        _, t = timed(search_only, d.polygon, rectangle_outline(3.1, 0.52), cfg)
        ts.append(t)
    print(f"full 9360-pose search (+ constraint screening) on {len(ts)} defects <= 50 vertices:"
          f" median {np.median(ts) * 1e3:.2f} ms, p90 {pct(ts, 90) * 1e3:.2f} ms "
          f"(target <= 20 ms median)")

    st = np.array(side_times)
    print(f"\n== per 2 m panel side (sanity + placement, reduce): {len(st)} sides, defects "
          f"median {np.median(st[:, 0]):.0f} max {st[:, 0].max():.0f}; time median "
          f"{np.median(st[:, 1]) * 1e3:.1f} ms, p90 {pct(st[:, 1], 90) * 1e3:.1f} ms, max "
          f"{st[:, 1].max() * 1e3:.1f} ms")
    # a dense side of 14 defects as in the brief
    gen = PanelGenerator(np.random.default_rng(7))
    outline = rectangle_outline(2.015, 0.515)
    dense = []
    for _ in range(5):
        ds = []
        while len(ds) < 14:
            poly = gen.place_defect(outline, 2.015, 0.515)
            if poly is not None:
                ds.append(poly)
        t0 = time.perf_counter()
        from linesim.panels import Defect

        for d in sanity_check([Defect(str(i), q) for i, q in enumerate(ds)]):
            place_patches(d.polygon, outline)
        dense.append(time.perf_counter() - t0)
    print(f"2 m side with 14 defects: median {np.median(dense) * 1e3:.1f} ms, max "
          f"{max(dense) * 1e3:.1f} ms (target well under 1 s)")

    # 5: counts ------------------------------------------------------------------------
    print("\n== patch counts: lattice search (hex) vs reduce")
    feas = hf.astype(bool)
    print("hex count distribution:", dict(sorted(Counter(hc.astype(int).tolist()).items())))
    print("reduce count distribution:", dict(sorted(Counter(rc.astype(int).tolist()).items())))
    print(f"one patch: hex {np.mean(hc == 1):.1%}, reduce {np.mean(rc == 1):.1%}; "
          f"infeasible (panel rejected): hex {np.mean(~feas):.1%}, reduce {np.mean(rf == 0):.1%}")
    saved = (rc < hc) & rf.astype(bool)
    print(f"defects that saved >= 1 patch with reduce: {int(saved.sum())} of {len(a)} "
          f"({saved.mean():.1%}); patches total hex {int(hc[feas].sum())} vs reduce "
          f"{int(rc[feas].sum())} on the hex-feasible defects; more than lattice: "
          f"{int(((rc > hc) & feas).sum())}")
    multi_all = hc > 1
    print(f"  of them among multi-patch defects (beyond the one-circle test): "
          f"{int((saved & (rc > 1)).sum())}")
    relax = PlacementConfig(max_overlap_fraction=0.15)
    few = [d for p in panels[:20] for s in ("top", "bottom") for d in sanity_check(p.side(s))
           if shapely.minimum_bounding_radius(d.polygon) > R]
    sv = 0
    for d in few:
        h = place_patches(d.polygon, rectangle_outline(3.1, 0.52), method="hex", config=relax)
        r = place_patches(d.polygon, rectangle_outline(3.1, 0.52), config=relax)
        sv += r.count < h.count
    print(f"  sensitivity, max_overlap_fraction=0.15 instead of the lattice 0.0577: {sv} of "
          f"{len(few)} multi-patch defects save a patch ({int(multi_all.sum())} multi-patch "
          "in the full set)")

    # 4: reference ---------------------------------------------------------------------
    print("\n== reference: Algorithm 1's intersection/difference loop (shapely), 1 rotation")
    ref_defects = [d.polygon for d in sel if shapely.minimum_bounding_radius(d.polygon) > R][:3]
    for d in ref_defects:
        t_ref, poses = thesis_loop(d, cfg, 1)
        t_ref_full = t_ref * cfg.n_poses / poses
        _, t_ours = timed(search_only, d, rectangle_outline(3.1, 0.52), cfg)
        print(f"{len(d.exterior.coords) - 1:3d} vertices: thesis loop {t_ref_full * 1e3:8.1f} ms "
              f"(scaled from {poses} poses) vs kernel {t_ours * 1e3:6.2f} ms: "
              f"x{t_ref_full / t_ours:.0f}")

    # 3: Figure 3.4 --------------------------------------------------------------------
    print("\n== Figure 3.4: time of the full search vs vertex count (refined by (3.3))")
    factors = [1, 2, 10, 100, 200] if args.quick else [1, 2, 10, 100, 200, 600, 1000]
    gen = PanelGenerator(np.random.default_rng(11))
    exp = {}
    for name, target in (("Experiment 1 (3 patches)", 3), ("Experiment 2 (6 patches)", 6)):
        while True:
            d = shapely.transform(gen.defect_polygon("few"), lambda c: c + [1.0, 0.25])
            d = Polygon(shapely.get_coordinates(d.exterior)[::max(1, (len(d.exterior.coords)
                                                                          - 1) // 20)])
            if d.is_valid and place_patches(d, outline, method="hex").count == target:
                break
        exp[name] = d
    thesis_fit = np.array([0.0025, 0.1479, 0.0028])
    curves = {}
    for name, d in exp.items():
        n0 = len(d.exterior.coords) - 1
        times = []
        for f in factors:
            dF = refine_polygon(d, f) if f > 1 else d
            reps = 1 if f >= 100 else (3 if args.quick else 5)
            best = min(timed(place_patches, dF, outline, method="hex")[1] for _ in range(reps))
            times.append(best)
        t = np.array(times)
        F = np.array(factors, dtype=float)
        big = F >= 10
        slope = np.polyfit(np.log(F[big]), np.log(t[big]), 1)[0]
        c = np.polyfit(F, t / t[0], 2)
        print(f"{name}: n_D = {n0}, t_D = {t[0] * 1e3:.2f} ms (thesis: "
              f"{'0.07' if '1' in name.split()[1] else '0.22'} s)")
        for f, ti in zip(factors, t, strict=True):
            th_norm = thesis_fit @ [f * f, f, 1]
            print(f"  F = {f:5d} ({n0 * f:6d} vertices): {ti * 1e3:9.2f} ms, t_F/t_D = "
                  f"{ti / t[0]:8.2f}  (thesis fit (3.4) as printed: {th_norm:8.2f})")
        curves[name] = (F, t / t[0], slope)
        print(f"  fitted growth exponent (log-log, F >= 10): {slope:.2f}; quadratic fit "
              f"c2 = {c[0]:.2e}, c1 = {c[1]:.3f}, c0 = {c[2]:.3f} (thesis: 0.0025, 0.1479, "
              "0.0028)")


    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.2))
        for (name, (F, tn, slope)), mk in zip(curves.items(), "os", strict=True):
            ax.loglog(F, tn, mk + "-", label=f"linesim, {name}: exponent {slope:.2f}")
        Fx = np.logspace(0, 3, 50)
        ax.loglog(Fx, thesis_fit @ [Fx**2, Fx, np.ones_like(Fx)], "k--",
                  label="thesis fit (3.4): quadratic")
        ax.loglog(Fx, Fx, ":", color="gray", label="linear")
        ax.set_xlabel("normalised problem size $F = n_{D_F} / n_D$")
        ax.set_ylabel("normalised computation time $t_{D_F} / t_D$")
        ax.set_title("Figure 3.4: placement time vs vertex count", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


def exact_section(n_panels: int) -> None:
    """Section 6: the exact method against the published optima and against hex."""
    outline = rectangle_outline(3.0, 0.5)
    print("== exact method on the published optimal coverings (constraints lifted)")
    print(f"{'case':<10} {'opt':>3} {'hex':>4} {'reduce':>6} {'exact':>5} {'bound':>5} "
          f"{'time s':>7}")
    excess = worst = 0
    times = []
    for name, n, d in published_cases():
        h = place_patches(d, outline, method="hex", **FREE)
        r = place_patches(d, outline, method="reduce", **FREE)
        e, t = timed(place_patches, d, outline, method="exact", **FREE)
        assert e.covered and e.count >= e.lower_bound
        excess += e.count - n
        worst = max(worst, e.count - n)
        times.append(t)
        print(f"{name:<10} {n:3d} {h.count:4d} {r.count:6d} {e.count:5d} {e.lower_bound:5d} "
              f"{t:7.3f}{'  optimal (proved)' if e.optimal else ''}", flush=True)
    ok = worst <= 1 and excess <= 5 and max(times) <= 0.5
    print(f"total excess over the optima {excess} (target <= 5), worst case +{worst} "
          f"(target <= +1), time per defect median {np.median(times):.3f} s, max "
          f"{max(times):.3f} s (target <= 0.5 s): {'met' if ok else 'NOT met'}")

    for label, over in (("default constraints", {}),
                        ("overlap allowance 0.3", {"max_overlap_fraction": 0.3})):
        panels = generate_panels(n_panels, np.random.default_rng(2024))
        rows = []
        for p in panels:
            for side in ("top", "bottom"):
                for d in sanity_check(p.side(side)):
                    h = place_patches(d.polygon, p.outline, method="hex", **over)
                    if shapely.minimum_bounding_radius(d.polygon) <= R and h.feasible:
                        continue  # one patch: every method the same
                    e, t = timed(place_patches, d.polygon, p.outline, method="exact", **over)
                    _, tr = timed(place_patches, d.polygon, p.outline, method="reduce", **over)
                    rows.append((h.count, h.feasible, e.count, e.feasible, t, e.optimal, tr))
        a = np.array(rows, dtype=float)
        hc, hf, ec, ef, et, eo, rt = (a[:, i] for i in range(7))
        both = (hf > 0) & (ef > 0)
        print(f"\n== exact vs hex, {label}: {len(a)} multi-patch (or hex-rejected) defects "
              f"of {n_panels} panels")
        print(f"patches (both feasible): hex {int(hc[both].sum())}, exact {int(ec[both].sum())}"
              f" ({ec[both].sum() / hc[both].sum():.3f} x hex); more than hex: "
              f"{int((both & (ec > hc)).sum())}; rejected: hex {int((hf == 0).sum())}, exact "
              f"{int((ef == 0).sum())}; proved optimal {int(eo.sum())}")
        print(f"time per defect: median {np.median(et) * 1e3:.1f} ms, p90 "
              f"{pct(et, 90) * 1e3:.1f} ms, max {et.max() * 1e3:.0f} ms (target median <= 20 ms);"
              f" reduce on the same defects in the same run: median {np.median(rt) * 1e3:.1f} ms,"
              f" total exact / reduce {et.sum() / rt.sum():.1f}")


def _reason_kind(reason: str) -> str:
    if "2R apart" in reason:
        return "count, packing proof"
    if "solid wood (proved)" in reason:
        return "solid wood, depth proof"
    if "(proved), more than max_patches" in reason:
        return "count, set-covering bound"
    if "broke " in reason:
        return "search: coverings broke " + reason.split("broke ")[-1].split(",")[0]
    return "search: no covering found"


def rescue_section(n_panels: int) -> None:
    """Section 7: rescue before reject in the default method."""
    panels = generate_panels(n_panels, np.random.default_rng(2024))
    t_off = t_on = 0.0
    rejected = rescued = 0
    kinds: Counter[str] = Counter()
    per_rescue = []
    for p in panels:
        for side in ("top", "bottom"):
            for d in sanity_check(p.side(side)):
                a, ta = timed(place_patches, d.polygon, p.outline, rescue=False)
                b, tb = timed(place_patches, d.polygon, p.outline)
                t_off += ta
                t_on += tb
                assert b.feasible or not a.feasible  # the rescue never loses a placement
                if a.feasible:
                    continue
                rejected += 1
                per_rescue.append(tb)
                if b.feasible:
                    rescued += 1
                else:
                    kinds[_reason_kind(b.reason or "")] += 1
    print(f"== rescue before reject (reduce), {n_panels} panels: {rejected} defects rejected "
          f"without the rescue, {rescued} rescued, {rejected - rescued} still rejected")
    for k, v in kinds.most_common():
        print(f"  {v:4d}  {k}")
    if per_rescue:
        print(f"placement time of all defects: {t_off:.2f} s without, {t_on:.2f} s with the "
              f"rescue ({t_on / t_off:.2f} x); per rejected defect with it: median "
              f"{np.median(per_rescue) * 1e3:.0f} ms, max {max(per_rescue) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
