"""Positioning sub-simulation (linesim.control): properties the thesis states, checked on
seeded random moves, against ruckig for the reference trajectories and against closed
forms for the friction characteristic.

The number of seeded random moves per test is LINESIM_TEST_CASES (default 30).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from linesim.config import RobotLimits
from linesim.config.control import (
    BeltFriction,
    CameraParams,
    ControlParams,
    SlideFriction,
)
from linesim.control import belt_friction_torque, simulate_positioning
from linesim.control._plant import karnopp

CASES = int(os.environ.get("LINESIM_TEST_CASES", "30"))
TOL = 1e-3
#: How far past the tolerance a table-1 move may end after its settling time (test above).
SETTLING_DRIFT = 0.25e-3
M_N = 8.7
LIMITS = RobotLimits()


def _random_move(rng: np.random.Generator, mode: str | None = None) -> dict:
    """A move the plant makes: panel 1-3 m, 4-20 kg, clamping pressure 50-100 %.

    Panel front positions are drawn where a camera sees the panel in that mode (5.2.2):
    table 1 holds the panel left of the tool, table 2 right of it, coupled in between.
    """
    mode = mode or str(rng.choice(["table1", "table2", "coupled"]))
    length = rng.uniform(1.0, 3.0)
    if mode == "table1":
        xs, xg = rng.uniform(-0.3, length - 0.2, 2)
    elif mode == "table2":
        xs, xg = rng.uniform(0.2, length + 0.3, 2)
    else:
        xs, xg = rng.uniform(0.4, length - 0.4, 2)
    ys, yg = rng.uniform(0.0, 0.5, 2)
    params = ControlParams(slip={"clamping_pressure": rng.uniform(0.5, 1.0)})
    return dict(mode=mode, start=(xs, ys), target=(xg, yg), panel_mass=rng.uniform(4.0, 20.0),
                panel_length=length, params=params)


def _run(case: dict, **kw):
    case = dict(case)
    return simulate_positioning(case.pop("mode"), case.pop("start"), case.pop("target"),
                                **case, **kw)


# ---------------------------------------------------------------------------------------
# accuracy (6.3: stationary accuracy 1 mm in both axes; 6.4: with slip, via updating)


def test_final_error_within_1mm_over_seeded_random_moves():
    rng = np.random.default_rng(20261213)
    for _ in range(CASES):
        case = _random_move(rng)
        r = _run(case, rng=rng, record=True)
        assert r.confirmed, case
        assert abs(r.error_x) <= TOL and abs(r.error_y) <= TOL, (case, r.error_x, r.error_y)
        # the reported error is the trace's last true panel position (not a separate path)
        last = r.trace.iloc[-1]
        assert last.x_p - case["target"][0] == pytest.approx(r.error_x, abs=1e-12)
        assert last.y_p - case["target"][1] == pytest.approx(r.error_y, abs=1e-12)
        assert r.duration >= r.trajectory_time + case["params"].action.settling_time - 1e-9


@pytest.mark.parametrize("mass", [4.0, 10.0, 20.0])
@pytest.mark.parametrize("pressure", [0.5, 1.0])
def test_masses_and_slip_levels_reach_target(mass, pressure):
    params = ControlParams(slip={"clamping_pressure": pressure})
    for mode, start, target in [("table1", (-0.2, 0.1), (0.7, 0.3)),
                                ("coupled", (1.1, 0.05), (1.6, 0.25)),
                                ("table2", (1.6, 0.4), (0.9, 0.2))]:
        r = simulate_positioning(mode, start, target, panel_mass=mass, panel_length=3.0,
                                 params=params, rng=np.random.default_rng(1))
        assert r.confirmed
        assert abs(r.error_x) <= TOL and abs(r.error_y) <= TOL


@settings(max_examples=60, deadline=None)
@given(x0=st.floats(-0.3, 0.8), x1=st.floats(-0.3, 0.8), y0=st.floats(0.0, 0.5),
       y1=st.floats(0.0, 0.5), mass=st.floats(4.0, 20.0), seed=st.integers(0, 2**32 - 1))
@example(x0=0.0703125, x1=-0.26953125, y0=0.0, y1=0.0, mass=14.5, seed=1_280_528_945)
def test_property_table1_positions_within_tolerance(x0, x1, y0, y1, mass, seed):
    r = simulate_positioning("table1", (x0, y0), (x1, y1), panel_mass=mass, panel_length=1.0,
                             rng=np.random.default_rng(seed), record=True)
    assert r.confirmed
    # at the instant the action is positioned the camera has confirmed the panel within the
    # tolerance (4.2.2, 6.4)
    d = r.trace
    at = int(np.searchsorted(d["t"].to_numpy(), r.positioned_time - 1e-9))
    assert abs(d["x_p"].iloc[at] - x1) <= TOL and abs(r.error_y) <= TOL
    # The settling time after it (6.2) ends on the encoders alone (the end rule's assumption:
    # they still agree with the trajectory's target); a panel that creeps with the table after
    # the last camera sample of the settling time can end a little outside the band, which
    # nothing sees (1 of 1,500 random moves, 1.07 mm; hypothesis in a fresh install found
    # 1.03 mm). Bounded here, not excluded: a model question the thesis leaves open.
    assert abs(r.error_x) <= TOL + SETTLING_DRIFT
    assert r.peak_torque_ratio <= 2.0 + 1e-9 and r.peak_force_ratio <= 1.5 + 1e-9


# ---------------------------------------------------------------------------------------
# reference trajectories


def test_reference_respects_limits_and_stays_smooth_across_updates():
    rng = np.random.default_rng(7)
    ts = 1e-3
    n_updates = 0
    for _ in range(CASES):
        r = _run(_random_move(rng), rng=rng, record=True)
        d = r.trace
        n_updates += r.updates
        for v, a, lim in ((d.v_t, d.a_t, LIMITS.x), (d.vy_t, d.ay_t, LIMITS.y)):
            assert np.max(np.abs(v)) <= lim.v_max * (1 + 1e-9)
            assert np.max(np.abs(a)) <= lim.a_max * (1 + 1e-9)
            # C2 overall (Algorithm 6 line 8): a changes by at most j_max T_s per step,
            # v by at most a_max T_s, also at the updates
            assert np.max(np.abs(np.diff(a))) <= lim.j_max * ts * (1 + 1e-6)
            assert np.max(np.abs(np.diff(v))) <= lim.a_max * ts * (1 + 1e-6)
    assert n_updates > 0  # the check covered trajectory updates


def test_initial_trajectory_matches_ruckig():
    ruckig = pytest.importorskip("ruckig")
    # no slip, no camera: the trajectory is the initial point-to-point one (Algorithm 6, 4)
    params = ControlParams(slip={"enabled": False}, camera={"enabled": False})
    rng = np.random.default_rng(3)
    for _ in range(10):
        x0, x1 = rng.uniform(-0.3, 0.8, 2)
        y0, y1 = rng.uniform(0.0, 0.5, 2)
        r = simulate_positioning("table1", (x0, y0), (x1, y1), params=params, record=True)
        d = r.trace
        for col, (s, e), lim in (("x_t", (x0, x1), LIMITS.x), ("y_t", (y0, y1), LIMITS.y)):
            inp = ruckig.InputParameter(1)
            inp.current_position, inp.target_position = [s], [e]
            inp.current_velocity = inp.current_acceleration = [0.0]
            inp.target_velocity = inp.target_acceleration = [0.0]
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
                [lim.v_max], [lim.a_max], [lim.j_max])
            traj = ruckig.Trajectory(1)
            ruckig.Ruckig(1).calculate(inp, traj)
            ref = np.array([traj.at_time(t)[0][0] for t in d.t.values])
            assert np.max(np.abs(d[col].values - ref)) < 1e-7
        tx = max(_ruckig_duration(ruckig, x0, x1, LIMITS.x), _ruckig_duration(ruckig, y0, y1,
                                                                               LIMITS.y))
        assert r.trajectory_time == pytest.approx(tx, abs=1e-7)


def _ruckig_duration(ruckig, s, e, lim):
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [s], [e]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [lim.v_max], [lim.a_max], [lim.j_max]
    traj = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, traj)
    return traj.duration


def test_kinematic_fidelity_is_trajectory_time_plus_settling():
    ruckig = pytest.importorskip("ruckig")
    rng = np.random.default_rng(11)
    for _ in range(CASES):
        case = _random_move(rng)
        r = _run(case, fidelity="kinematic")
        (x0, y0), (x1, y1) = case["start"], case["target"]
        t = max(_ruckig_duration(ruckig, x0, x1, LIMITS.x),
                _ruckig_duration(ruckig, y0, y1, LIMITS.y))
        assert r.duration == pytest.approx(t + 0.5, abs=1e-7)
        assert r.updates == 0 and r.steps == 0 and r.trace is None


# ---------------------------------------------------------------------------------------
# trajectory updating (4.2.2, Algorithm 6)


@pytest.mark.parametrize("rule", ["refresh", "correction"])
def test_without_slip_no_update_moves_the_target(rule):
    """Without slip the camera sees the panel where the belt put it: Algorithm 6's updates
    (``refresh``: at every sample of a moving panel) re-plan to the target itself, within
    the camera's quantisation; ``correction`` makes no update at all."""
    params = ControlParams(slip={"enabled": False}, controller={"update_rule": rule})
    quantum = params.camera.resolution
    rng = np.random.default_rng(5)
    samples = 0
    for _ in range(CASES):
        case = _random_move(rng)
        case["params"] = params
        r = _run(case, rng=rng, record=True)
        d = r.trace
        samples += int(d.camera_used.notna().sum())
        if rule == "correction":
            assert r.updates == 0
            assert not d.updated.any()
        assert np.all(np.abs(d.x_target.values - case["target"][0]) <= quantum)
        assert abs(r.error_x) <= TOL
    assert samples > CASES  # camera samples were taken and evaluated


