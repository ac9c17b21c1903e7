"""Chapter 6 reproductions from the positioning sub-simulation (linesim.control).

Figure 6.1 (friction characteristic), 6.2 / 6.3 (coupled positioning in x and y), 6.6 /
6.7 (trajectory updating at half clamping pressure) and 6.8 (final approach with
T_dv = 0.1 s), with the quantities the thesis plots.  The experiment settings are the
thesis's where it states them (captions and 6.2-6.4); the rest are stated below.  The
trajectory-updating experiments of 6.4 were measured at the prototype, so Figures 6.6-6.8
run with the control parameters of the prototype as measured (the shipped ``fig6_4.yaml``:
the calibrated slip gains and Algorithm 6's update rule, experiments/calibration).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from linesim.config.control import ControlParams  # noqa: E402
from linesim.control import belt_friction_torque, simulate_positioning  # noqa: E402
from linesim.figures import figure  # noqa: E402
from linesim.motion import plan  # noqa: E402

DPI = 120
M_N = 8.7
F_N = 560.0


def _save(fig, out: Path, name: str) -> Path:
    path = Path(out) / f"{name}.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- Figure 6.1


def friction_measurement(velocities, *, panel_mass: float = 15.0, seed: int = 1):
    """Stationary torque of table 1 moving a 3 m panel at constant belt velocities (6.1).

    For each velocity the x limit ``v_max`` is set to it and the panel moved far enough
    for a 1 s cruise; the torque over the cruise (after 0.3 s) gives mean and spread.
    Camera and slip off: this is the drivetrain alone.
    """
    rows = []
    rng = np.random.default_rng(seed)
    for v in velocities:
        speed = abs(v)
        params = ControlParams(limits={"x": {"v_max": speed, "a_max": 7.898, "j_max": 394.9}},
                               camera={"enabled": False}, slip={"enabled": False},
                               action={"max_duration": 20.0})
        dist = speed * 1.0 + speed**2 / 7.898 + 0.01
        x0 = -0.3 if v > 0 else -0.3 + dist
        r = simulate_positioning("table1", (x0, 0.2), (x0 + np.sign(v) * dist, 0.2),
                                 panel_mass=panel_mass, panel_length=3.0, params=params,
                                 rng=rng, record=True)
        d = r.trace
        cruise = d[(d.v_t.abs() >= speed * (1 - 1e-9))]
        cruise = cruise[cruise.t >= cruise.t.min() + 0.3]
        rows.append(dict(v_cmd=v, v=cruise.v_r1.mean(), m_mean=cruise.M_r1.mean(),
                         m_std=cruise.M_r1.std(), m_min=cruise.M_r1.min(),
                         m_max=cruise.M_r1.max()))
    return pd.DataFrame(rows)


@figure("fig6_1", "Friction characteristic of the belt drivetrain, 3 m panel (Figure 6.1)")
def fig6_1(out: Path) -> list[Path]:
    v = np.concatenate([-np.geomspace(1.0, 0.02, 12), np.geomspace(0.02, 1.0, 12)])
    meas = friction_measurement(v)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    vv = np.linspace(-1.05, 1.05, 801)
    ax.plot(vv, belt_friction_torque(vv), color="0.5", lw=1, label="model, breakaway 40 %")
    ax.plot(vv, belt_friction_torque(vv, breakaway_ratio=0.6), color="0.5", lw=1, ls=":",
            label="model, breakaway 60 %")
    ax.vlines(meas.v, meas.m_min, meas.m_max, color="C0", alpha=0.3, lw=3,
              label="simulated: range over the cruise")
    ax.errorbar(meas.v, meas.m_mean, yerr=meas.m_std, fmt="o", ms=4, color="C0", capsize=2,
                label=r"simulated $M_{r,1}$: mean $\pm$ std")
    for s in (1, -1):
        ax.axhline(s * M_N, color="red", lw=1)
    ax.set_xlabel(r"stationary velocity $\dot x_{r,1} = r_r\,\dot\varphi_{r,1}$ [m/s]")
    ax.set_ylabel(r"torque $M_{r,1}$ [N m]")
    ax.set_title("Friction characteristic, XY-Table 1 moving a 3 m panel")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return [_save(fig, out, "fig6_1")]


# ------------------------------------------------------------------ Figures 6.2 and 6.3


def coupled_experiment() -> pd.DataFrame:
    """The coupled move of 6.2/6.3: x 1.1 -> 1.6 m, y 0.05 -> 0.25 m with the reduced
    lateral limits of the caption of Figure 6.3; the robot is positioned (camera off,
    "x_p,1 = x_r,1 is assumed"); table 2's friction 10 % higher ("not identical"); the
    lateral coupling compliant with a 0.5 mm initial slide difference (assumed values,
    :class:`LateralCoupling`); a 3 m, 10 kg panel.
    """
    params = ControlParams(
        limits={"y": {"v_max": 0.400, "a_max": 1.655, "j_max": 82.750}},
        camera={"enabled": False},
        friction_x={"table2_scale": 1.1},
        lateral={"stiffness": 2e4, "initial_offset": 0.5e-3},
    )
    r = simulate_positioning("coupled", (1.1, 0.05), (1.6, 0.25), panel_mass=10.0,
                             panel_length=3.0, params=params, rng=np.random.default_rng(62),
                             record=True)
    return r.trace


def _coupled_figure(d: pd.DataFrame, axis: str):
    if axis == "x":
        pos, vel, act = ("x_t", "x_r1", "x_r2"), ("v_t", "v_r1", "v_r2"), ("M_r1", "M_r2")
        sym, unit_act, nominal = "x", "N m", M_N
        names = (r"$x_t$", r"$x_{r,1}$", r"$\dot x_t$", r"$\dot x_{r,1}$", r"$M_{r,1}$",
                 r"$M_{r,2}$", r"$x_{r,1}-x_{r,2}$", r"$\dot x_{r,1}-\dot x_{r,2}$")
    else:
        pos, vel, act = ("y_t", "y_r1", "y_r2"), ("vy_t", "vy_r1", "vy_r2"), ("F_r1", "F_r2")
        sym, unit_act, nominal = "y", "N", F_N
        names = (r"$y_t$", r"$y_{r,1}$", r"$\dot y_t$", r"$\dot y_{r,1}$", r"$F_{r,1}$",
                 r"$F_{r,2}$", r"$y_{r,1}-y_{r,2}$", r"$\dot y_{r,1}-\dot y_{r,2}$")
    t = d.t.values
    fig, axs = plt.subplots(5, 1, figsize=(7, 9.5), sharex=True)
    axs[0].plot(t, d[pos[0]], "k--", lw=1, label=names[0])
    axs[0].plot(t, d[pos[1]], "C0", lw=1.2, label=names[1])
    axs[0].set_ylabel(f"{sym} [m]")
    axs[1].plot(t, d[vel[0]], "k--", lw=1, label=names[2])
    axs[1].plot(t, d[vel[1]], "C0", lw=1.2, label=names[3])
    axs[1].set_ylabel(rf"$\dot {sym}$ [m/s]")
    axs[2].plot(t, d[act[0]], "C0", lw=1, label=names[4])
    axs[2].plot(t, d[act[1]], "C1", lw=1, label=names[5])
    for s in (1, -1):
        axs[2].axhline(s * nominal, color="red", lw=0.8)
    axs[2].set_ylabel(f"[{unit_act}]")
    axs[3].plot(t, (d[pos[1]] - d[pos[2]]) * 1e3, "C2", lw=1, label=names[6])
    axs[3].set_ylabel("[mm]")
    axs[4].plot(t, d[vel[1]] - d[vel[2]], "C3", lw=1, label=names[7])
    axs[4].set_ylabel("[m/s]")
    axs[4].set_xlabel("t [s]")
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    return fig, axs


def velocity_lag(t: np.ndarray, v_ref: np.ndarray, v: np.ndarray) -> float:
    """The shift [s] of ``v_ref`` that matches ``v`` best in least squares (6.2, 6.3)."""
    shifts = np.arange(-50, 151) * 1e-3
    cost = [np.sum((v - np.interp(t - s, t, v_ref, left=0.0)) ** 2) for s in shifts]
    return float(shifts[int(np.argmin(cost))])


@figure("fig6_2", "Coupled positioning, longitudinal direction (Figure 6.2)")
def fig6_2(out: Path) -> list[Path]:
    d = coupled_experiment()
    fig, axs = _coupled_figure(d, "x")
    m1, m2 = d.M_r1.values, d.M_r2.values
    axs[2].text(0.3, 0.08, rf"max $|M_{{r,1}}-M_{{r,2}}|$ = {np.max(np.abs(m1 - m2)):.3f} N m, "
                f"opposite signs in {int(np.sum(m1 * m2 < 0))} of {len(m1)} steps",
                transform=axs[2].transAxes, fontsize=8)
    axs[0].set_title("Coupled positioning in x, 1.1 m to 1.6 m (master-slave)")
    return [_save(fig, out, "fig6_2")]


@figure("fig6_3", "Coupled positioning, lateral direction (Figure 6.3)")
def fig6_3(out: Path) -> list[Path]:
    d = coupled_experiment()
    fig, axs = _coupled_figure(d, "y")
    lag = velocity_lag(d.t.values, d.vy_t.values, d.vy_r1.values)
    axs[1].text(0.62, 0.45, rf"lag of $\dot y_{{r,1}}$: {lag * 1e3:.0f} ms" "\n(least squares)",
                transform=axs[1].transAxes, fontsize=8)
    axs[0].set_title("Coupled positioning in y, 0.05 m to 0.25 m\n"
                     r"($\dot y_M$ = 0.4 m/s, $\ddot y_M$ = 1.655 m/s$^2$, "
                     r"$\dddot y_M$ = 82.75 m/s$^3$)")
    return [_save(fig, out, "fig6_3")]


# ------------------------------------------------------------ Figures 6.6, 6.7 and 6.8


def _pieces(d: pd.DataFrame, start: float, goal: float, params: ControlParams):
    """The trajectories x_t,0 (point-to-point) and x_t,i (updates) as planned."""
    lim = params.limits.x.as_tuple()
    pieces = [(0.0, plan(start, 0.0, 0.0, goal, *lim))]
    for _, row in d[d.updated].iterrows():
        pieces.append((row.t, plan(row.x_t, row.v_t, row.a_t, row.x_target, *lim)))
    return pieces


def _prototype_scenario():
    """The shipped robot scenario of the prototype as measured (``fig6_4.yaml``)."""
    from linesim.api import resolve_layout
    from linesim.figures.production import fig6_4_layout_path

    return resolve_layout(fig6_4_layout_path())[0]


def prototype_control(**sections: dict) -> ControlParams:
    """The control parameters of the prototype as measured, with ``sections`` set on top
    (e.g. ``slip={"clamping_pressure": 0.5}``)."""
    scenario = _prototype_scenario()
    d = scenario.control.model_dump()
    for name, values in sections.items():
        d[name] = {**d[name], **values}
    return ControlParams(**d, limits=scenario.limits.model_dump())


def updating_experiment_1():
    """6.4, experiment 1: 3 m, 20 kg panel over 0.9 m at half clamping pressure, the
    current panel position used (T_dv = 0 s); table 1 from x = -0.25 m (assumed); the
    prototype's control parameters with the nominal slip law (no per-action variation,
    ``rng=None``: the camera's first sample at the start of the move)."""
    params = prototype_control(slip={"clamping_pressure": 0.5}, camera={"delay": 0.0})
    start, goal = -0.25, 0.65
    r = simulate_positioning("table1", (start, 0.2), (goal, 0.2), panel_mass=20.0,
                             panel_length=3.0, params=params, rng=None,
                             record=True)
    return r, params, start, goal


