"""Positioning sub-simulation (linesim.control): properties the thesis states, checked on
seeded random moves, against ruckig for the reference trajectories and against closed
forms for the friction characteristic.

The number of seeded random moves per test is LINESIM_TEST_CASES (default 30).
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.config import RobotLimits
from linesim.config.control import (
    BeltFriction,
    CameraParams,
    ControlParams,
    SlideFriction,
)
from linesim.control import belt_friction_torque, simulate_positioning
from linesim.control._kernel import _karnopp

CASES = int(os.environ.get("LINESIM_TEST_CASES", "30"))
TOL = 1e-3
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
def test_property_table1_positions_within_tolerance(x0, x1, y0, y1, mass, seed):
    r = simulate_positioning("table1", (x0, y0), (x1, y1), panel_mass=mass, panel_length=1.0,
                             rng=np.random.default_rng(seed))
    assert r.confirmed
    assert abs(r.error_x) <= TOL and abs(r.error_y) <= TOL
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


def test_without_slip_no_update_changes_the_target():
    params = ControlParams(slip={"enabled": False})
    rng = np.random.default_rng(5)
    samples = 0
    for _ in range(CASES):
        case = _random_move(rng)
        case["params"] = params
        r = _run(case, rng=rng, record=True)
        d = r.trace
        samples += int(d.camera_used.notna().sum())
        assert r.updates == 0
        assert not d.updated.any()
        assert np.all(d.x_target.values == case["target"][0])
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


def test_coupled_tables_never_push_against_each_other_in_x():
    rng = np.random.default_rng(13)
    for _ in range(CASES):
        case = _random_move(rng, "coupled")
        case["params"] = ControlParams(
            slip={"clamping_pressure": rng.uniform(0.5, 1.0)},
            friction_x={"table2_scale": rng.uniform(0.8, 1.2)},
        )
        d = _run(case, rng=rng, record=True).trace
        m1, m2 = d.M_r1.values, d.M_r2.values
        # opposite signs only around zero crossings, where the smaller torque is tiny;
        # the tables never work against each other with a significant torque (6.2)
        opposite = m1 * m2 < 0.0
        assert np.all(np.minimum(np.abs(m1), np.abs(m2))[opposite] < 0.1 * M_N)
        f1, f2 = d.F_r1.values, d.F_r2.values
        assert np.all(f1 * f2 >= 0.0)


def test_master_slave_velocities_agree_up_to_slip():
    rng = np.random.default_rng(17)
    d = _run(_random_move(rng, "coupled"), rng=rng, record=True).trace
    # x_r2 = x_p - eps_2 and x_r1 = x_p - eps_1 (5.3): the belts differ only by the slip
    assert np.allclose(d.x_r1 - d.x_r2, d.eps_x2 - d.eps_x1, atol=1e-12)
    assert np.max(np.abs(d.x_r1 - d.x_r2)) < 1e-3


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
    assert _karnopp(0.0, 99.0, 0.0, 100.0, 20.0, 1e-3) == (0.0, 0.0)
    v, a = _karnopp(0.0, 120.0, 0.0, 100.0, 20.0, 1e-3)
    assert a == pytest.approx(1.0) and v == pytest.approx(1e-3)
    # sliding into a zero crossing ends at rest, not reversed
    v, _ = _karnopp(1e-4, 0.0, 100.0, 100.0, 20.0, 1e-3)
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
        (dict(fidelity="exact"), "fidelity must be 'dynamic' or 'kinematic'"),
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