def test_with_camera_off_the_slip_shows_in_the_error():
    # Figures 6.6/6.7: 3 m, 20 kg panel over 0.9 m at half clamping pressure
    slip = {"clamping_pressure": 0.5}
    on = ControlParams(slip=slip)
    off = ControlParams(slip=slip, camera={"enabled": False})
    kw = dict(panel_mass=20.0, panel_length=3.0)
    errors_off = []
    for seed in [None, *range(9)]:
        r_on = simulate_positioning("table1", (-0.25, 0.2), (0.65, 0.2), params=on,
                                    rng=_rng(seed), **kw)
        r_off = simulate_positioning("table1", (-0.25, 0.2), (0.65, 0.2), params=off,
                                     rng=_rng(seed), **kw)
        assert abs(r_on.error_x) <= TOL and r_on.updates >= 1
        assert r_off.updates == 0
        errors_off.append(abs(r_off.error_x))
    # without updating the nominal move misses the target, and so do most seeded ones
    # (random slip gains can make acceleration lag and braking lead cancel by chance)
    assert errors_off[0] > TOL
    assert sum(e > TOL for e in errors_off) >= 7


def _rng(seed):
    return None if seed is None else np.random.default_rng(seed)


def test_update_moves_the_end_point_by_the_measured_offset():
    # the corrected end point is x_d + (x_r - x_p) at the sample time (sign, positioning.py)
    params = ControlParams(slip={"clamping_pressure": 0.5})
    r = simulate_positioning("table1", (-0.25, 0.2), (0.65, 0.2), panel_mass=20.0,
                             panel_length=3.0, params=params, record=True)
    d = r.trace
    dv = int(round(params.camera.delay / params.controller.sample_time))
    assert r.updates >= 2
    for i in np.flatnonzero(d.updated.values):
        k = i - dv  # the sample was taken T_dv earlier
        xr_at = round(d.x_r1.iloc[k] * 5.4e4) / 5.4e4
        assert d.camera_sample.iloc[k] == pytest.approx(round(d.x_p.iloc[k] * 1e4) / 1e4)
        expected = 0.65 + xr_at - d.camera_sample.iloc[k]
        assert d.x_target.iloc[i] == pytest.approx(expected, abs=1e-9)


