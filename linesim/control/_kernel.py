"""The compiled 1 ms loop of one positioning action (4.1, 4.2.2, 5.2.1).

Private: :func:`run_action` takes flat float arrays built by :mod:`.positioning` and
returns a status code (numba kernels return codes, the Python wrapper raises).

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
:func:`_karnopp`.  While coupled the second belt's small slip-rate velocity is ignored
in the stick test (its friction is evaluated at its true velocity while sliding).

Actuators: first-order lag ``T M_dot = M_cmd - M`` (Symbols chapter), integrated exactly
per plant step; commands saturate at the configured limits.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from linesim.control._trajectory import plan_kernel, sample_kernel
from linesim.control.friction import kinetic_friction

# --- scalar parameter indices (filled by positioning._pack) ------------------------------
P_TS = 0  # controller sample time T_s [s]
P_SUB = 1  # plant steps per T_s
P_R = 2  # belt radius r_r [m]
P_JM = 3  # J / r^2 [kg], inertia of one drivetrain seen at the belt
P_MR = 4  # slide mass m_r [kg]
P_MP = 5  # panel mass [kg]
P_L = 6  # panel length [m]
P_MN = 7  # nominal torque M_n [N m]
P_FN = 8  # nominal force F_n [N]
P_TX = 9  # actuator time constant x [s]
P_TY = 10  # actuator time constant y [s]
P_MLIM = 11  # torque limit [N m]
P_FLIM = 12  # force limit [N]
P_KX = 13
P_KPX = 14
P_KIX = 15
P_KFFX = 16
P_KY = 17
P_KPY = 18
P_KIY = 19
P_KFFY = 20
P_MPNOM = 21  # nominal panel mass in the feedforward [kg]
P_QX = 22  # encoder step x [m] (0: exact)
P_QY = 23  # encoder step y [m]
P_DEADBAND = 24
P_VX = 25
P_AX = 26
P_JX = 27
P_VY = 28
P_AY = 29
P_JY = 30
P_SLIP_ON = 31
P_SLIP_CAP = 32  # eps cap [m] (already divided by the clamping pressure)
P_SLIP_TF = 33
P_SLIP_BLEND = 34
P_SLIP_LOAD = 35  # m_p / (m_ref p n_belts)
P_NOISE = 36
P_CAM_ON = 37
P_TSV = 38
P_TDV = 39
P_QCAM = 40
P_C1LO = 41
P_C1HI = 42
P_C2LO = 43
P_C2HI = 44
P_CAM_PHASE = 45  # first sample instant [s]
P_TOL = 46
P_SETTLE = 47
P_TMAX = 48
P_FYS = 49
P_FYC = 50
P_FYVS = 51
P_FYD = 52
P_FXVS = 53
P_VREST = 54
P_KLAT = 55  # lateral belt-panel stiffness [N/m] (0: rigid, 5.3)
P_CLAT = 56  # its damping [N s/m]
P_DY2 = 57  # initial y of slide 2 minus slide 1 while coupled [m]
P_CAM_DROP = 58  # probability that a camera sample is lost (issue #8 fault; 0: none)
P_CAM_SEED = 59  # seed of the lost-sample draws (an integer < 2**53, stored exactly)
P_KVX = 60  # share of v_t in the velocity reference, x (1: Figure 4.1 verbatim)
P_KVY = 61  # the same, y
P_SLAVE_I = 62  # share of the master's integral in the slave's x velocity controller
P_SLAVE_P = 63  # share of the master's velocity error in the slave's proportional part
N_P = 64

# --- per-table parameter indices (rows: table 1, table 2) --------------------------------
T_FS = 0  # breakaway force [N]
T_FC = 1  # Coulomb force [N]
T_FD = 2  # viscous [N s/m]
T_GA = 3  # slip gain accelerating [s]
T_GB = 4  # slip gain braking [s]
T_W = 5  # 3 noise weights
T_OM = 8  # 3 noise angular frequencies [rad/s]
T_PH = 11  # 3 noise phases [rad]
N_T = 14

# --- trace columns -----------------------------------------------------------------------
TRACE_COLUMNS = (
    "t", "x_t", "v_t", "a_t", "y_t", "vy_t", "ay_t",
    "x_r1", "x_r2", "v_r1", "v_r2", "x_p", "v_p",
    "y_r1", "y_r2", "vy_r1", "vy_r2", "y_p",
    "M_r1", "M_r2", "F_r1", "F_r2", "eps_x1", "eps_x2",
    "camera_sample", "camera_used", "updated", "x_target", "y_target",
)
(C_T, C_XT, C_VT, C_AT, C_YT, C_VYT, C_AYT, C_XR1, C_XR2, C_VR1, C_VR2, C_XP, C_VP,
 C_YR1, C_YR2, C_VYR1, C_VYR2, C_YP, C_M1, C_M2, C_F1, C_F2, C_E1, C_E2,
 C_CAM, C_CAMU, C_UPD, C_XTG, C_YTG) = range(len(TRACE_COLUMNS))
N_C = len(TRACE_COLUMNS)

# --- result slots ------------------------------------------------------------------------
R_DURATION = 0
R_ERR_X = 1
R_ERR_Y = 2
R_UPDATES = 3
R_PEAK_M = 4
R_PEAK_F = 5
R_STEPS = 6
R_CONFIRMED = 7
R_T_TRAJ = 8  # end of the initial trajectories, max(T_x, T_y) [s]
R_T_POS = 9  # time the action was known positioned [s]
R_ROWS = 10  # trace rows written
N_R = 11

# status codes
OK = 0
TIMEOUT = 1
PLAN_FAILED = -1

MODE_TABLE1 = 0
MODE_TABLE2 = 1
MODE_COUPLED = 2
MODE_EMPTY1 = 3
MODE_EMPTY2 = 4

_QUEUE = 8  # camera samples in flight (T_dv <= 7 T_sv, checked by CameraParams)


@njit(cache=True)
def _uniform(seed: float, n: int) -> float:
    """A uniform [0, 1) draw for sample ``n`` of the stream ``seed`` (SplitMix64).

    A counter-based generator keeps the kernel pure: the draw depends only on the
    (seeded) parameters and the sample number, not on a global random state.
    """
    z = np.uint64(seed) + np.uint64(n + 1) * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _quantise(x: float, step: float) -> float:
    if step <= 0.0:
        return x
    return np.floor(x / step + 0.5) * step


@njit(cache=True)
def _karnopp(v: float, f_ext: float, f_kin: float, f_cap: float, mass: float,
             dt: float) -> tuple[float, float]:
    """One semi-implicit step of a body with stiction; returns ``(v_new, acceleration)``.

    At rest (``v == 0``) the body sticks while ``|f_ext| <= f_cap`` and breaks away against
    the breakaway force otherwise; sliding, the kinetic friction ``f_kin`` (evaluated at
    ``v``) opposes and a zero crossing of the velocity ends in rest (unless there is no
    static friction, ``f_cap == 0``: purely viscous).
    """
    if v == 0.0:
        if abs(f_ext) <= f_cap:
            return 0.0, 0.0
        a = (f_ext - np.copysign(f_cap, f_ext)) / mass
        return a * dt, a
    a = (f_ext - f_kin) / mass
    vn = v + a * dt
    if vn * v < 0.0 and f_cap > 0.0:
        return 0.0, -v / dt
    return vn, a


@njit(cache=True)
def _slip_rate_law(p, tab, i: int, t: float, a_t: float, v_t: float) -> float:
    """Commanded slip rate u [m/s] of belt ``i`` (see :class:`SlipParams`)."""
    w = 0.5 * (1.0 + np.tanh(a_t * v_t / p[P_SLIP_BLEND]))  # 1 accelerating, 0 braking
    gain = tab[i, T_GA] * w + tab[i, T_GB] * (1.0 - w)
    noise = 0.0
    for k in range(3):
        noise += tab[i, T_W + k] * np.sin(tab[i, T_OM + k] * t + tab[i, T_PH + k])
    return -gain * a_t * p[P_SLIP_LOAD] * (1.0 + p[P_NOISE] * noise)


@njit(cache=True)
def run_action(mode: int, x_start: float, y_start: float, x_goal: float, y_goal: float,
               p, tab, record: bool, trace, out) -> int:
    """Integrate one positioning action at T_s until it ends; fill ``out`` (and ``trace``).

    Returns ``OK``, ``TIMEOUT`` (not confirmed within ``max_duration``; ``out`` holds the
    state at the end) or ``PLAN_FAILED`` (a planner error; ``out`` is unchanged).
    """
    ts = p[P_TS]
    nsub = int(p[P_SUB])
    dt = ts / nsub
    r = p[P_R]
    jm = p[P_JM]
    has_panel = mode <= MODE_COUPLED
    coupled = mode == MODE_COUPLED
    master = 1 if (mode == MODE_TABLE2 or mode == MODE_EMPTY2) else 0
    other = 1 - master
    n_belts = 2 if coupled else 1
    mp = p[P_MP] if has_panel else 0.0
    mass_x = mp + n_belts * jm  # (5.4b)
    mass_y = mp + n_belts * p[P_MR]  # (5.4c)
    mnom_x = jm + (p[P_MPNOM] / n_belts if has_panel else 0.0)
    mnom_y = p[P_MR] + (p[P_MPNOM] / n_belts if has_panel else 0.0)
    f_lim_x = p[P_MLIM] / r
    f_lim_y = p[P_FLIM]
    alpha_x = 1.0 - np.exp(-dt / p[P_TX])
    alpha_y = 1.0 - np.exp(-dt / p[P_TY])
    slip_on = has_panel and p[P_SLIP_ON] > 0.0 and p[P_SLIP_CAP] > 0.0
    cap = p[P_SLIP_CAP]
    cam_on = has_panel and p[P_CAM_ON] > 0.0
    tol = p[P_TOL]

    # trajectories (Algorithm 6, lines 2-4: robot reset to the panel, p2p from rest)
    jx = np.zeros(7)
    dx = np.zeros(7)
    jy = np.zeros(7)
    dy = np.zeros(7)
    if plan_kernel(x_start, 0.0, 0.0, x_goal, p[P_VX], p[P_AX], p[P_JX], jx, dx) < 0:
        return PLAN_FAILED
    if plan_kernel(y_start, 0.0, 0.0, y_goal, p[P_VY], p[P_AY], p[P_JY], jy, dy) < 0:
        return PLAN_FAILED
    tx0 = 0.0  # start of the current x trajectory
    x0 = x_start
    v0 = 0.0
    a0 = 0.0
    tx_len = dx.sum()
    ty_len = dy.sum()
    x_target = x_goal  # current end point of the robot trajectory

    # states
    q = x_start  # master belt position
    vq = 0.0
    compliant = has_panel and p[P_KLAT] > 0.0
    ys = np.full(2, y_start)  # slide positions and velocities
    vys = np.zeros(2)
    if coupled and compliant:
        ys[other] += p[P_DY2] if other == 1 else -p[P_DY2]
    yp = 0.5 * (ys[0] + ys[1]) if coupled else y_start  # panel (spring equilibrium)
    vyp = 0.0
    y_meas = np.zeros(2)
    vref_y = np.zeros(2)
    vref_y_prev = np.zeros(2)
    m_act = np.zeros(2)  # actual torques [N m]
    f_act = np.zeros(2)  # actual forces [N]
    ix = np.zeros(2)  # velocity-controller integrators
    iy = np.zeros(2)
    s = np.zeros(2)  # slip states (see SlipParams)
    sd = np.zeros(2)
    sdd = np.zeros(2)
    eps = np.zeros(2)
    eps_d = np.zeros(2)
    eps_dd = np.zeros(2)
    vref_x_prev = 0.0
    v_belt = np.zeros(2)
    m_cmd = np.zeros(2)
    f_cmd = np.zeros(2)
    # camera queue
    q_avail = np.zeros(_QUEUE, dtype=np.int64)
    q_xp = np.zeros(_QUEUE)
    q_xr = np.zeros(_QUEUE)
    q_taken = np.zeros(_QUEUE)  # capture time [s]
    q_head = 0
    q_len = 0
    sv_steps = max(int(np.floor(p[P_TSV] / ts + 0.5)), 1)
    dv_steps = int(np.floor(p[P_TDV] / ts + 0.5))
    next_sample = int(np.floor(p[P_CAM_PHASE] / ts + 0.5))
    n_sample = 0  # camera clock ticks so far (index of the lost-sample draws)
    p_drop = p[P_CAM_DROP]

    updates = 0
    peak_m = 0.0
    peak_f = 0.0
    x_confirmed = False
    positioned = False
    t_pos = 0.0
    n_max = int(np.floor(p[P_TMAX] / ts + 0.5))
    status = TIMEOUT
    rows = 0
    k = 0
    for k in range(n_max + 1):
        t = k * ts
        # ---- trajectory generator (Algorithm 6, lines 11-13) --------------------------
        xt, vt, at, _ = sample_kernel(x0, v0, a0, jx, dx, t - tx0)
        yt, vyt, ayt, _ = sample_kernel(y_start, 0.0, 0.0, jy, dy, t)
        x_done = t >= tx0 + tx_len
        y_done = t >= ty_len
        x_p = q + eps[master]
        xr_meas = _quantise(q, p[P_QX])
        for i in range(2):
            y_meas[i] = _quantise(ys[i], p[P_QY])

        # ---- camera and trajectory updating (4.2.2, Algorithm 6 lines 6-10) ------------
        cam_sample = np.nan
        cam_used = np.nan
        upd = 0.0
        visible = False
        if cam_on:
            visible = ((x_p >= p[P_C1LO] and x_p - p[P_L] <= p[P_C1HI])
                       or (x_p >= p[P_C2LO] and x_p - p[P_L] <= p[P_C2HI]))
            if k == next_sample:
                next_sample += sv_steps
                # a lost sample (fault, issue #8): the camera delivers nothing this tick
                lost = p_drop > 0.0 and _uniform(p[P_CAM_SEED], n_sample) < p_drop
                n_sample += 1
                if visible and q_len < _QUEUE and not lost:
                    slot = (q_head + q_len) % _QUEUE
                    q_avail[slot] = k + dv_steps
                    q_xp[slot] = _quantise(x_p, p[P_QCAM])
                    q_xr[slot] = xr_meas
                    q_taken[slot] = t
                    q_len += 1
                    cam_sample = q_xp[slot]
            while q_len > 0 and q_avail[q_head] <= k:
                xp_meas = q_xp[q_head]
                e_x = q_xr[q_head] - xp_meas  # e_x(t - T_dv) = x_r - x_p, line 7
                taken = q_taken[q_head]
                q_head = (q_head + 1) % _QUEUE
                q_len -= 1
                cam_used = xp_meas
                # corrected end point: the belt has to go e_x further than the panel must
                # (the sign of Algorithm 6 line 9 read physically, see positioning.py)
                new_target = x_goal + e_x
                if abs(new_target - x_target) > p[P_DEADBAND]:
                    x_confirmed = False
                    x0, v0, a0 = xt, vt, at  # line 8: smooth continuation
                    if plan_kernel(x0, v0, a0, new_target, p[P_VX], p[P_AX], p[P_JX],
                                   jx, dx) < 0:
                        return PLAN_FAILED
                    tx0 = t
                    tx_len = dx.sum()
                    x_target = new_target
                    x_done = False
                    updates += 1
                    upd = 1.0
                    positioned = False
                else:
                    # a sample taken after the trajectory ended confirms the panel on target
                    # (6.4); the band is narrowed by half the camera resolution so that the
                    # true error is within the tolerance
                    x_confirmed = (taken >= tx0 + tx_len - 1e-9
                                   and abs(xp_meas - x_goal) <= tol - 0.5 * p[P_QCAM])
        if not cam_on or not visible:
            # no absolute measurement: the plant only knows the encoder (assumption)
            x_confirmed = (x_done and abs(xr_meas - x_target) <= tol
                           and abs(vq) <= p[P_VREST])

        # ---- end of the action: positioned, then settling (6.2) ------------------------
        y_ok = y_done
        for i in range(2):
            if i == master or coupled:
                y_ok = (y_ok and abs(y_meas[i] - y_goal) <= tol
                        and abs(vys[i]) <= p[P_VREST])
        if not positioned and x_confirmed and y_ok:
            positioned = True
            t_pos = t
        if positioned and t >= t_pos + p[P_SETTLE] - 1e-12:
            # the controllers are switched off only if the encoders still agree (assumption)
            if y_ok and abs(xr_meas - x_target) <= tol:
                status = OK
            else:
                positioned = False
        # ---- position controllers (Figure 4.1): v_ref = k_v v_t - e_v, e_v = K (x_r - x_t);
        # k_v = 1 is Figure 4.1, k_v < 1 gives the lag (1 - k_v) / K of 6.2/6.3 (y default)
        vref_x = p[P_KVX] * vt - p[P_KX] * (xr_meas - xt)
        aff_x = (vref_x - vref_x_prev) / ts  # numerical differentiation (4.1)
        vref_x_prev = vref_x

        # belt velocities
        v_belt[master] = vq
        if coupled:
            v_belt[other] = vq + eps_d[master] - eps_d[other]
        # ---- velocity controllers: PI + feedforward; master-slave in x (4.1) -----------
        e_master = 0.0  # the master's velocity error and integral part of this step
        i_master = 0.0
        for i in range(2):
            active = i == master or coupled
            if not active:
                continue
            # x: the slave gets the master's reference v_t,1 - e_v,1 (4.1) and shares the
            # master's torque (ControllerParams.slave_integral_share / _proportional_share):
            # the integral part wholly, so that the slip difference of the belts is not
            # integrated into a torque pair working against each other (6.2), and most of
            # the proportional part; coupled => master = 0 comes first in this loop
            e = vref_x - v_belt[i]
            if coupled and i == other:
                i_part = ix[i] + p[P_SLAVE_I] * (i_master - ix[i])
                e_p = e + p[P_SLAVE_P] * (e_master - e)
            else:
                i_part = ix[i]
                e_p = e
                e_master = e
                i_master = ix[i]
            u = mnom_x * (p[P_KFFX] * aff_x + p[P_KPX] * e_p + i_part)
            ix_new = ix[i] + p[P_KIX] * e * ts
            if abs(u) > f_lim_x:
                u = np.copysign(f_lim_x, u)
                if e * u <= 0.0:  # conditional integration (anti-windup)
                    ix[i] = ix_new
            else:
                ix[i] = ix_new
            m_cmd[i] = u * r
            # y: both tables follow the same trajectory independently (4.1)
            vref_y[i] = p[P_KVY] * vyt - p[P_KY] * (y_meas[i] - yt)
            aff_y = (vref_y[i] - vref_y_prev[i]) / ts
            vref_y_prev[i] = vref_y[i]
            ey = vref_y[i] - vys[i]
            uy = mnom_y * (p[P_KFFY] * aff_y + p[P_KPY] * ey + iy[i])
            iy_new = iy[i] + p[P_KIY] * ey * ts
            if abs(uy) > f_lim_y:
                uy = np.copysign(f_lim_y, uy)
                if ey * uy <= 0.0:
                    iy[i] = iy_new
            else:
                iy[i] = iy_new
            f_cmd[i] = uy

        # ---- record -------------------------------------------------------------------
        if record:
            row = trace[rows]
            row[C_T] = t
            row[C_XT] = xt
            row[C_VT] = vt
            row[C_AT] = at
            row[C_YT] = yt
            row[C_VYT] = vyt
            row[C_AYT] = ayt
            for i in range(2):
                active = i == master or coupled
                xr_i = q if i == master else x_p - eps[i]
                row[C_XR1 + i] = xr_i if active else np.nan
                row[C_VR1 + i] = v_belt[i] if active else np.nan
                row[C_YR1 + i] = ys[i] if active else np.nan
                row[C_VYR1 + i] = vys[i] if active else np.nan
                row[C_M1 + i] = m_act[i] if active else np.nan
                row[C_F1 + i] = f_act[i] if active else np.nan
                row[C_E1 + i] = eps[i] if (active and has_panel) else np.nan
            row[C_XP] = x_p if has_panel else np.nan
            row[C_VP] = vq + eps_d[master] if has_panel else np.nan
            row[C_YP] = yp if has_panel else np.nan
            row[C_CAM] = cam_sample
            row[C_CAMU] = cam_used
            row[C_UPD] = upd
            row[C_XTG] = x_target
            row[C_YTG] = y_goal
            rows += 1
        if status == OK:
            break

        # ---- plant: actuators, slip, mechanics over one T_s ----------------------------
        for _ in range(nsub):
            tt = t
            for i in range(2):
                if i == master or coupled:
                    m_act[i] += (m_cmd[i] - m_act[i]) * alpha_x
                    f_act[i] += (f_cmd[i] - f_act[i]) * alpha_y
                    peak_m = max(peak_m, abs(m_act[i]))
                    peak_f = max(peak_f, abs(f_act[i]))
            if slip_on:
                for i in range(2):
                    if i == master or coupled:
                        u_s = _slip_rate_law(p, tab, i, tt, at, vt)
                        sdd[i] = (u_s - sd[i]) / p[P_SLIP_TF]
                        sd[i] += sdd[i] * dt
                        s[i] += sd[i] * dt
                        th = np.tanh(s[i] / cap)
                        sech2 = 1.0 - th * th
                        eps[i] = cap * th
                        eps_d[i] = sech2 * sd[i]
                        eps_dd[i] = sech2 * sdd[i] - 2.0 * th * sech2 * sd[i] * sd[i] / cap
            # x
            f_ext = m_act[master] / r - mp * eps_dd[master]
            f_kin = kinetic_friction(vq, tab[master, T_FS], tab[master, T_FC], p[P_FXVS],
                                     tab[master, T_FD])
            f_cap = tab[master, T_FS]
            if coupled:
                f_ext += m_act[other] / r - jm * (eps_dd[master] - eps_dd[other])
                vo = vq + eps_d[master] - eps_d[other]
                f_kin += kinetic_friction(vo, tab[other, T_FS], tab[other, T_FC], p[P_FXVS],
                                          tab[other, T_FD])
                f_cap += tab[other, T_FS]
            vq_new, _ = _karnopp(vq, f_ext, f_kin, f_cap, mass_x, dt)
            q += 0.5 * (vq + vq_new) * dt
            vq = vq_new
            # y
            if compliant:
                # option: the panel on a lateral spring-damper to each clamping slide
                f_panel = 0.0
                for i in range(2):
                    if i == master or coupled:
                        fs = p[P_KLAT] * (ys[i] - yp) + p[P_CLAT] * (vys[i] - vyp)
                        f_panel += fs
                        fk = kinetic_friction(vys[i], p[P_FYS], p[P_FYC], p[P_FYVS], p[P_FYD])
                        vn, _ = _karnopp(vys[i], f_act[i] - fs, fk, p[P_FYS], p[P_MR], dt)
                        ys[i] += 0.5 * (vys[i] + vn) * dt
                        vys[i] = vn
                vyp_new = vyp + f_panel / mp * dt
                yp += 0.5 * (vyp + vyp_new) * dt
                vyp = vyp_new
            else:
                vy = vys[master]
                fy_ext = f_act[master] + (f_act[other] if coupled else 0.0)
                fy_kin = n_belts * kinetic_friction(vy, p[P_FYS], p[P_FYC], p[P_FYVS],
                                                    p[P_FYD])
                vy_new, _ = _karnopp(vy, fy_ext, fy_kin, n_belts * p[P_FYS], mass_y, dt)
                y = ys[master] + 0.5 * (vy + vy_new) * dt
                ys[0] = ys[1] = yp = y
                vys[0] = vys[1] = vyp = vy_new

    t_end = k * ts
    x_p = q + eps[master]
    out[R_DURATION] = t_end
    out[R_ERR_X] = (x_p if has_panel else q) - x_goal
    out[R_ERR_Y] = (yp if has_panel else ys[master]) - y_goal
    out[R_UPDATES] = updates
    out[R_PEAK_M] = peak_m / p[P_MN]
    out[R_PEAK_F] = peak_f / p[P_FN]
    out[R_STEPS] = k * nsub
    out[R_CONFIRMED] = 1.0 if status == OK else 0.0
    out[R_T_TRAJ] = max(tx0 + tx_len, ty_len)
    out[R_T_POS] = t_pos if positioned else np.nan
    out[R_ROWS] = rows
    return status
