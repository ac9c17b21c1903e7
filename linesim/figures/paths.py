"""Thesis figures of path planning (3.2.5) and the processing program (5.1).

Figures 3.5, 3.7, 3.8 and 3.9, recomputed: each plot states the costs and computing
times measured here next to the thesis's values.  Times are wall clock on this machine
after a compilation warm-up (median of a few runs for the fast methods).
"""

from __future__ import annotations

import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from linesim.config import PathConfig, ProgramConfig, RecedingHorizonConfig  # noqa: E402
from linesim.config.path import THESIS_H_I, THESIS_H_O  # noqa: E402
from linesim.figures import figure  # noqa: E402
from linesim.optimize import cost_matrix, path_cost, plan_path  # noqa: E402
from linesim.optimize.paths import _kernels as K  # noqa: E402
from linesim.optimize.program import program_from_placements  # noqa: E402

DPI = 120
R = 0.015  # patch radius [m] (3.1)


#: The thesis's path-planning settings (h_o = 20, h_i = 4, 3.2.4) for its figures.
THESIS_PATHS = PathConfig(lsrh=RecedingHorizonConfig(h_o=THESIS_H_O, h_i=THESIS_H_I))


def _timed(xy, method, cost, reps=5, **kw):
    kw.setdefault("config", THESIS_PATHS)
    plan_path(xy, method, cost, **kw)  # warm-up (compilation, caches)
    runs = [plan_path(xy, method, cost, rng=np.random.default_rng(0), **kw) for _ in range(reps)]
    return runs[0], statistics.median(r.computing_time for r in runs)


def _panel(ax, length, width):
    ax.add_patch(Rectangle((0, 0), length, width, fill=False, lw=1.0, color="0.3"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


@figure("fig3_5", "Two start solutions refined by local 3-exchanges (Figure 3.5)")
def fig3_5(out: Path) -> list[Path]:
    # A small instance on which Local Search turns both start solutions into one path.
    for seed in range(200):
        rng = np.random.default_rng(seed)
        xy = np.column_stack([rng.uniform(0, 1.0, 8), rng.uniform(0, 0.5, 8)])
        C = cost_matrix(xy, "euclid")
        l2r = plan_path(xy, "l2r", "euclid").order
        nn = plan_path(xy, "nn", "euclid").order
        refined = []
        for p0 in (l2r, nn):
            p = p0.copy()
            K.local_search(C, p, 32, np.array([1], np.uint64), np.inf)
            refined.append(p)
        if (
            np.array_equal(refined[0], refined[1])
            and not np.array_equal(l2r, refined[0])
            and not np.array_equal(nn, refined[0])
            and not np.array_equal(l2r, nn)
        ):
            break
    best = refined[0]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, (start, name, col) in zip(
        axes,
        ((l2r, "from-left-to-right", "tab:blue"), (nn, "nearest-neighbour", "tab:green")),
        strict=True,
    ):
        _panel(ax, 1.0, 0.5)
        ax.plot(
            *xy[start].T, "--", color=col, lw=2, label=f"{name}: J = {path_cost(C, start):.3f} m"
        )
        ax.plot(
            *xy[best].T,
            "-",
            color="tab:red",
            lw=1.3,
            label=f"after 3-exchanges: J = {path_cost(C, best):.3f} m",
        )
        ax.plot(*xy.T, "ko", ms=5)
        for rank, v in enumerate(plan_path(xy, "l2r", "euclid").order, 1):
            ax.annotate(f"$x_{rank}$", xy[v], textcoords="offset points", xytext=(4, 4))
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=8)
        ax.set_title(f"start solution: {name}", fontsize=10)
    fig.suptitle(
        "Figure 3.5: both start solutions refined by Local Search to the same path "
        "(nodes numbered left to right; Euclidean)",
        fontsize=10,
    )
    fig.tight_layout()
    path = out / "fig3_5_local_search.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return [path]


def _example_a(seed=3):
    """1.5 m x 0.5 m panel: 24 small defects (1 patch), 3 big ones at x = 0.4, 0.8, 0.9
    (3 patches each, a triangle of lattice neighbours sqrt(3) R apart)."""
    rng = np.random.default_rng(seed)
    length, width = 1.5, 0.5
    pts, labels = [], []
    for i in range(24):
        pts.append([rng.uniform(0.03, length - 0.03), rng.uniform(0.03, width - 0.03)])
        labels.append(i)
    d = np.sqrt(3.0) * R
    tri = np.array([[0.0, 0.0], [d, 0.0], [d / 2, d * np.sqrt(3) / 2]])
    for k, x in enumerate((0.4, 0.8, 0.9)):
        c = np.array([x, rng.uniform(0.08, 0.42)])
        for t in tri:
            pts.append(c + t - tri.mean(axis=0))
            labels.append(24 + k)
    return length, width, np.array(pts), np.array(labels)


@figure("fig3_7", "Three path planning strategies on a 1.5 m panel (Figure 3.7)")
def fig3_7(out: Path) -> list[Path]:
    length, width, xy, labels = _example_a()
    thesis = {"l2r": "4.6 m", "aco": "3.7 m in 5 ms", "lsrh": "3.5 m in 1 ms"}
    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5))
    for ax, (m, col) in zip(
        axes, (("l2r", "tab:blue"), ("aco", "tab:orange"), ("lsrh", "tab:red")), strict=True
    ):
        res, t = _timed(xy, m, "euclid", clusters=labels)
        _panel(ax, length, width)
        ax.plot(*xy[res.order].T, "-", color=col, lw=1.3)
        for g in np.unique(labels):
            members = xy[labels == g]
            if len(members) > 1:
                ax.plot(*np.vstack([members, members[:1]]).T, "k-", lw=2.5)
        ax.plot(*xy.T, "ko", ms=3)
        ax.set_title(
            f"{m}: J = {res.cost:.2f} m in {1e3 * t:.2f} ms (measured)   |   thesis: {thesis[m]}",
            fontsize=9,
        )
    fig.suptitle(
        "Figure 3.7: 24 small + 3 big defects (3 patches each, clustered; black), "
        "Euclidean costs; synthetic instance",
        fontsize=10,
    )
    fig.tight_layout()
    path = out / "fig3_7_strategies.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return [path]