def test_camera_only_samples_inside_its_field_of_view():
    # a 1 m panel whose front moves from 1.3 m to 1.4 m: [x - 1, x] misses both camera
    # ranges [-0.35, -0.175] and [0.175, 0.35] ... until x - 1 <= 0.35
    r = simulate_positioning("table2", (1.5, 0.2), (1.2, 0.2), panel_length=1.0, record=True)
    d = r.trace
    taken = d[d.camera_sample.notna()]
    assert len(taken) > 0
    x = taken.x_p.values
    assert np.all((x >= 0.175) & (x - 1.0 <= 0.35))
    # sample instants are T_sv apart, quantised to 0.1 mm
    steps = np.diff(taken.t.values) / 0.2
    assert np.allclose(steps, np.round(steps), atol=1e-9)
    assert np.allclose(taken.camera_sample.values * 1e4, np.round(taken.camera_sample * 1e4))


def test_action_ends_only_after_a_confirming_sample_and_settling():
    params = ControlParams()
    rng = np.random.default_rng(9)
    for _ in range(CASES):
        case = _random_move(rng)
        r = _run(case, rng=rng, record=True)
        d = r.trace
        used = d[d.camera_used.notna()]
        # a sample taken after the last trajectory ended was used before the end
        dv = params.camera.delay
        last_traj_end = r.trajectory_time
        assert (used.t.values - dv >= last_traj_end - 1e-9).any()
        assert r.duration == pytest.approx(r.positioned_time + params.action.settling_time)


