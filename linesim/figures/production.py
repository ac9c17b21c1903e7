"""Figures 6.4 and 6.5: processing the 2 m panel of Figure 3.9 (thesis 6.3).

The thesis measured XY-Table 1 while the robot processed the panel of Figure 3.9 (twelve
patches, handovers at x = 0.375 m and 1.642 m): the panel position at the table's laser
interferometer against the position trajectory, the belt velocity against the velocity
trajectory and the actuator torque with the nominal torque (Figure 6.4, x), and the slide's
position, velocity and force (Figure 6.5, y), each with zooms on a few positioning actions.

Here the patching robot (``linesim.plant.robot``, dynamic fidelity) processes the panel of
Figure 3.9 as the shipped robot scenario ``fig6_4.yaml`` has it (the prototype as measured:
calibrated to Figure 6.4's timeline, ``experiments/calibration/``), and every positioning
action's 1 ms trace (``simulate_positioning(..., record=True)``) is placed at the time its
motion started (after the controllers were switched on).  XY-Table 1 takes part in its own
moves, the coupled moves (as the master, 4.1) and its empty return to the feed-in; between
actions its controllers are off: the belt and the slide stand, the torque and the force are
zero.  Its panel position ends at
Handover Position 2, when XY-Table 2 takes the panel alone (the thesis's reset to zero).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from linesim.config import ControlParams  # noqa: E402
from linesim.figures import figure  # noqa: E402

DPI = 120
#: The modes in which XY-Table 1's controllers run (5.2.1).
TABLE1_MODES = ("table1", "coupled", "empty1")


@dataclass(frozen=True)
class PanelRun:
    """XY-Table 1's signals over the processing of one panel, on a 1 ms grid."""

    signals: pd.DataFrame  # t, x_t, v_t, x_p, v_r1, M_r1, y_t, vy_t, y_r1, vy_r1, F_r1, action
    actions: pd.DataFrame  # start, duration, mode, kind, trajectory_time, error_x/_y,
    # distance_x/_y
    handover1: float  # [s] end of the Handover Position 1 action (coupled transition starts)
    handover2: float  # [s] when XY-Table 2 takes the panel alone (end of the coupled zone)
    n_patches: int
    params: ControlParams
    description: str = ""
    lb13: float = 0.0  # [s] the panel interrupts LB13: Figure 6.4's record of x_p,1 starts (6)


def fig6_4_layout_path() -> Path:
    """The shipped ``fig6_4.yaml`` (``linesim/layouts/``, linked from ``configs/``): the
    Figure 3.9 panel on the robot, the prototype as measured."""
    return Path(str(resources.files("linesim") / "layouts" / "fig6_4.yaml"))


@functools.lru_cache(maxsize=4)
def panel_run(layout: str | None = None, seed: int | None = None) -> PanelRun:
    """Process the panel of a robot scenario (default: the shipped ``fig6_4.yaml``) with its
    positioning fidelity (dynamic for the figures); record XY-Table 1 on a 1 ms grid."""
    from linesim.api import resolve_layout
    from linesim.study.calibrate import lb13_time, simulate

    scenario = resolve_layout(layout or fig6_4_layout_path())[0]
    tables = simulate(scenario, scenario.seed if seed is None else seed, traces=True)
    pos, traces = tables["positioning"], tables["traces"]
    params = ControlParams()
    dt = params.controller.sample_time
    end = float(max(tables["sides"]["left"].max(), (pos["start"] + pos["duration"]).max()))
    t = np.arange(0.0, end + dt / 2, dt)
    cols = ("x_t", "v_t", "x_p", "v_r1", "M_r1", "y_t", "vy_t", "y_r1", "vy_r1", "F_r1")
    sig = {c: np.full(len(t), np.nan) for c in cols}
    action = np.full(len(t), -1)
    rows = []
    for k, (tr, row) in enumerate(zip(traces, pos.itertuples(), strict=True)):
        if row.mode not in TABLE1_MODES or tr is None or tr.empty:
            continue
        # the motion starts once the controllers are on (5.1); until then they hold
        i0 = int(round((row.start + row.before_motion) / dt))
        n = min(len(tr), len(t) - i0)
        src = {"x_t": tr["x_t"], "v_t": tr["v_t"], "v_r1": tr["v_r1"], "M_r1": tr["M_r1"],
               "y_t": tr["y_t"], "vy_t": tr["vy_t"], "y_r1": tr["y_r1"],
               "vy_r1": tr["vy_r1"], "F_r1": tr["F_r1"],
               # the interferometer sees the panel; an empty table has none (its belt)
               "x_p": tr["x_r1"] if row.mode == "empty1" else tr["x_p"]}
        for c in cols:
            sig[c][i0:i0 + n] = np.asarray(src[c], float)[:n]
        action[i0:i0 + n] = k
        rows.append({"start": row.start + row.before_motion,
                     "duration": row.duration - row.before_motion, "mode": row.mode,
                     "kind": row.kind, "trajectory_time": row.trajectory,
                     "error_x": row.error_x, "error_y": row.error_y,
                     "distance_x": float(abs(tr["x_t"].iloc[-1] - tr["x_t"].iloc[0])),
                     "distance_y": float(abs(tr["y_t"].iloc[-1] - tr["y_t"].iloc[0]))})
    df = pd.DataFrame({"t": t, **sig, "action": action})
    # controllers off between actions: positions hold, velocities, torque and force are 0
    for c in ("x_t", "x_p", "y_t", "y_r1"):
        df[c] = df[c].ffill()
    for c in ("v_t", "v_r1", "M_r1", "vy_t", "vy_r1", "F_r1"):
        df[c] = df[c].fillna(0.0)
    actions = pd.DataFrame(rows)
    ho = pos[pos["kind"].isin(["ho1", "ho2"])].set_index("kind")
    ho_end = ho["start"] + ho["duration"]
    # XY-Table 1 holds the panel until Handover Position 2 (5.1); then its belt position
    # and its interferometer are reset to zero, as in the thesis's measurement (6.3)
    df.loc[df["t"] > ho_end["ho2"], ["x_t", "x_p"]] = 0.0
    n_patches = int((pos["kind"] == "patch").sum())
    return PanelRun(df, actions, float(ho_end["ho1"]), float(ho_end["ho2"]), n_patches,
                    params, str(getattr(scenario, "description", "")),
                    lb13_time(tables, scenario.robot.t_lift))


