"""Thesis figures of the patch placement (3.1): Figures 3.1, 3.2 and 3.3."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402

from linesim.config import PlacementConfig  # noqa: E402
from linesim.figures import figure  # noqa: E402
from linesim.optimize import place_patches  # noqa: E402
from linesim.optimize.placement import lattice_centers, lattice_counts  # noqa: E402
from linesim.panels import rectangle_outline  # noqa: E402
from linesim.panels.generate import PanelGenerator  # noqa: E402

DPI = 120
WOOD = "#e8cfa0"
DEFECT = "#5a3a1a"


def _defect_with(
    count: int, seed: int, size: str = "few", spread: int | None = None, share: float = 0.0
):
    """A generated defect whose lattice optimum is ``count`` (and, optionally, whose worst
    pose needs at least ``spread`` more, and where every patch covers at least ``share`` of
    the defect area)."""
    gen = PanelGenerator(np.random.default_rng(seed))
    outline = rectangle_outline(2.015, 0.515)
    for _ in range(2000):
        d = shapely.transform(gen.defect_polygon(size), lambda c: c + [1.0, 0.25])
        counts = lattice_counts(d)
        if counts.min() != count or (spread is not None and counts.max() - count < spread):
            continue
        p = place_patches(d, outline, method="hex")
        if p.feasible and p.count == count:
            disks = shapely.buffer(shapely.points(p.centers), PlacementConfig().radius)
            if shapely.area(shapely.intersection(disks, d)).min() >= share * d.area:
                return d, outline, p, counts
    raise RuntimeError(f"no generated defect needs exactly {count} patches (seed {seed})")


def _hexagon(c, r, phase):
    a = phase + np.arange(6) * math.pi / 3
    return np.c_[c[0] + r * np.cos(a), c[1] + r * np.sin(a)]


def _draw(ax, d, centers, r, phase, title, hexes=True):
    mm = 1e3
    g = np.array(d.centroid.coords[0])
    ax.add_patch(MplPolygon((shapely.get_coordinates(d.exterior) - g) * mm, closed=True,
                            fc=DEFECT, ec="black", lw=0.8, alpha=0.85, zorder=2))
    for c in centers:
        if hexes:
            ax.add_patch(MplPolygon((_hexagon(c, r, phase) - g) * mm, closed=True, fill=False,
                                    ec="tab:blue", lw=0.8, ls="--", zorder=3))
        ax.add_patch(Circle(((c - g) * mm), r * mm, fill=False, ec="tab:red", lw=1.4, zorder=4))
        ax.plot(*((c - g) * mm), "+", color="tab:red", ms=6, zorder=5)
    ax.set_aspect("equal")
    ext = np.abs(np.r_[(centers - g).ravel(), 0.0]).max() * mm + r * mm * 1.2
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_facecolor(WOOD)
    ax.set_xlabel("$x - x_C$ [mm] (relative to the defect centroid)")
    ax.set_ylabel("$y - y_C$ [mm]")
    ax.set_title(title, fontsize=10)


@figure("fig3_1", "Defect covered by three patches (3.1)")
def fig3_1(out: Path) -> list[Path]:
    d, outline, p, _ = _defect_with(3, seed=31, share=0.2)
    r = PlacementConfig().radius
    fig, ax = plt.subplots(figsize=(5, 5))
    _draw(ax, d, p.centers, r, -p.pose[2],
          f"Figure 3.1: defect covered by {p.count} patches (R = {r * 1e3:.0f} mm)", hexes=False)
    fig.tight_layout()
    path = Path(out) / "fig3_1_three_patches.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [path]


@figure("fig3_2", "Hexagonally closest packing and its dual covering (3.1.1, 3.1.2)")
def fig3_2(out: Path) -> list[Path]:
    r = 1.0
    fig, axs = plt.subplots(1, 2, figsize=(9, 4.4))
    for ax, (rad, title) in zip(
        axs, ((math.sqrt(3) / 2 * r, "packing: circles of radius sqrt(3)/2 R inscribed"),
              (r, "covering: circles of radius R circumscribed")), strict=True):
        for i in range(-2, 3):
            for j in range(-2, 3):
                c = (1.5 * r * i, math.sqrt(3) * r * (j + i / 2))
                ax.add_patch(MplPolygon(_hexagon(c, r, 0.0), closed=True, fill=False,
                                        ec="tab:blue", lw=0.8))
                ax.add_patch(Circle(c, rad, fill=False, ec="tab:red", lw=1.0))
        ax.set_xlim(-3.2, 3.2)
        ax.set_ylim(-3.2, 3.2)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x / R")
        ax.set_ylabel("y / R")
    fig.suptitle("Figure 3.2: hexagonally closest packing (hexagons of side R)", fontsize=11)
    fig.tight_layout()
    path = Path(out) / "fig3_2_hex_packing.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [path]


@figure("fig3_3", "Best and worst pose of a big defect (3.1.3)")
def fig3_3(out: Path) -> list[Path]:
    d, outline, best, counts = _defect_with(6, seed=33, spread=4)
    cfg = PlacementConfig()
    r = cfg.radius
    i, iy, k = np.unravel_index(int(np.argmax(counts)), counts.shape)
    worst_pose = (k * cfg.step_x, iy * cfg.step_y, i * cfg.step_phi)
    worst = lattice_centers(d, worst_pose, cfg)
    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    _draw(axs[0], d, worst, r, -worst_pose[2],
          f"worst pose: {len(worst)} patches\n(dx, dy, phi) = ({worst_pose[0] * 1e3:.0f} mm, "
          f"{worst_pose[1] * 1e3:.0f} mm, {math.degrees(worst_pose[2]):.0f} deg)")
    _draw(axs[1], d, best.centers, r, -best.pose[2],
          f"best pose: {best.count} patches (global minimum on {best.evaluated} poses)\n"
          f"(dx, dy, phi) = ({best.pose[0] * 1e3:.0f} mm, {best.pose[1] * 1e3:.0f} mm, "
          f"{math.degrees(best.pose[2]):.0f} deg)")
    lim = max(axs[0].get_xlim()[1], axs[1].get_xlim()[1])
    for ax in axs:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
    fig.suptitle("Figure 3.3: the placement reduces the patches of the defect to a global "
                 "minimum", fontsize=11)
    fig.tight_layout()
    path = Path(out) / "fig3_3_best_worst_pose.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [path]