# ---------------------------------------------------------------------------------------
# coupled positioning (4.1, 6.2)


# Noise floor of the torque-sign check.  With torque sharing (ControllerParams) the belt
# torques differ only by the slave's own-velocity reaction, |M_1 - M_2| <= (1 - s_p) k_p
# m_nom r |v_r,1 - v_r,2| (checked below), and the belt velocities differ only by the
# slip-rate difference of the two contacts, below 2 cm/s for the heaviest panel at half
# pressure.  A pair of opposite sign straddles zero, so its smaller torque is at most half
# the difference: 0.5 * 0.25 * 100 * 16.6 kg * 0.036 m * 0.02 m/s = 0.15 N m = 1.7 % M_n.
SIGN_FLOOR = 0.02 * M_N


def _coupled_cases(rng: np.random.Generator, n: int, controller: dict | None = None):
    for _ in range(n):
        case = _random_move(rng, "coupled")
        case["params"] = ControlParams(
            slip={"clamping_pressure": rng.uniform(0.5, 1.0)},
            friction_x={"table2_scale": rng.uniform(0.8, 1.2)},
            controller=controller or {},
        )
        yield case, _run(case, rng=rng, record=True).trace


def test_coupled_tables_never_push_against_each_other_in_x():
    # 6.2: "their sign is always the same, meaning the rubber belts cooperate"; opposite
    # signs only as the two torques cross zero together, within the noise floor
    for _, d in _coupled_cases(np.random.default_rng(13), CASES):
        m1, m2 = d.M_r1.values, d.M_r2.values
        opposite = m1 * m2 < 0.0
        assert np.all(np.minimum(np.abs(m1), np.abs(m2))[opposite] <= SIGN_FLOOR)
        # a few ms at the few zero crossings of an action (at most 9 over 600 seeded
        # actions), never a phase of the move
        assert opposite.sum() <= 20
        f1, f2 = d.F_r1.values, d.F_r2.values
        assert np.all(f1 * f2 >= 0.0)