def _plot_pieces(ax, pieces, t_end, *, first_black=False):
    for i, (t0, tr) in enumerate(pieces):
        tt = np.linspace(0.0, tr.duration, 200)
        x = tr.sample(tt)[0]
        style = dict(color="k", lw=1.2) if (first_black and i == 0) else dict(lw=0.9, ls="--")
        ax.plot(t0 + tt, x, label=rf"$x_{{t,{i}}}$", **style)


@figure("fig6_6", "Trajectory updating at half clamping pressure, overview (Figure 6.6)")
def fig6_6(out: Path) -> list[Path]:
    r, params, start, goal = updating_experiment_1()
    d = r.trace
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(d.t, d.x_t, color="0.6", lw=2.5, label=r"$x_t$ (overall)")
    _plot_pieces(ax, _pieces(d, start, goal, params), d.t.iloc[-1])
    ax.plot(d.t, d.x_r1, "C0", lw=1, label=r"$x_{r,1}$")
    ax.plot(d.t, d.x_p, "C3", lw=1, label=r"$x_{p,1}$")
    upd = d[d.updated]
    ax.plot(upd.t, upd.x_t, "rs", ms=5, label=r"$t_{u,i}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m]")
    ax.set_title(f"3 m, 20 kg panel over 0.9 m, half clamping pressure: {r.updates} updates")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    # zoom on the approach
    ins = ax.inset_axes([0.55, 0.1, 0.42, 0.45])
    z = d[d.t > 0.85]
    ins.plot(z.t, (z.x_t - goal) * 1e3, color="0.6", lw=2.5)
    ins.plot(z.t, (z.x_r1 - goal) * 1e3, "C0", lw=1)
    ins.plot(z.t, (z.x_p - goal) * 1e3, "C3", lw=1)
    zu = upd[upd.t > 0.85]
    ins.plot(zu.t, (zu.x_t - goal) * 1e3, "rs", ms=4)
    for s in (1, -1):
        ins.axhline(s * params.action.tolerance * 1e3, color="k", lw=0.8)
    ins.set_ylim(-8, 8)
    ins.set_ylabel(r"$x - x_d$ [mm]", fontsize=7)
    ins.set_title("zoom on the approach", fontsize=7)
    ins.tick_params(labelsize=7)
    ins.grid(alpha=0.3)
    return [_save(fig, out, "fig6_6")]