def _zoom_actions(actions: pd.DataFrame, axis: str, n: int) -> list[int]:
    """The actions of the panel's program to zoom in on, longest move along ``axis`` first
    (empty returns and moves of less than 0.1 mm left out).

    Figure 6.4 zooms on three actions (6.3: "Subplots zoom in on three positioning
    actions"): the longest, a medium and the shortest move.  Figure 6.5 on four: "the two
    long trajectories, that include a phase of constant maximum velocity" and two shorter
    ones, on which "the tracking performance visibly goes down as the traveling distance is
    reduced": the two longest, a medium and the shortest.
    """
    col = "distance_x" if axis == "x" else "distance_y"
    moving = actions[(actions["mode"] != "empty1") & (actions[col] > 1e-4)]
    d = moving[col].sort_values(ascending=False)
    if n == 3:
        picks = [d.index[0], d.index[(len(d) - 1) // 2], d.index[-1]]
    else:
        picks = [*d.index[:2], d.index[(len(d) + 1) // 2], d.index[-1]]
    return list(dict.fromkeys(picks))[:n]


def _figure(run: PanelRun, axis: str) -> plt.Figure:
    d, a, p = run.signals, run.actions, run.params
    if axis == "x":
        pos, ref, vel, vref, act = "x_p", "x_t", "v_r1", "v_t", "M_r1"
        nominal = p.actuator.nominal_torque
        labels = (r"$x_{p,1}$ (panel at XY-Table 1)", r"$x_t$",
                  r"$\dot x_{r,1}$ (belt)", r"$\dot x_t$", r"$M_{r,1}$ [N m]", r"$M_n$",
                  "x [m]", r"$\dot x$ [m/s]")
    else:
        pos, ref, vel, vref, act = "y_r1", "y_t", "vy_r1", "vy_t", "F_r1"
        nominal = p.actuator.nominal_force
        labels = (r"$y_{r,1}$ (slide)", r"$y_t$", r"$\dot y_{r,1}$", r"$\dot y_t$",
                  r"$F_{r,1}$ [N]", r"$F_n$", "y [m]", r"$\dot y$ [m/s]")
    fig = plt.figure(figsize=(13.5, 10))
    gs = fig.add_gridspec(4, 1, height_ratios=[1.2, 1, 1, 1.1], hspace=0.5)
    ax0 = fig.add_subplot(gs[0, :])
    ax1 = fig.add_subplot(gs[1, :], sharex=ax0)
    ax2 = fig.add_subplot(gs[2, :], sharex=ax0)
    ax0.plot(d["t"], d[ref], color="tab:red", lw=1.0, label=labels[1])
    ax0.plot(d["t"], d[pos], color="k", lw=0.9, ls="--", label=labels[0])
    ax0.set_ylabel(labels[6])
    ax1.plot(d["t"], d[vref], color="tab:red", lw=1.0, label=labels[3])
    ax1.plot(d["t"], d[vel], color="k", lw=0.7, label=labels[2])
    ax1.set_ylabel(labels[7])
    ax2.plot(d["t"], d[act], color="tab:blue", lw=0.6, label=labels[4])
    for s in (1, -1):
        ax2.axhline(s * nominal, color="tab:red", lw=1.0, label=labels[5] if s > 0 else None)
    ax2.set_ylabel(labels[4])
    ax2.set_xlabel("t [s]")
    if axis == "x":
        # the thesis's clock starts when the panel interrupts LB13 (its interferometer
        # record, 6); linesim's at the panel's arrival
        h1, h2 = run.handover1 - run.lb13, run.handover2 - run.lb13
        for when, text in ((run.handover1, f"Handover Position 1\n{run.handover1:.1f} s, "
                            f"{h1:.1f} s from LB13\n(thesis: coupled transition\nat about 10 s)"),
                           (run.handover2, f"Handover Position 2\n{run.handover2:.1f} s, "
                            f"{h2:.1f} s from LB13\n(thesis: about 63 s);\nXY-Table 2 alone")):
            ax0.axvline(when, color="grey", lw=0.8, ls=":")
            ax0.annotate(text, (when, 0.75), fontsize=7, color="grey", xytext=(4, 0),
                         textcoords="offset points")
    for ax in (ax0, ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", ncol=3)
    n_zoom = 3 if axis == "x" else 4
    picks = _zoom_actions(a, axis, n_zoom)
    unit_v, unit_act = ("x", "M_{r,1} / M_n") if axis == "x" else ("y", "F_{r,1} / F_n")
    zgs = gs[3, 0].subgridspec(1, n_zoom, wspace=0.9)
    for j, k in enumerate(picks):
        row = a.loc[k]
        t0, t1 = row.start - 0.05, row.start + row.duration + 0.05
        w = d[(d["t"] >= t0) & (d["t"] <= t1)]
        ax = fig.add_subplot(zgs[0, j])
        ax.plot(w["t"] - row.start, w[vref], color="tab:red", lw=1.0)
        ax.plot(w["t"] - row.start, w[vel], color="k", lw=0.8)
        ax.set_ylabel(rf"$\dot {unit_v}$ [m/s]", fontsize=8)
        ax2b = ax.twinx()
        ax2b.plot(w["t"] - row.start, w[act] / nominal, color="tab:blue", lw=0.6)
        ax2b.set_ylabel(rf"${unit_act}$ [1]", fontsize=8, color="tab:blue")
        ax2b.tick_params(labelsize=7, colors="tab:blue")
        dist = row.distance_x if axis == "x" else row.distance_y
        ax.set_title(f"{row.kind} ({row['mode']}), {1e3 * dist:.0f} mm, "
                     f"trajectory {row.trajectory_time:.2f} s", fontsize=8)
        ax.set_xlabel("t - start of the action [s]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    peak = float(np.nanmax(np.abs(d[act]))) / nominal
    which = ("longest, medium and shortest" if axis == "x"
             else "two longest, a medium and the shortest")
    moving = a[a["mode"] != "empty1"]
    fig.suptitle(
        f"Figure {'6.4' if axis == 'x' else '6.5'}: processing the 2 m panel of Figure 3.9 "
        f"({run.n_patches} patches), {'x' if axis == 'x' else 'y'}-direction of XY-Table 1 "
        f"(dynamic 1 ms sub-simulation)\nlayout: {run.description}; Handover 1 to 2: "
        f"{run.handover2 - run.handover1:.1f} s (thesis: about 53 s)\n"
        f"{len(moving)} positioning actions: trajectories "
        f"median {moving['trajectory_time'].median():.2f} s, longest "
        f"{moving['trajectory_time'].max():.2f} s (with settling until the controllers are "
        f"off: median {moving['duration'].median():.2f} s); peak "
        f"{'torque' if axis == 'x' else 'force'} {peak:.2f} x nominal\nzooms: "
        f"{which} move (velocity: trajectory red, actual black; actuator / nominal blue)",
        fontsize=10)
    return fig


def _save(fig, out: Path, name: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


@figure("fig6_4", "Processing the 2 m panel of Figure 3.9, x of XY-Table 1 (Figure 6.4)")
def fig6_4(out: Path) -> list[Path]:
    return [_save(_figure(panel_run(), "x"), out, "fig6_4")]


@figure("fig6_5", "Processing the 2 m panel of Figure 3.9, y of XY-Table 1 (Figure 6.5)")
def fig6_5(out: Path) -> list[Path]:
    return [_save(_figure(panel_run(), "y"), out, "fig6_5")]


__all__ = ["PanelRun", "panel_run", "fig6_4", "fig6_5"]