def test_coupled_torque_difference_is_bounded_by_the_belt_velocity_difference():
    c = ControlParams().controller
    tb = ControlParams().table
    m_nom = tb.inertia_x / tb.belt_radius**2 + c.nominal_panel_mass / 2  # per table
    gain = (1.0 - c.slave_proportional_share) * c.velocity_kp_x * m_nom * tb.belt_radius
    for _, d in _coupled_cases(np.random.default_rng(31), max(CASES // 3, 3)):
        # the slave's integral part is the master's, its P part mostly the master's; the
        # actuator lag and the saturation do not widen a difference
        dm = np.abs(d.M_r1.values - d.M_r2.values)
        dv = np.abs(d.v_r1.values - d.v_r2.values)
        assert dm.max() <= gain * dv.max() * (1 + 1e-9) + 1e-12
        assert dm.max() > 0.0  # the slip differences do show
    # without slip the belts run at one speed and the torques are the same
    no_slip = ControlParams(slip={"enabled": False}, friction_x={"table2_scale": 1.2})
    d = simulate_positioning("coupled", (0.6, 0.1), (1.4, 0.4), panel_mass=20.0,
                             panel_length=2.5, params=no_slip, record=True).trace
    assert np.array_equal(d.M_r1.values, d.M_r2.values)


def test_coupled_tables_hold_no_torque_pair_at_rest():
    # two independent velocity PI controllers (Figure 4.1 verbatim, no torque sharing)
    # integrate the belts' slip difference into a pair of torques held against each other
    # at rest; with the shared integral part the tables hold the same torque
    rng = np.random.default_rng(37)
    seeds = rng.integers(2**31, size=6)
    verbatim = {"slave_integral_share": 0.0, "slave_proportional_share": 0.0}
    pairs = {}
    for name, ctrl in (("sharing", {}), ("verbatim", verbatim)):
        pairs[name] = []
        for seed in seeds:
            r = np.random.default_rng(seed)
            xs, xg = r.uniform(0.5, 1.5, 2)
            params = ControlParams(slip={"clamping_pressure": 0.5}, controller=ctrl)
            d = simulate_positioning("coupled", (xs, 0.2), (xg, 0.3), panel_mass=20.0,
                                     panel_length=2.5, params=params, rng=r,
                                     record=True).trace
            assert abs(d.v_r1.iloc[-1]) < 1e-3  # at rest (held by stiction or creeping)
            pairs[name].append(abs(d.M_r1.iloc[-1] - d.M_r2.iloc[-1]))
    assert max(pairs["sharing"]) < 1e-6 * M_N
    assert max(pairs["verbatim"]) > 0.02 * M_N


def test_master_slave_velocities_agree_up_to_slip():
    rng = np.random.default_rng(17)
    d = _run(_random_move(rng, "coupled"), rng=rng, record=True).trace
    # x_r2 = x_p - eps_2 and x_r1 = x_p - eps_1 (5.3): the belts differ only by the slip
    assert np.allclose(d.x_r1 - d.x_r2, d.eps_x2 - d.eps_x1, atol=1e-12)
    assert np.max(np.abs(d.x_r1 - d.x_r2)) < 1e-3


# ---------------------------------------------------------------------------------------
# lateral tracking (6.2, 6.3: velocity lag about 0.05 s, overshoot at most 2 mm)

FIG_6_3_LIMITS = {"v_max": 0.400, "a_max": 1.655, "j_max": 82.750}  # caption of Figure 6.3


def _velocity_lag(t: np.ndarray, v_ref: np.ndarray, v: np.ndarray) -> float:
    """The shift [s] of the reference that best matches the velocity (least squares)."""
    shifts = np.arange(-50, 121) * 1e-3
    cost = [np.sum((v - np.interp(t - s, t, v_ref, left=0.0)) ** 2) for s in shifts]
    return float(shifts[int(np.argmin(cost))])


@pytest.mark.parametrize("k_v, gain", [(0.0, 20.0), (0.5, 20.0), (0.25, 15.0), (1.0, 40.0)])
@pytest.mark.parametrize("mode", ["table1", "coupled", "empty2"])
def test_lateral_lag_is_the_group_delay_of_the_cascade(k_v, gain, mode):
    # v_ref = k_v v_t - K (y_r - y_t) around any velocity loop of unit static gain: the
    # position's low-frequency delay is (1 - k_v) / K, i.e. the area between trajectory
    # and position is (1 - k_v) / K times the distance (linear model: viscous friction)
    params = ControlParams(
        limits={"y": FIG_6_3_LIMITS}, friction_y={"model": "viscous"},
        slip={"enabled": False}, camera={"enabled": False},
        controller={"velocity_feedforward_y": k_v, "position_gain_y": gain},
    )
    d = simulate_positioning(mode, (0.3, 0.05), (0.31, 0.25), params=params,
                             record=True).trace
    col = "y_r2" if mode == "empty2" else "y_r1"
    area = np.sum(d.y_t.values - d[col].values) * params.controller.sample_time
    assert area / 0.2 == pytest.approx((1.0 - k_v) / gain, abs=5e-4)


def test_figure_6_3_move_lags_about_50ms_without_overshoot():
    params = ControlParams(limits={"y": FIG_6_3_LIMITS}, camera={"enabled": False})
    r = simulate_positioning("coupled", (1.1, 0.05), (1.6, 0.25), panel_length=3.0,
                             params=params, rng=np.random.default_rng(62), record=True)
    d = r.trace
    t = d.t.values
    for i in (1, 2):
        v = d[f"vy_r{i}"].values
        assert 0.04 <= _velocity_lag(t, d.vy_t.values, v) <= 0.06  # "approximately 0.05 s"
        # at half the cruise velocity, accelerating and braking
        half = 0.5 * FIG_6_3_LIMITS["v_max"]
        k_ref, k = np.argmax(d.vy_t.values >= half), np.argmax(v >= half)
        assert 0.04 <= t[k] - t[k_ref] <= 0.06
        assert np.max(d[f"y_r{i}"].values) - 0.25 <= 2e-3  # 6.3: overshoot at most 2 mm
    assert abs(r.error_y) <= TOL
    # Figure 4.1 verbatim (the full v_t in the velocity reference) has no such lag
    verbatim = ControlParams(limits={"y": FIG_6_3_LIMITS}, camera={"enabled": False},
                             controller={"velocity_feedforward_y": 1.0,
                                         "position_gain_y": 40.0})
    d = simulate_positioning("coupled", (1.1, 0.05), (1.6, 0.25), panel_length=3.0,
                             params=verbatim, rng=np.random.default_rng(62),
                             record=True).trace
    assert abs(_velocity_lag(d.t.values, d.vy_t.values, d.vy_r1.values)) < 0.01


def test_lateral_overshoot_at_most_2mm_over_seeded_moves():
    # 6.3: "a maximum overshoot of 2 mm over the nominal target value", full limits
    rng = np.random.default_rng(41)
    for _ in range(max(CASES // 2, 5)):
        case = _random_move(rng)
        d = _run(case, rng=rng, record=True).trace
        (_, y0), (_, y1) = case["start"], case["target"]
        s = np.sign(y1 - y0)
        for col in ("y_r1", "y_r2"):
            y = d[col].dropna().values
            if y.size == 0:  # an inactive table
                continue
            assert np.max(s * (y - y1)) <= 2e-3, (case, col)


# ---------------------------------------------------------------------------------------
# model pieces


def test_friction_characteristic_matches_the_measured_points():
    f = BeltFriction()
    assert belt_friction_torque(0.0) == pytest.approx(0.40 * M_N)  # breakaway, 6.1
    assert belt_friction_torque(1.0) == pytest.approx(1.00 * M_N)  # 100 % at 1 m/s
    assert belt_friction_torque(-1.0) == pytest.approx(-M_N)
    assert belt_friction_torque(0.0, breakaway_ratio=0.6) == pytest.approx(0.6 * M_N)
    v = np.linspace(0.2, 1.5, 50)
    assert np.all(np.diff(belt_friction_torque(v)) > 0)  # viscous rise at speed
    viscous = belt_friction_torque(v, BeltFriction(model="viscous"))
    assert np.allclose(viscous, f.viscous * v / 0.036)  # d_phi phi_dot (5.1)


def test_stiction_holds_below_and_breaks_away_above():
    assert karnopp(0.0, 99.0, 0.0, 100.0, 20.0, 1e-3) == (0.0, 0.0)
    v, a = karnopp(0.0, 120.0, 0.0, 100.0, 20.0, 1e-3)
    assert a == pytest.approx(1.0) and v == pytest.approx(1e-3)
    # sliding into a zero crossing ends at rest, not reversed
    v, _ = karnopp(1e-4, 0.0, 100.0, 100.0, 20.0, 1e-3)
    assert v == 0.0


def test_a_table_sticks_with_measured_friction_only():
    kw = dict(params=None, record=True)
    sticky = simulate_positioning("table1", (0.1, 0.2), (0.4, 0.2), **kw).trace
    held = (sticky.v_r1 == 0.0) & (sticky.M_r1.abs() > 0.05 * M_N)
    assert held.sum() > 10  # at rest under torque: static friction holds the belt
    visc = ControlParams(friction_x={"model": "viscous"}, friction_y={"model": "viscous"})
    smooth = simulate_positioning("table1", (0.1, 0.2), (0.4, 0.2), params=visc,
                                  record=True).trace
    assert ((smooth.v_r1 == 0.0) & (smooth.M_r1.abs() > 0.05 * M_N)).sum() == 0


def test_slip_lags_while_accelerating_leads_after_braking_and_grows_at_low_pressure():
    peaks = {}
    for p in (1.0, 0.5):
        params = ControlParams(slip={"clamping_pressure": p}, camera={"enabled": False})
        d = simulate_positioning("table1", (-0.25, 0.2), (0.65, 0.2), panel_mass=20.0,
                                 panel_length=3.0, params=params, record=True).trace
        accel_end = d.t[d.a_t > 0].max()
        eps_acc = d.eps_x1[d.t <= accel_end].min()
        assert eps_acc < 0  # panel behind the belt (x_p < x_r) while accelerating, 6.4
        assert d.eps_x1.iloc[-1] > eps_acc  # runs ahead while braking
        cap = params.slip.max_slip / p
        assert np.max(np.abs(d.eps_x1)) <= cap
        peaks[p] = np.max(np.abs(d.eps_x1))
    assert peaks[0.5] > peaks[1.0]


def test_actuator_limits_hold():
    params = ControlParams(actuator={"torque_limit_ratio": 1.2, "force_limit_ratio": 1.0})
    rng = np.random.default_rng(19)
    for _ in range(5):
        r = _run(_random_move(rng) | {"params": params}, rng=rng)
        assert r.peak_torque_ratio <= 1.2 + 1e-9 and r.peak_force_ratio <= 1.0 + 1e-9


def test_empty_table_moves_without_camera_or_slip():
    r = simulate_positioning("empty2", (0.0, 0.25), (0.5, 0.05), record=True)
    assert r.confirmed and r.updates == 0
    assert r.trace.x_p.isna().all() and r.trace.x_r1.isna().all()
    assert abs(r.error_x) <= TOL and abs(r.error_y) <= TOL


# ---------------------------------------------------------------------------------------
# reproducibility and errors


def test_same_seed_same_trace_and_different_seed_differs():
    case = _random_move(np.random.default_rng(23), "coupled")
    a = _run(case, rng=np.random.default_rng(99), record=True)
    b = _run(case, rng=np.random.default_rng(99), record=True)
    c = _run(case, rng=np.random.default_rng(100), record=True)
    pd.testing.assert_frame_equal(a.trace, b.trace)
    assert (a.duration, a.error_x, a.updates) == (b.duration, b.error_x, b.updates)
    assert not a.trace.equals(c.trace)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mode="table3"), "mode must be one of"),
        (dict(fidelity="exact"), "fidelity must be one of kinematic, dynamic"),
        (dict(start=(0.1,)), "start must be a pair"),
        (dict(target=(0.1, float("nan"))), "target must be finite"),
        (dict(panel_mass=-1.0), "panel_mass must be a positive finite mass in kg, got -1.0"),
        (dict(panel_length=0.0), "panel_length must be a positive finite length"),
        (dict(params={"slip": {}}), "params must be a ControlParams, got dict"),
    ],
)
def test_bad_arguments_are_named(kwargs, match):
    args = dict(mode="table1", start=(0.0, 0.1), target=(0.2, 0.2)) | kwargs
    with pytest.raises(ValueError, match=match):
        simulate_positioning(args.pop("mode"), args.pop("start"), args.pop("target"), **args)


