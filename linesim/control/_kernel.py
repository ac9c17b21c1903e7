"""The compiled 1 ms loop of one positioning action (4.1, 4.2.2, 5.2.1).

Private: :func:`run_action` takes the records of :mod:`._params` (the settings generated
from the control models, the inputs of the action) and returns a status code (numba kernels
return codes, the Python wrapper raises).  Each part of the loop is a compiled helper of
its own, testable alone: the measurements and the camera (:mod:`._camera`), the reference
trajectories and their updating (:mod:`._trajectory`), the controllers (:mod:`._controller`),
actuators, slip, friction and mechanics (:mod:`._plant`); here the end-of-action rule, the
trace and the result.

State and model
---------------
x (longitudinal).  The degree of freedom is the position ``q`` of the *master* belt,
``x_r,m = r_r phi_r,m`` (5.1 with i_x = 1, footnote 5 of 5.2.1).  With the fixed coupling
plus slip of (5.3), ``x_p = x_r,m + eps_m`` and, while coupled, ``x_r,o = x_p - eps_o``
for the other belt.  Eliminating the coupling forces of (5.1), (5.2) gives (5.4a)-(5.4d)
with the friction torque ``M_f`` in place of ``d_phi phi_dot``::

    m_bar q_ddot = sum_i (M_i - M_f,i(v_r,i)) / r - m_p eps_m_ddot
                   - (J_o / r^2) (eps_m_ddot - eps_o_ddot)

with ``m_bar = m_p + sum_i J_i / r^2`` (5.4b).  Without a panel (empty table, the first
mode of 5.2.1) ``m_bar = J / r^2`` and there is no slip; a single table carrying the
panel is the third mode (the other table's terms dropped).

y (lateral).  Rigid coupling, eps_y = 0 (5.3): ``m_bar_y y_ddot = sum_i (F_i - F_f,i)``
with ``m_bar_y = m_p + sum_i m_r,i`` (5.4c).  Option (``LateralCoupling.stiffness > 0``):
the coupling is "rather loose" laterally (4.1), so each slide carries the panel through a
spring-damper and the slides, each with its own friction, move as separate bodies; this
reproduces the small slide-to-slide difference of Figure 6.3.

Friction with stiction (Karnopp): a degree of freedom at rest stays at rest while the
other forces do not exceed the summed breakaway forces of the drives on it; see
:func:`._plant.karnopp`.  While coupled the second belt's small slip-rate velocity is
ignored in the stick test (its friction is evaluated at its true velocity while sliding).

Actuators: first-order lag ``T M_dot = M_cmd - M`` (Symbols chapter), integrated exactly
per plant step; commands saturate at the configured limits.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from linesim.config.control import ControllerParams
from linesim.control._camera import (
    CAMERA,
    camera_deliver,
    camera_ready,
    camera_sees,
    camera_start,
    camera_take,
    quantise,
)
from linesim.control._controller import (
    position_reference,
    reference_derivative,
    slave_inputs,
    velocity_pi,
)
from linesim.control._params import (
    ACTION,
    MODE_COUPLED,
    MODE_EMPTY1,
    MODE_EMPTY2,
    MODE_TABLE1,
    MODE_TABLE2,
    TRACE_COLUMNS,
    literal_code,
    pack_action,
)
from linesim.control._plant import (
    actuator_lag,
    karnopp,
    lateral_compliant_step,
    lateral_rigid_step,
    longitudinal_step,
    slip_blend,
    slip_rate_law,
    slip_step,
)
from linesim.control._trajectory import (
    TRAJECTORY,
    trajectory_plan,
    trajectory_replan,
    trajectory_sample,
)

__all__ = ["MODE_COUPLED", "MODE_EMPTY1", "MODE_EMPTY2", "MODE_TABLE1", "MODE_TABLE2", "OK",
           "PLAN_FAILED", "TIMEOUT", "TRACE_COLUMNS", "karnopp", "run_action",
           "run_drawn_action"]

# status codes
OK = 0
TIMEOUT = 1
PLAN_FAILED = -1

#: Margin [s] of the end of settling against round-off of ``k T_s`` (6.2).
SETTLE_EPS = 1e-12
#: Margin [s] by which a camera sample counts as taken after the trajectory ended (6.4).
TAKEN_EPS = 1e-9
#: ``ControllerParams.update_rule`` of Algorithm 6 as the thesis states it (its record code).
RULE_REFRESH = literal_code(ControllerParams, "update_rule", "refresh")


@njit(cache=True)
def camera_confirms(taken: float, t_end: float, x_meas: float, x_goal: float, tol: float,
                    resolution: float) -> bool:
    """A delivered sample that needs no update confirms x (6.4) if it was taken after the
    trajectory ended (``t_end``) and shows the panel within the tolerance narrowed by half
    the camera resolution (so that the true error is within ``tol``)."""
    return taken >= t_end - TAKEN_EPS and abs(x_meas - x_goal) <= tol - 0.5 * resolution


@njit(cache=True)
def encoder_confirms(x_done: bool, x_meas: float, x_target: float, vq: float, tol: float,
                     v_rest: float) -> bool:
    """Without an absolute measurement the plant only knows the encoder (assumption): x is
    positioned when the trajectory is done and the encoder is within ``tol`` of its end
    point, at rest."""
    return x_done and abs(x_meas - x_target) <= tol and abs(vq) <= v_rest


@njit(cache=True)
def lateral_on_target(y_done: bool, y_meas, vys, master: int, coupled: bool, y_goal: float,
                      tol: float, v_rest: float) -> bool:
    """y is positioned when its trajectory is done and every slide carrying the panel is
    within ``tol`` of the goal (encoder) and at rest (6.2, 6.3)."""
    y_ok = y_done
    for i in range(2):
        if i == master or coupled:
            y_ok = y_ok and abs(y_meas[i] - y_goal) <= tol and abs(vys[i]) <= v_rest
    return y_ok


@njit(cache=True)
def record_row(row, t: float, xt: float, vt: float, at: float, yt: float, vyt: float,
               ayt: float, master: int, coupled: bool, has_panel: bool, q: float, x_p: float,
               vq: float, eps, eps_d, v_belt, ys, vys, yp: float, m_act, f_act,
               cam_sample: float, cam_used: float, upd: float, x_target: float,
               y_goal: float) -> None:
    """Write one controller sample into the trace row ``row`` (:data:`._params.TRACE`);
    NaN where a quantity does not exist (an inactive table, no panel, no sample)."""
    row.t = t
    row.x_t = xt
    row.v_t = vt
    row.a_t = at
    row.y_t = yt
    row.vy_t = vyt
    row.ay_t = ayt
    nan = np.nan
    a1 = master == 0 or coupled
    a2 = master == 1 or coupled
    row.x_r1 = (q if master == 0 else x_p - eps[0]) if a1 else nan
    row.x_r2 = (q if master == 1 else x_p - eps[1]) if a2 else nan
    row.v_r1 = v_belt[0] if a1 else nan
    row.v_r2 = v_belt[1] if a2 else nan
    row.y_r1 = ys[0] if a1 else nan
    row.y_r2 = ys[1] if a2 else nan
    row.vy_r1 = vys[0] if a1 else nan
    row.vy_r2 = vys[1] if a2 else nan
    row.M_r1 = m_act[0] if a1 else nan
    row.M_r2 = m_act[1] if a2 else nan
    row.F_r1 = f_act[0] if a1 else nan
    row.F_r2 = f_act[1] if a2 else nan
    row.eps_x1 = eps[0] if (a1 and has_panel) else nan
    row.eps_x2 = eps[1] if (a2 and has_panel) else nan
    row.x_p = x_p if has_panel else nan
    row.v_p = vq + eps_d[master] if has_panel else nan
    row.y_p = yp if has_panel else nan
    row.camera_sample = cam_sample
    row.camera_used = cam_used
    row.updated = upd
    row.x_target = x_target
    row.y_target = y_goal


@njit(cache=True)
def write_result(res, t_end: float, err_x: float, err_y: float, updates: int, peak_m: float,
                 peak_f: float, nominal_torque: float, nominal_force: float, steps: int,
                 confirmed: bool, t_traj: float, positioned: bool, t_pos: float,
                 rows: int) -> None:
    """Fill the result record ``res`` (:data:`._params.RESULT`)."""
    res.duration = t_end
    res.error_x = err_x
    res.error_y = err_y
    res.updates = updates
    res.peak_torque_ratio = peak_m / nominal_torque
    res.peak_force_ratio = peak_f / nominal_force
    res.steps = steps
    res.confirmed = confirmed
    res.trajectory_time = t_traj
    res.positioned_time = t_pos if positioned else np.nan
    res.rows = rows


@njit(cache=True)
def run_action(settings, action, record: bool, trace, result) -> int:
    """Integrate one positioning action at T_s until it ends; fill ``result`` (and
    ``trace``).

    ``settings``: a 1-element :data:`._params.SETTINGS` array; ``action``: a 1-element
    :data:`._params.ACTION` array; ``trace``: a :data:`._params.TRACE` array of at least
    ``max_duration / T_s + 2`` rows if ``record``; ``result``: a 1-element
    :data:`._params.RESULT` array.  Returns ``OK``, ``TIMEOUT`` (not confirmed within
    ``max_duration``; ``result`` holds the state at the end) or ``PLAN_FAILED`` (a planner
    error; ``result`` is unchanged).
    """
    s = settings[0]
    a = action[0]
    res = result[0]
    ctl, act, cam, sl, lat, der = s.controller, s.action, s.camera, s.slip, s.lateral, (
        s.derived)
    lim_x, lim_y = s.limits.x, s.limits.y
    mode = a.mode
    x_start, y_start, x_goal, y_goal = a.x_start, a.y_start, a.x_goal, a.y_goal
    tab = a.tables
    ts = ctl.sample_time
    nsub = act.substeps
    dt = ts / nsub
    r = s.table.belt_radius
    jm = der.inertia_at_belt
    slide = der.slide
    v_stribeck = der.belt_normal[2]
    has_panel = mode <= MODE_COUPLED
    coupled = mode == MODE_COUPLED
    master = 1 if (mode == MODE_TABLE2 or mode == MODE_EMPTY2) else 0
    other = 1 - master
    n_belts = 2 if coupled else 1
    mp = a.panel_mass if has_panel else 0.0
    mass_x = mp + n_belts * jm  # (5.4b)
    mass_y = mp + n_belts * s.table.slide_mass  # (5.4c)
    mnom_x = jm + (ctl.nominal_panel_mass / n_belts if has_panel else 0.0)
    mnom_y = s.table.slide_mass + (ctl.nominal_panel_mass / n_belts if has_panel else 0.0)
    f_lim_x = der.torque_limit / r
    f_lim_y = der.force_limit
    alpha_x = 1.0 - np.exp(-dt / s.actuator.time_constant_x)
    alpha_y = 1.0 - np.exp(-dt / s.actuator.time_constant_y)
    slip_on = has_panel and sl.enabled and der.slip_cap > 0.0
    cap = der.slip_cap
    noise_bound = np.zeros(2)  # see slip_rate_law
    for i in range(2):
        w_abs = 0.0
        for j in range(3):
            w_abs += abs(tab[i].noise_weight[j])
        noise_bound[i] = sl.noise_ratio * w_abs
    cam_on = has_panel and cam.enabled
    tol = act.tolerance
    q_x = der.encoder_step_x
    q_y = der.encoder_step_y

    # trajectories (Algorithm 6, lines 2-4: robot reset to the panel, p2p from rest)
    trs = np.zeros(2, dtype=TRAJECTORY)
    tr_x = trs[0]
    tr_y = trs[1]
    if trajectory_plan(tr_x, 0.0, x_start, 0.0, 0.0, x_goal, lim_x.v_max, lim_x.a_max,
                       lim_x.j_max) < 0:
        return PLAN_FAILED
    if trajectory_plan(tr_y, 0.0, y_start, 0.0, 0.0, y_goal, lim_y.v_max, lim_y.a_max,
                       lim_y.j_max) < 0:
        return PLAN_FAILED

    # states
    q = x_start  # master belt position
    vq = 0.0
    compliant = has_panel and lat.stiffness > 0.0
    ys = np.full(2, y_start)  # slide positions and velocities
    vys = np.zeros(2)
    if coupled and compliant:
        ys[other] += lat.initial_offset if other == 1 else -lat.initial_offset
    yp = 0.5 * (ys[0] + ys[1]) if coupled else y_start  # panel (spring equilibrium)
    vyp = 0.0
    y_meas = np.zeros(2)
    vref_y = np.zeros(2)
    vref_y_prev = np.zeros(2)
    m_act = np.zeros(2)  # actual torques [N m]
    f_act = np.zeros(2)  # actual forces [N]
    ix = np.zeros(2)  # velocity-controller integrators
    iy = np.zeros(2)
    sl_s = np.zeros(2)  # slip states (see SlipParams)
    sl_sd = np.zeros(2)
    eps = np.zeros(2)
    eps_d = np.zeros(2)
    eps_dd = np.zeros(2)
    vref_x_prev = 0.0
    v_belt = np.zeros(2)
    m_cmd = np.zeros(2)
    f_cmd = np.zeros(2)
    # camera (4.2.2)
    cams = np.zeros(1, dtype=CAMERA)
    cs = cams[0]
    sv_steps = max(int(np.floor(cam.sample_time / ts + 0.5)), 1)
    dv_steps = int(np.floor(cam.delay / ts + 0.5))
    camera_start(cs, int(np.floor(a.camera_phase / ts + 0.5)))
    refresh = ctl.update_rule == RULE_REFRESH
    xp_prev = quantise(x_start, cam.resolution)  # the panel at the set-point change (line 3)

    updates = 0
    peak_m = 0.0
    peak_f = 0.0
    x_confirmed = False
    positioned = False
    t_pos = 0.0
    n_max = int(np.floor(act.max_duration / ts + 0.5))
    status = TIMEOUT
    rows = 0
    k = 0
    for k in range(n_max + 1):
        t = k * ts
        # ---- trajectory generator (Algorithm 6, lines 11-13) --------------------------
        xt, vt, at = trajectory_sample(tr_x, t)
        yt, vyt, ayt = trajectory_sample(tr_y, t)
        x_done = t >= tr_x.t0 + tr_x.duration
        y_done = t >= tr_y.duration
        x_p = q + eps[master]
        xr_meas = quantise(q, q_x)
        for i in range(2):
            y_meas[i] = quantise(ys[i], q_y)

        # ---- camera and trajectory updating (4.2.2, Algorithm 6 lines 6-10) ------------
        cam_sample = np.nan
        cam_used = np.nan
        upd = 0.0
        visible = False
        if cam_on:
            visible = camera_sees(x_p, a.panel_length, cam.view_1, cam.view_2)
            cam_sample = camera_take(cs, k, t, visible, x_p, xr_meas, cam.resolution,
                                     a.camera_dropout, a.camera_seed, sv_steps, dv_steps)
            while camera_ready(cs, k):
                xp_meas, xr_then, taken = camera_deliver(cs)
                e_x = xr_then - xp_meas  # e_x(t - T_dv) = x_r - x_p, line 7
                cam_used = xp_meas
                # corrected end point: the belt has to go e_x further than the panel must
                # (the sign of Algorithm 6 line 9 read physically, see positioning.py)
                new_target = x_goal + e_x
                on_target = camera_confirms(taken, tr_x.t0 + tr_x.duration, xp_meas, x_goal,
                                            tol, cam.resolution)
                replan = abs(new_target - tr_x.target) > ctl.update_deadband
                if refresh:
                    # Algorithm 6, line 6: every new position of a moving panel re-plans
                    # (4.2.2: "whenever there is a new absolute position"), unless it shows
                    # the action positioned (6.4: Figure 6.8's third sample)
                    moved = abs(xp_meas - xp_prev) > 0.5 * cam.resolution
                    replan = not on_target and (moved or replan)
                xp_prev = xp_meas
                if replan:
                    x_confirmed = False
                    # line 8: smooth continuation from the reference's current state
                    if trajectory_replan(tr_x, t, xt, vt, at, new_target, lim_x.v_max,
                                         lim_x.a_max, lim_x.j_max) < 0:
                        return PLAN_FAILED
                    x_done = False
                    updates += 1
                    upd = 1.0
                    positioned = False
                else:
                    x_confirmed = on_target
        if not cam_on or not visible:
            x_confirmed = encoder_confirms(x_done, xr_meas, tr_x.target, vq, tol,
                                           act.rest_velocity)

        # ---- end of the action: positioned, then settling (6.2) ------------------------
        y_ok = lateral_on_target(y_done, y_meas, vys, master, coupled, y_goal, tol,
                                 act.rest_velocity)
        if not positioned and x_confirmed and y_ok:
            positioned = True
            t_pos = t
        if positioned and t >= t_pos + act.settling_time - SETTLE_EPS:
            # the controllers are switched off only if the encoders still agree (assumption)
            if y_ok and abs(xr_meas - tr_x.target) <= tol:
                status = OK
            else:
                positioned = False

        # ---- position controllers (Figure 4.1) ---------------------------------------
        vref_x = position_reference(ctl.velocity_feedforward_x, vt, ctl.position_gain_x,
                                    xr_meas, xt)
        aff_x = reference_derivative(vref_x, vref_x_prev, ts)
        vref_x_prev = vref_x

        # belt velocities
        v_belt[master] = vq
        if coupled:
            v_belt[other] = vq + eps_d[master] - eps_d[other]
        # ---- velocity controllers: PI + feedforward; master-slave in x (4.1) -----------
        e_master = 0.0  # the master's velocity error and integral part of this step
        i_master = 0.0
        for i in range(2):
            if not (i == master or coupled):
                continue
            # x: the slave gets the master's reference v_t,1 - e_v,1 (4.1) and shares the
            # master's torque (ControllerParams.slave_integral_share / _proportional_share):
            # the integral part wholly, so that the slip difference of the belts is not
            # integrated into a torque pair working against each other (6.2), and most of
            # the proportional part; coupled => master = 0 comes first in this loop
            e = vref_x - v_belt[i]
            if coupled and i == other:
                e_p, i_part = slave_inputs(e, ix[i], e_master, i_master,
                                           ctl.slave_integral_share,
                                           ctl.slave_proportional_share)
            else:
                e_p, i_part = e, ix[i]
                e_master = e
                i_master = ix[i]
            u, ix[i] = velocity_pi(mnom_x, ctl.feedforward_x, aff_x, ctl.velocity_kp_x, e_p,
                                   i_part, ctl.velocity_ki_x, e, ix[i], ts, f_lim_x)
            m_cmd[i] = u * r
            # y: both tables follow the same trajectory independently (4.1)
            vref_y[i] = position_reference(ctl.velocity_feedforward_y, vyt,
                                           ctl.position_gain_y, y_meas[i], yt)
            aff_y = reference_derivative(vref_y[i], vref_y_prev[i], ts)
            vref_y_prev[i] = vref_y[i]
            ey = vref_y[i] - vys[i]
            f_cmd[i], iy[i] = velocity_pi(mnom_y, ctl.feedforward_y, aff_y, ctl.velocity_kp_y,
                                          ey, iy[i], ctl.velocity_ki_y, ey, iy[i], ts,
                                          f_lim_y)

        # ---- record -------------------------------------------------------------------
        if record:
            record_row(trace[rows], t, xt, vt, at, yt, vyt, ayt, master, coupled, has_panel,
                       q, x_p, vq, eps, eps_d, v_belt, ys, vys, yp, m_act, f_act, cam_sample,
                       cam_used, upd, tr_x.target, y_goal)
            rows += 1
        if status == OK:
            break

        # ---- plant: actuators, slip, mechanics over one T_s ----------------------------
        for _ in range(nsub):
            for i in range(2):
                if i == master or coupled:
                    m_act[i] = actuator_lag(m_act[i], m_cmd[i], alpha_x)
                    f_act[i] = actuator_lag(f_act[i], f_cmd[i], alpha_y)
                    peak_m = max(peak_m, abs(m_act[i]))
                    peak_f = max(peak_f, abs(f_act[i]))
            if slip_on:
                w = slip_blend(at, vt, sl.blend_power)
                for i in range(2):
                    if i == master or coupled:
                        ti = tab[i]
                        u_s = slip_rate_law(ti.gain_accel, ti.gain_brake, ti.noise_weight,
                                            ti.noise_omega, ti.noise_phase, w, a.slip_load,
                                            sl.noise_ratio, noise_bound[i], t, at)
                        sl_s[i], sl_sd[i], _, eps[i], eps_d[i], eps_dd[i] = slip_step(
                            sl_s[i], sl_sd[i], u_s, sl.filter_time, cap, dt)
            # x (5.4a, 5.4b)
            q, vq = longitudinal_step(q, vq, coupled, m_act[master], m_act[other], r, mp, jm,
                                      eps_d[master], eps_d[other], eps_dd[master],
                                      eps_dd[other], tab[master], tab[other], v_stribeck,
                                      mass_x, dt)
            # y (5.4c)
            if compliant:
                # option: the panel on a lateral spring-damper to each clamping slide
                f_panel = 0.0
                for i in range(2):
                    if i == master or coupled:
                        ys[i], vys[i], fs = lateral_compliant_step(
                            ys[i], vys[i], yp, vyp, f_act[i], lat.stiffness, lat.damping,
                            slide, s.table.slide_mass, dt)
                        f_panel += fs
                vyp_new = vyp + f_panel / mp * dt
                yp += 0.5 * (vyp + vyp_new) * dt
                vyp = vyp_new
            else:
                fy_ext = f_act[master] + (f_act[other] if coupled else 0.0)
                y, vy_new = lateral_rigid_step(ys[master], vys[master], fy_ext, n_belts, slide,
                                               mass_y, dt)
                ys[0] = ys[1] = yp = y
                vys[0] = vys[1] = vyp = vy_new

    x_p = q + eps[master]
    write_result(res, k * ts, (x_p if has_panel else q) - x_goal,
                 (yp if has_panel else ys[master]) - y_goal, updates, peak_m, peak_f,
                 s.actuator.nominal_torque, s.actuator.nominal_force, k * nsub, status == OK,
                 max(tr_x.t0 + tr_x.duration, tr_y.duration), positioned, t_pos, rows)
    return status


@njit(cache=True, nogil=True)  # (the plant computes actions ahead on a thread: ActionRunner)
def run_drawn_action(settings, mode: int, x_start: float, y_start: float, x_goal: float,
                     y_goal: float, panel_mass: float, panel_length: float, drawn: bool,
                     high_draw, gains, normals, uniforms, seed: np.uint64, record: bool,
                     trace, result) -> int:
    """:func:`run_action` of the action that :func:`._params.pack_action` packs from these
    inputs and draws (one call from Python per action)."""
    action = np.empty(1, dtype=ACTION)
    pack_action(settings, action, mode, x_start, y_start, x_goal, y_goal, panel_mass,
                panel_length, drawn, high_draw, gains, normals, uniforms, seed)
    return run_action(settings, action, record, trace, result)