@figure("fig6_7", "Trajectory updating at half clamping pressure, detail (Figure 6.7)")
def fig6_7(out: Path) -> list[Path]:
    r, params, start, goal = updating_experiment_1()
    d = r.trace
    pieces = _pieces(d, start, goal, params)
    last = pieces[-2:]
    t_from = last[0][0] - 0.1
    z = d[(d.t >= t_from) & (d.t <= r.positioned_time + 0.15)]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    n0 = len(pieces) - 2
    for j, (t0, tr) in enumerate(last):
        tt = np.linspace(0.0, tr.duration, 200)
        ax.plot(t0 + tt, tr.sample(tt)[0] * 1e3, ls="--", lw=1.2,
                label=rf"$x_{{t,{n0 + j}}}$")
        ax.axvline(t0, color="r", lw=0.6, ls=":")
        ax.text(t0, goal * 1e3 + 7.3, rf"$t_{{u,{n0 + j}}}$", color="r", fontsize=8)
        ax.axvline(t0 + tr.duration, color="0.4", lw=0.6, ls=":")
        ax.text(t0 + tr.duration, goal * 1e3 - 7.8, rf"$t_{{e,{n0 + j}}}$", fontsize=8)
    ax.plot(z.t, z.x_r1 * 1e3, "C0", lw=1, label=r"$x_{r,1}$")
    ax.plot(z.t, z.x_p * 1e3, "C3", lw=1, label=r"$x_{p,1}$")
    for s in (1, -1):
        ax.axhline((goal + s * params.action.tolerance) * 1e3, color="k", lw=1.2)
    ax.set_ylim(goal * 1e3 - 8, goal * 1e3 + 8)  # the last end point is up to 6 mm short
    ax.set_xlim(t_from, z.t.iloc[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [mm]")
    ax.set_title("Last two trajectory updates; solid black lines: target region")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return [_save(fig, out, "fig6_7")]


def updating_experiment_2():
    """6.4, experiment 2: "the exact production scenario", the coupled move 0.434 ->
    0.634 m of the Figure 3.9 panel (100 % clamping pressure, 2 m, 10 kg, T_dv = 0.1 s)
    as the prototype as measured processes that panel (``fig6_4.yaml``, its own seed: the
    per-action draws of slip, friction and the camera's clock phase of that run)."""
    from linesim.study.calibrate import simulate

    scenario = _prototype_scenario()
    tables = simulate(scenario, scenario.seed, traces=True)
    pos = tables["positioning"].reset_index(drop=True)
    start, goal = 0.434, 0.634
    i = int(np.flatnonzero(np.isclose(pos["step"], 3))[0])
    r = tables["results"][i]
    if abs(r.trace["x_t"].iloc[0] - start) > 1e-3:  # pragma: no cover - layout changed
        raise RuntimeError(f"step 3 of {scenario.description!r} does not start at {start} m")
    return r, prototype_control(), start, goal


@figure("fig6_8", "Trajectory updating, final approach with T_dv = 0.1 s (Figure 6.8)")
def fig6_8(out: Path) -> list[Path]:
    r, params, start, goal = updating_experiment_2()
    d = r.trace
    pieces = _pieces(d, start, goal, params)
    fig, (ax, ax0) = plt.subplots(2, 1, figsize=(7, 7), height_ratios=[2, 1])
    for i, (t0, tr) in enumerate(pieces):
        tt = np.linspace(0.0, tr.duration, 200)
        ax.plot(t0 + tt, tr.sample(tt)[0] * 1e3, ls="-" if i == 0 else "--",
                color="k" if i == 0 else f"C{i + 1}", lw=1.1, label=rf"$x_{{t,{i}}}$")
    ax.plot(d.t, d.x_r1 * 1e3, "C0", lw=1, label=r"$x_{r,1}$")
    ax.plot(d.t, d.x_p * 1e3, "C3", lw=1, label=r"$x_{p,1}$")
    # the samples that led to an update (t_u,1 ...) and the one that confirmed the position
    used = d[d.updated | (d.camera_used.notna() & np.isclose(d.t, r.positioned_time))]
    dv = params.camera.delay
    for j, (_, row) in enumerate(used.iterrows(), 1):
        ax.axvline(row.t, color="r", lw=0.6, ls=":")
        ax.text(row.t + 0.005, goal * 1e3 + 2.6, rf"$t_{{u,{j}}}$", color="r", fontsize=8)
        ax.plot(row.t - dv, row.camera_used * 1e3, "kx", ms=6,
                label=r"camera sample at $t_{u,i}-T_{dv}$" if j == 1 else None)
    for s in (1, -1):
        ax.axhline((goal + s * params.action.tolerance) * 1e3, color="k", lw=1.2)
    ax.axvline(r.positioned_time + params.action.settling_time, color="0.3", lw=0.8)
    ax.set_ylim(goal * 1e3 - 3, goal * 1e3 + 3)
    ax.set_xlim(0.0, r.duration + 0.02)
    ax.set_ylabel("x [mm]")
    ax.set_title(r"Final approach 0.434 m $\to$ 0.634 m, $T_{dv}$ = 0.1 s, 100 % clamping "
                 f"pressure: {r.updates} updates")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right", ncol=2)
    # the beginning, with the original point-to-point trajectory in black
    z = d[d.t <= 0.4]
    tr0 = pieces[0][1]
    tt = np.linspace(0.0, min(tr0.duration, 0.4), 200)
    ax0.plot(tt, tr0.sample(tt)[0], "k", lw=1.2, label=r"$x_{t,0}$ (point-to-point)")
    ax0.plot(z.t, z.x_t, color="C2", ls="--", lw=1, label=r"$x_t$")
    ax0.plot(z.t, z.x_r1, "C0", lw=1, label=r"$x_{r,1}$")
    ax0.plot(z.t, z.x_p, "C3", lw=1, label=r"$x_{p,1}$")
    ax0.set_xlabel("t [s]")
    ax0.set_ylabel("x [m]")
    ax0.set_title("beginning of the positioning action", fontsize=9)
    ax0.grid(alpha=0.3)
    ax0.legend(fontsize=7, loc="lower right")
    return [_save(fig, out, "fig6_8")]