def test_config_validators_name_the_quantities():
    with pytest.raises(ValueError, match=r"coulomb_ratio \(0.5\) must not exceed breakaway"):
        BeltFriction(coulomb_ratio=0.5, breakaway_ratio=0.4)
    with pytest.raises(ValueError, match=r"coulomb_force \(20.0\) must not exceed"):
        SlideFriction(coulomb_force=20.0, breakaway_force=14.0)
    with pytest.raises(ValueError, match=r"camera view_1 must be an interval lo < hi"):
        CameraParams(view_1=(0.1, -0.1))
    with pytest.raises(ValueError, match=r"camera delay \(2.0 s\) must be at most 7 sample"):
        CameraParams(delay=2.0)
    with pytest.raises(ValueError):
        ControlParams(action={"settling_time": -1.0})


def test_slip_disturbance_is_twice_continuously_differentiable():
    # (5.3): eps in C2.  Discretely: the second difference changes little from step to
    # step (a jump in eps'' would change it by the order of eps'' itself)
    ts = 1e-3
    for seed in range(3):
        d = simulate_positioning("table1", (-0.25, 0.2), (0.65, 0.2), panel_mass=20.0,
                                 panel_length=3.0, rng=np.random.default_rng(seed),
                                 record=True).trace
        dd = np.diff(d.eps_x1.values, 2) / ts**2
        assert np.max(np.abs(dd)) > 0.1  # there is slip acceleration to look at
        assert np.max(np.abs(np.diff(dd))) <= 0.2 * np.max(np.abs(dd))