#: Local Search budget of Figure 3.8 [s]; the thesis's run stopped at I = 4n after 105 s.
FIG3_8_LS_BUDGET = 10.0


def _arc(a: int, b: int) -> tuple[int, int]:
    return (a, b) if a < b else (b, a)


def _arcs(order: np.ndarray) -> set[tuple[int, int]]:
    """The undirected arcs of a path."""
    return {_arc(int(a), int(b)) for a, b in zip(order[:-1], order[1:], strict=True)}


def _section_arcs(xy: np.ndarray, order: np.ndarray, x0: float, x1: float) -> np.ndarray:
    """Indices k of the arcs (order[k], order[k + 1]) with an end inside [x0, x1]."""
    a, b = xy[order[:-1], 0], xy[order[1:], 0]
    return np.flatnonzero(((a >= x0) & (a <= x1)) | ((b >= x0) & (b <= x1)))


@figure("fig3_8", "A section of the 1000-node panel: LS vs LSRH (Figure 3.8)")
def fig3_8(out: Path) -> list[Path]:
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(0, 50.0, 1000), rng.uniform(0, 0.5, 1000)])
    l2r, t_l2r = _timed(xy, "l2r", "euclid")
    lsrh, t_lsrh = _timed(xy, "lsrh", "euclid")
    cfg = PathConfig(ls=PathConfig().ls.model_copy(update={"starts": ("l2r",)}))
    ls = plan_path(
        xy, "ls", "euclid", config=cfg, time_budget=FIG3_8_LS_BUDGET, rng=np.random.default_rng(0)
    )
    l2r_arcs = _arcs(l2r.order)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8.6), sharex=True)
    rows = (
        (
            l2r,
            "tab:blue",
            f"from-left-to-right (3.8): J = {l2r.cost:.1f} m in {1e3 * t_l2r:.2f} ms   |   "
            "thesis: 185.1 m in 12 ms",
        ),
        (
            ls,
            "tab:green",
            f"LS (from l2r, stopped by {ls.status.replace('_', ' ')}): J = {ls.cost:.1f} m "
            f"in {ls.computing_time:.1f} s   |   thesis: 149.9 m in 105.1 s (I = 4n)",
        ),
        (
            lsrh,
            "tab:red",
            f"LSRH: J = {lsrh.cost:.1f} m in {1e3 * t_lsrh:.1f} ms   |   thesis: 128.0 m in 50 ms",
        ),
    )
    for ax, (res, col, title) in zip(axes, rows, strict=True):
        o = res.order
        seg = _section_arcs(xy, o, 20.0, 22.0)
        if res is not l2r:
            # the l2r path beneath, so that arcs left as they were in the start solution
            # (3.2.5: LS between 20 m and 20.3 m "is identical to the from-left-to-right
            # path") show as the blue line under the path
            lo = l2r.order
            for k in _section_arcs(xy, lo, 20.0, 22.0):
                ax.plot(xy[lo[k : k + 2], 0], xy[lo[k : k + 2], 1], "-", color="tab:blue",
                        lw=3.0, alpha=0.25)
            same = sum(_arc(o[k], o[k + 1]) in l2r_arcs for k in seg)
            title += f"\n{same} of {len(seg)} arcs in 20-22 m are arcs of the l2r path (blue)"
        for k in seg:
            ax.plot(xy[o[k : k + 2], 0], xy[o[k : k + 2], 1], "-", color=col, lw=1.0)
        ax.plot(*xy.T, "ko", ms=2.5)
        ax.set_xlim(20.0, 22.0)
        ax.set_ylim(-0.02, 0.52)
        ax.set_ylabel("y [m]")
        ax.set_title(title, fontsize=9)
    axes[-1].set_xlabel("x [m]")
    fig.suptitle(
        "Figure 3.8: 50 m x 0.5 m, n = 1000 uniform nodes (seeded), section 20-22 m "
        "(Euclidean costs)",
        fontsize=9,
    )
    fig.tight_layout()
    path = out / "fig3_8_receding_horizon.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return [path]


