"""Thesis figures of the trajectory generators (3.3, A.1): Figures 3.10, 3.11 and A.1."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from linesim.config import GeneratorComparison, SevenPhaseExample  # noqa: E402
from linesim.figures import figure  # noqa: E402
from linesim.motion import online_run, p2p_trajectory, plan, sine_square_p2p  # noqa: E402

DPI = 120
_LABELS = (r"$x_t$ [m]", r"$v_t$ [m/s]", r"$a_t$ [m/s$^2$]", r"$j_t$ [m/s$^3$]")


def _seven_phases(tr, limits, title: str, path: Path) -> Path:
    t = np.linspace(-0.05 * tr.duration, tr.duration * 1.05, 4001)
    t = np.union1d(t, tr.boundaries)
    signals = tr.sample(t)
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 7.5), sharex=True)
    bounds = (None, limits.v_max, limits.a_max, limits.j_max)
    b = tr.boundaries
    for ax, y, label, bound in zip(axes, signals, _LABELS, bounds, strict=True):
        ax.plot(t, y, color="C0", lw=1.6)
        if bound is not None:
            for s in (-1, 1):
                ax.axhline(s * bound, color="0.5", lw=0.8, ls=":")
        for k in range(7):
            if k % 2 == 0:
                ax.axvspan(b[k], b[k + 1], color="0.93", lw=0)
            ax.axvline(b[k + 1], color="0.75", lw=0.6)
        ax.set_ylabel(label)
        ax.grid(False)
    for k in range(7):
        axes[0].text((b[k] + b[k + 1]) / 2, 1.02, f"P{k + 1}", ha="center", va="bottom",
                     transform=axes[0].get_xaxis_transform(), fontsize=9)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


@figure("fig3_10", "Seven phases of a time-optimal C2 trajectory (3.3.2, Figure 3.10)")
def fig3_10(out_dir: Path) -> list[Path]:
    cfg = SevenPhaseExample()
    lim = cfg.limits
    tr = p2p_trajectory(0.0, cfg.distance, *lim.as_tuple())
    title = (f"Figure 3.10: time-optimal C$^2$ trajectory over {cfg.distance:g} m, "
             f"$j_M$={lim.j_max:g} m/s$^3$, $a_M$={lim.a_max:g} m/s$^2$, "
             f"$v_M$={lim.v_max:g} m/s (T = {tr.duration:.3f} s)")
    return [_seven_phases(tr, lim, title, Path(out_dir) / "fig3_10_seven_phases.png")]


@figure("figA_1", "Seven phases of a sine-square C3 trajectory (A.1, Figure A.1)")
def figA_1(out_dir: Path) -> list[Path]:
    cfg = SevenPhaseExample()
    lim = cfg.limits
    tr = sine_square_p2p(0.0, cfg.distance, *lim.as_tuple())
    title = (f"Figure A.1: sine-square C$^3$ trajectory over {cfg.distance:g} m, "
             f"$j_M$={lim.j_max:g}, $a_M$={lim.a_max:g}, $v_M$={lim.v_max:g} "
             f"(T = {tr.duration:.3f} s)")
    return [_seven_phases(tr, lim, title, Path(out_dir) / "figA_1_sine_square.png")]


def comparison_runs(cfg: GeneratorComparison | None = None):
    """The two runs of Figure 3.11: returns ``(t, x_d, offline, online, change_times)``.

    ``offline`` is ``(x, v, a, j)`` of the offline generator, re-planned from its current
    state at every change of the reference (trajectory updating, 4.2.2) and evaluated
    exactly at ``t``; ``online`` is the :func:`linesim.motion.online_run` result at the same
    sample times.
    """
    cfg = cfg or GeneratorComparison()
    lim = cfg.limits.as_tuple()
    t1, t2 = cfg.change_times
    plans = [(0.0, plan(0.0, 0.0, 0.0, cfg.targets[0], *lim))]
    state = plans[0][1].sample(t1)
    tr1 = plan(*state[:3], cfg.targets[1], *lim)
    plans.append((t1, tr1))
    if t2 is None:
        # a third into the -a_M phase of the approach to the second target (config note)
        hold = np.nonzero((tr1.jerks == 0.0) & (tr1.durations > 0.0))[0]
        b = tr1.boundaries
        k = int(hold[-1])
        t2 = t1 + b[k] + (b[k + 1] - b[k]) / 3.0
    state = tr1.sample(t2 - t1)
    plans.append((t2, plan(*state[:3], cfg.targets[2], *lim)))
    changes = (0.0, t1, t2)

    n = int(round(cfg.t_end / cfg.t_s)) + 1
    t = np.arange(n) * cfg.t_s
    x_d = np.select([t < t1, t < t2], list(cfg.targets[:2]), cfg.targets[2])
    offline = [np.empty(n) for _ in range(4)]
    for i, (start, tr) in enumerate(plans):
        end = plans[i + 1][0] if i + 1 < len(plans) else np.inf
        sel = (t >= start) & (t < end)
        for arr, y in zip(offline, tr.sample(t[sel] - start), strict=True):
            arr[sel] = y
    online = online_run(x_d, cfg.t_s, *lim)
    return t, x_d, tuple(offline), online, changes


@figure("fig3_11", "Offline versus online bang-bang trajectory generator (3.3.3, Figure 3.11)")
def fig3_11(out_dir: Path) -> list[Path]:
    cfg = GeneratorComparison()
    t, x_d, offline, online, changes = comparison_runs(cfg)
    lim = cfg.limits
    # the offline trajectory evaluated densely (it is continuous in time)
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 8.0), sharex=True)
    on = (online.x, online.v, online.a, online.j)
    bounds = (None, lim.v_max, lim.a_max, lim.j_max)
    for k, (ax, label, bound) in enumerate(zip(axes, _LABELS, bounds, strict=True)):
        if k == 0:
            ax.step(t, x_d, where="post", color="0.4", lw=1.0, ls="--", label="reference $x_d$")
        ax.plot(t, offline[k], color="C0", lw=1.8, label="offline (re-planned)")
        ax.step(t, on[k], where="post", color="C3", lw=0.6 if k == 3 else 0.9,
                alpha=0.6 if k == 3 else 1.0,
                label=f"online, $T_s$ = {cfg.t_s * 1e3:g} ms")
        if bound is not None:
            for s in (-1, 1):
                ax.axhline(s * bound, color="0.5", lw=0.8, ls=":")
        for tc in changes[1:]:
            ax.axvline(tc, color="0.6", lw=0.8, ls="-.")
        ax.set_ylabel(label)
    axes[0].legend(loc="lower center", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(
        f"Figure 3.11: offline vs online bang-bang generator, $j_M$={lim.j_max:g} m/s$^3$, "
        f"$a_M$={lim.a_max:g} m/s$^2$, $v_M$={lim.v_max:g} m/s\ntargets "
        + ", ".join(f"{x:g} m" for x in cfg.targets)
        + " at t = " + ", ".join(f"{c:.2f}" for c in changes) + " s",
        fontsize=9,
    )
    fig.tight_layout()
    path = Path(out_dir) / "fig3_11_offline_vs_online.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return [path]