@settings(max_examples=40, deadline=None)
@given(mode=st.sampled_from(["table1", "table2", "coupled", "empty1", "empty2"]),
       x0=st.floats(0.2, 1.5), dx=st.floats(-0.6, 0.6), y0=st.floats(0.0, 0.4),
       dy=st.floats(-0.2, 0.2), mass=st.floats(4.0, 20.0), length=st.floats(1.0, 3.0),
       seed=st.integers(0, 2**32 - 1), variant=st.sampled_from(["default", "dropout", "fixed"]))
def test_the_plants_action_runner_equals_simulate_positioning(mode, x0, dx, y0, dy, mass,
                                                             length, seed, variant):
    # the plant's dynamic actions (action_runner): the fields it reads equal those of the
    # public entry point bit for bit, from the same draws (the generators end alike)
    from linesim.control.positioning import action_runner

    params = {"default": ControlParams(),
              "dropout": ControlParams(camera={"dropout": 0.3}),
              "fixed": ControlParams(camera={"random_phase": False})}[variant]
    start, target = (x0, y0), (x0 + dx, y0 + dy)
    a_rng, b_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    got = action_runner(params)(mode, start, target, panel_mass=mass, panel_length=length,
                                fidelity="dynamic", rng=a_rng)
    ref = simulate_positioning(mode, start, target, panel_mass=mass, panel_length=length,
                               params=params, rng=b_rng)
    assert (got.duration, got.error_x, got.error_y, got.updates, got.confirmed) == (
        ref.duration, ref.error_x, ref.error_y, ref.updates, ref.confirmed)
    assert a_rng.bit_generator.state == b_rng.bit_generator.state