def _typical_2m_panel(seed=7):
    """2.017 m x 0.515 m, nine defects needing twelve patches (Figure 3.9's counts):
    six small ones and three elongated ones that need two patches each."""
    from linesim.optimize import place_patches

    rng = np.random.default_rng(seed)
    length, width = 2.017, 0.515
    outline = shapely.box(0, 0, length, width)
    xs = np.sort(rng.uniform(0.08, length - 0.08, 9))
    groups = []
    for i, x in enumerate(xs):
        y = rng.uniform(0.06, width - 0.06)
        if i % 3 == 1:  # elongated: 36 mm x 10 mm ellipse, two patches
            shape = shapely.affinity.scale(shapely.Point(x, y).buffer(1.0, 16), 0.018, 0.005)
            shape = shapely.affinity.rotate(shape, rng.uniform(0, 180))
        else:
            shape = shapely.Point(x, y).buffer(rng.uniform(0.004, 0.010), 12)
        pl = place_patches(shape, outline)
        groups.append((f"d{i}", pl.centers, shape))
    return length, width, groups


@figure("fig3_9", "A typical 2 m panel: patches, handovers and the LSRH path (Figure 3.9)")
def fig3_9(out: Path) -> list[Path]:
    length, width, groups = _typical_2m_panel()
    config = ProgramConfig()
    program_from_placements(length, width, [(d, c) for d, c, _ in groups], config)  # warm-up
    progs = [
        program_from_placements(length, width, [(d, c) for d, c, _ in groups], config)
        for _ in range(5)
    ]
    prog = progs[0]
    t = statistics.median(p.planning_time for p in progs)
    fig, ax = plt.subplots(figsize=(11, 4.2))
    _panel(ax, length, width)
    for _, _, shape in groups:
        ax.fill(*shape.exterior.xy, color="saddlebrown", alpha=0.6, lw=0)
    colours = {"table1": "tab:blue", "coupled": "tab:purple", "table2": "tab:orange"}
    pxy = np.array([m.panel_xy for m in prog.moves])
    for k in range(1, len(prog.moves)):
        m = prog.moves[k]
        ax.plot(
            pxy[k - 1 : k + 1, 0],
            pxy[k - 1 : k + 1, 1],
            "-",
            color=colours[m.tables],
            lw=1.4,
            label=m.tables,
        )
    for m in prog.moves:
        if m.kind == "patch":
            ax.add_patch(Circle(m.panel_xy, R, fill=False, color="k", lw=0.8))
        else:
            ax.plot(*m.panel_xy, "kx", ms=9, mew=2)
            ax.annotate(
                m.kind.replace("_", "-"),
                m.panel_xy,
                textcoords="offset points",
                xytext=(4, 6),
                fontsize=8,
            )
    h, lab = ax.get_legend_handles_labels()
    uniq = dict(zip(lab, h, strict=True))
    ax.legend(
        uniq.values(),
        [f"moved by {k}" for k in uniq],
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
    )
    ax.set_xlim(-0.1, length + 0.3)
    ho = [m.panel_xy[0] for m in prog.moves if m.kind.startswith("handover")]
    ax.set_title(
        f"Figure 3.9: {len(groups)} defects, {prog.n_patches} patches (synthetic, real "
        f"placement); handovers at x = {ho[0]:.3f} m and {ho[1]:.3f} m (thesis 0.375, "
        f"1.642)\nLSRH on travel times: predicted positioning time {prog.duration:.2f} s, "
        f"planned in {1e3 * t:.2f} ms (panel coordinates; feed-in and move-out are table "
        "positions)",
        fontsize=9,
    )
    fig.tight_layout()
    path = out / "fig3_9_program.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return [path]


__all__ = ["fig3_5", "fig3_7", "fig3_8", "fig3_9"]