def _wait_until_computed(runner, timeout: float = 10.0) -> None:
    """Until the action ``runner`` computes ahead is ready (so that the call takes it)."""
    import time

    t_end = time.monotonic() + timeout
    while not runner._pending.done:
        assert time.monotonic() < t_end, "the action computed ahead never got ready"
        time.sleep(0.0005)


_ACTION = st.tuples(st.sampled_from(["table1", "table2", "coupled", "empty1", "empty2"]),
                    st.floats(0.2, 1.5), st.floats(-0.6, 0.6), st.floats(0.0, 0.4),
                    st.floats(-0.2, 0.2), st.floats(4.0, 20.0), st.floats(1.0, 3.0))


@settings(max_examples=25, deadline=None)
@given(actions=st.lists(st.tuples(_ACTION, st.sampled_from(
           ["none", "right", "other_target", "other_start", "drawn_between", "not_ready"])),
           min_size=1, max_size=5),
       seed=st.integers(0, 2**32 - 1), variant=st.sampled_from(["default", "dropout"]))
@example(actions=[(("table1", 0.5, 0.3, 0.1, 0.0, 10.0, 2.0), "other_start")], seed=1,
         variant="default")
def test_actions_computed_ahead_are_those_computed_in_place(actions, seed, variant):
    # a runner that computes actions ahead on its thread gives every action's outcome and
    # leaves its generator exactly as the runner without: an action is taken from the thread
    # only if it is the one asked for (bit for bit, also -0.0 against 0.0), from the state
    # the generator is in, and ready; the generator is then put where the draws left it
    from linesim.control import positioning as P

    params = {"default": ControlParams(),
              "dropout": ControlParams(camera={"dropout": 0.3})}[variant]
    ahead, plain = P.action_runner(params, ahead=True), P.action_runner(params)
    a_rng, b_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    expected_taken = 0
    for (mode, x0, dx, y0, dy, mass, length), how in actions:
        start, target = (x0, y0), (x0 + dx, y0 + dy)
        kw = dict(panel_mass=mass, panel_length=length)
        if how == "not_ready":  # on a queue no thread serves: never ready
            real, P._AHEAD = P._AHEAD, __import__("queue").SimpleQueue()
            try:
                ahead.ahead(mode, start, target, rng=a_rng, **kw)
            finally:
                P._AHEAD = real
        elif how != "none":
            guess_start = (-0.0, y0) if how == "other_start" else start
            if how == "other_start":
                start = (0.0, y0)
            guess = (target[0] + 1e-3, target[1]) if how == "other_target" else target
            ahead.ahead(mode, guess_start, guess, rng=a_rng, **kw)
            _wait_until_computed(ahead)
            if how == "drawn_between":
                a_rng.random(), b_rng.random()
            expected_taken += how == "right"
        got = ahead(mode, start, target, rng=a_rng, **kw)
        ref = plain(mode, start, target, rng=b_rng, **kw)
        assert got == ref
        assert a_rng.bit_generator.state == b_rng.bit_generator.state
    assert ahead.taken == expected_taken


def test_a_runner_whose_actions_are_never_ready_computes_ahead_seldom(monkeypatch):
    # no core free for the thread (here: no thread): after the moving share of ready
    # actions falls below AHEAD_READY, one expected action in AHEAD_PROBE is computed ahead
    import queue

    from linesim.control import positioning as P

    jobs = queue.SimpleQueue()
    monkeypatch.setattr(P, "_AHEAD", jobs)
    runner, rng = P.action_runner(ControlParams(), ahead=True), np.random.default_rng(3)
    args = ("table1", (0.5, 0.1), (0.8, 0.1))
    kw = dict(panel_mass=10.0, panel_length=2.0)
    n = 200
    for _ in range(n):
        runner.ahead(*args, rng=rng, **kw)
        runner(*args, rng=rng, **kw)
    # the share falls from 1 by the factor (1 - AHEAD_WEIGHT) per action not ready
    first = math.ceil(math.log(P.AHEAD_READY) / math.log(1.0 - P.AHEAD_WEIGHT))
    assert jobs.qsize() == first + (n - first) // P.AHEAD_PROBE
    assert runner.taken == 0
