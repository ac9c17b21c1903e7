"""The compiled pieces of the positioning loop on their own (linesim.control._*): the
parameter record generated from the control models, quantisation, the camera's delay queue,
the controllers, the actuator lag, friction with stiction and the mechanics, each against
an independent reference (a closed form, a hand computation, a plain-Python model)."""

from __future__ import annotations

import collections
import math
from typing import Any, Literal, get_args

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from linesim.config._base import Model, Param
from linesim.config.control import ControlParams
from linesim.control import _camera as C
from linesim.control import _controller as R
from linesim.control import _plant as P
from linesim.control._params import (
    SETTINGS,
    TABLE,
    literal_code,
    model_dtype,
    pack_model,
    pack_settings,
)
from linesim.control._trajectory import (
    TRAJECTORY,
    sample_kernel,
    trajectory_plan,
    trajectory_replan,
    trajectory_sample,
)
from linesim.motion import p2p_trajectory

# ---------------------------------------------------------------------------------------
# the settings record


def _leaves(data: dict, prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], Any]]:
    """Every leaf of a model dump, by its path (independent of the record generator)."""
    out = []
    for key, value in data.items():
        if isinstance(value, dict):
            out += _leaves(value, prefix + (key,))
        else:
            out.append((prefix + (key,), value))
    return out


def _distinct(model: BaseModel, counter: list[int]) -> BaseModel:
    """A copy of ``model`` whose every leaf differs from the model's and from every other
    leaf (built without validation: only the packing is under test)."""
    cls = type(model)
    values: dict[str, Any] = {}
    for name, info in cls.model_fields.items():
        default = getattr(model, name)
        counter[0] += 1
        n = counter[0]
        if isinstance(default, BaseModel):
            values[name] = _distinct(default, counter)
        elif isinstance(default, bool):
            values[name] = not default
        elif isinstance(default, int):
            values[name] = default + n
        elif isinstance(default, float):
            values[name] = default + 1000.0 + 0.5 * n
        elif isinstance(default, tuple):
            values[name] = tuple(float(v) + 1000.0 + n + 0.25 * i for i, v in enumerate(default))
        elif isinstance(default, str):
            choices = get_args(info.annotation)
            values[name] = next(c for c in choices if c != default)
        else:  # pragma: no cover - a new kind of field: the record test must learn it
            raise AssertionError(f"{cls.__name__}.{name}: unexpected default {default!r}")
    return cls.model_construct(**values)


def _field(rec: Any, path: tuple[str, ...]) -> Any:
    for key in path:
        assert key in rec.dtype.names, f"{'.'.join(path)} is not in the kernel's record"
        rec = rec[key]
    return rec


def _model_at(cls: type[BaseModel], path: tuple[str, ...]) -> tuple[type[BaseModel], str]:
    for key in path[:-1]:
        cls = cls.model_fields[key].annotation  # type: ignore[assignment]
    return cls, path[-1]


def test_every_model_leaf_is_in_the_settings_record_with_its_value():
    params = _distinct(ControlParams(), [0])
    rec = np.zeros(1, SETTINGS)[0]
    pack_model(params, rec)
    leaves = _leaves(params.model_dump())
    # every section of the control models, the limits and every leaf below them
    assert {p[0] for p, _ in leaves} == {"table", "friction_x", "friction_y", "actuator",
                                         "slip", "camera", "controller", "action", "lateral",
                                         "limits"}
    assert len(leaves) > 60
    for path, value in leaves:
        got = _field(rec, path)
        if isinstance(value, str):
            cls, name = _model_at(ControlParams, path)
            assert got == get_args(cls.model_fields[name].annotation).index(value), path
        elif isinstance(value, tuple | list):
            assert np.array_equal(got, value), path
        else:
            assert got == value and type(got.item()) is type(value), path


def test_the_record_has_no_field_the_models_lack():
    names = set()

    def walk(dtype: np.dtype, prefix: str) -> None:
        for n in dtype.names:
            sub = dtype.fields[n][0]
            if sub.names:
                walk(sub, f"{prefix}{n}.")
            else:
                names.add(f"{prefix}{n}")

    walk(model_dtype(ControlParams), "")
    leaves = {".".join(p) for p, _ in _leaves(ControlParams().model_dump())}
    assert names == leaves


def test_a_field_added_to_a_model_reaches_the_record_by_name():
    class Extra(Model):
        gain: float = Param(2.5, doc="a gain", source="test")
        steps: int = Param(3, doc="steps", source="test")
        on: bool = Param(True, doc="flag", source="test")
        kind: Literal["a", "b"] = Param("b", doc="kind", source="test")
        band: tuple[float, float] = Param((1.0, 2.0), doc="band", source="test")

    class Outer(Model):
        extra: Extra = Extra()
        rate: float = Param(0.5, doc="rate", source="test")

    rec = np.zeros(1, model_dtype(Outer))[0]
    pack_model(Outer(), rec)
    assert rec["rate"] == 0.5 and rec["extra"]["gain"] == 2.5 and rec["extra"]["steps"] == 3
    assert rec["extra"]["on"] and rec["extra"]["kind"] == 1 == literal_code(Extra, "kind", "b")
    assert list(rec["extra"]["band"]) == [1.0, 2.0]


def test_a_field_without_a_record_type_is_an_error_naming_it():
    class Odd(Model):
        name: str = Param("x", doc="a name", source="test")

    with pytest.raises(TypeError, match=r"Odd\.name: a field of type"):
        model_dtype(Odd)


def test_derived_settings_follow_the_models():
    params = ControlParams(actuator={"torque_limit_ratio": 1.5}, slip={"clamping_pressure": 0.5})
    arr = pack_settings(params)
    d = arr[0]["derived"]
    assert not arr.flags.writeable
    assert d["inertia_at_belt"] == pytest.approx(0.015 / 0.036**2)
    assert d["torque_limit"] == pytest.approx(1.5 * 8.7)
    assert d["force_limit"] == pytest.approx(1.5 * 560.0)
    assert d["encoder_step_x"] == pytest.approx(1 / 5.4e4)
    assert d["slip_cap"] == pytest.approx(0.006)
    # breakaway 40 % / 60 % of M_n at the belt (6.1)
    assert d["belt_normal"][0] == pytest.approx(0.4 * 8.7 / 0.036)
    assert d["belt_high"][0] == pytest.approx(0.6 * 8.7 / 0.036)
    assert tuple(d["slide"]) == (14.0, 11.2, 0.01, 112.0)


# ---------------------------------------------------------------------------------------
# measurements


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-3.0, 3.0), k=st.integers(0, 6))
def test_quantise_rounds_to_the_nearest_step(x, k):
    step = (1e-4, 1e-5, 1.8518518518518518e-05, 1e-3, 0.25, 0.1, 2.0)[k]
    q = C.quantise(x, step)
    n = round(q / step)
    assert q == pytest.approx(n * step, abs=1e-12)  # a multiple of the step
    assert abs(q - x) <= 0.5 * step * (1 + 1e-9)  # the nearest one
    assert C.quantise(x, 0.0) == x  # no quantisation


def test_quantise_hand_values():
    assert C.quantise(0.00123, 1e-4) == pytest.approx(0.0012)
    assert C.quantise(0.00125, 1e-4) == pytest.approx(0.0013)  # halves round up
    assert C.quantise(-0.00126, 1e-4) == pytest.approx(-0.0013)


@pytest.mark.parametrize("x, length, seen", [
    (-0.34, 0.1, True), (-0.36, 0.1, False), (-0.1, 0.1, True), (0.1, 0.1, False),
    (0.176, 0.1, True), (2.0, 2.5, True), (2.0, 1.5, False), (0.3, 1.0, True)])
def test_camera_sees_the_panel_when_its_extent_overlaps_a_view(x, length, seen):
    # 5.2.2: views [-0.350, -0.175] and [0.175, 0.350]; the panel spans [x - L, x]
    view_1, view_2 = np.array([-0.350, -0.175]), np.array([0.175, 0.350])
    ref = any(max(x - length, lo) <= min(x, hi) for lo, hi in (view_1, view_2))
    assert C.camera_sees(x, length, view_1, view_2) == ref == seen


def _camera():
    return np.zeros(1, C.CAMERA)[0]


def test_camera_queue_delivers_each_sample_after_the_delay_in_order():
    # samples every 200 steps from step 37, delivered 100 steps later (T_sv 0.2, T_dv 0.1)
    cam = _camera()
    C.camera_start(cam, 37)
    ts = 1e-3
    taken, delivered = [], []
    for k in range(2000):
        x = 0.001 * k
        m = C.camera_take(cam, k, k * ts, True, x, x + 1e-3, 1e-4, 0.0, np.uint64(0), 200, 100)
        if not math.isnan(m):
            taken.append((k, m))
        while C.camera_ready(cam, k):
            xp, xr, t_taken = C.camera_deliver(cam)
            delivered.append((k, xp, xr, t_taken))
    assert [k for k, _ in taken] == list(range(37, 2000, 200))
    assert [k for k, *_ in delivered] == [k + 100 for k, _ in taken if k + 100 < 2000]
    for (k, m), (_, xp, xr, t_taken) in zip(taken, delivered, strict=False):
        assert xp == m == pytest.approx(C.quantise(0.001 * k, 1e-4))
        assert xr == 0.001 * k + 1e-3 and t_taken == k * ts


def test_camera_queue_against_a_plain_python_fifo():
    rng = np.random.default_rng(5)
    for _ in range(20):
        sv, dv = int(rng.integers(1, 30)), 0
        dv = int(rng.integers(0, 7 * sv + 1))
        dropout = float(rng.choice([0.0, 0.3, 1.0]))
        seed = np.uint64(rng.integers(2**53))
        cam = _camera()
        first = int(rng.integers(0, sv))
        C.camera_start(cam, first)
        ref: collections.deque = collections.deque()
        n = 0
        for k in range(600):
            visible = bool(rng.random() < 0.8)
            x = float(rng.uniform(-1, 1))
            got = C.camera_take(cam, k, k * 1e-3, visible, x, -x, 0.0, dropout, seed, sv, dv)
            expect = math.nan
            if k >= first and (k - first) % sv == 0:
                lost = dropout > 0.0 and C.uniform_draw(seed, n) < dropout
                n += 1
                if visible and len(ref) < C.QUEUE and not lost:
                    ref.append((k + dv, x, -x, k * 1e-3))
                    expect = x
            assert (math.isnan(got) and math.isnan(expect)) or got == expect
            while C.camera_ready(cam, k):
                assert ref and ref[0][0] <= k
                assert C.camera_deliver(cam) == ref.popleft()[1:]
            assert not (ref and ref[0][0] <= k)
        if dropout == 1.0:
            assert n > 0 and cam["n_sample"] == n and not ref


def test_lost_sample_draws_are_uniform_and_reproducible():
    u = np.array([C.uniform_draw(np.uint64(12345), n) for n in range(20000)])
    assert np.all((u >= 0) & (u < 1))
    assert abs(u.mean() - 0.5) < 0.01 and abs(u.var() - 1 / 12) < 0.003
    assert C.uniform_draw(np.uint64(12345), 7) == u[7]
    assert C.uniform_draw(np.uint64(12346), 7) != u[7]


# ---------------------------------------------------------------------------------------
# controllers (4.1), by hand


def test_position_controller_by_hand():
    # v_ref = k_v v_t - K (x_r - x_t): 1 * 0.5 - 50 * (0.101 - 0.1) = 0.45
    assert R.position_reference(1.0, 0.5, 50.0, 0.101, 0.1) == pytest.approx(0.45)
    # k_v = 0 (the lateral default): only the position error acts
    assert R.position_reference(0.0, 0.5, 20.0, 0.09, 0.1) == pytest.approx(0.2)
    assert R.reference_derivative(0.45, 0.44, 1e-3) == pytest.approx(10.0)


def test_velocity_pi_by_hand():
    # u = m (k_ff a_ff + k_p e_p + I) = 2 (1 * 3 + 10 * 0.5 + 0.2) = 16.4; I += k_i e T_s
    u, i = R.velocity_pi(2.0, 1.0, 3.0, 10.0, 0.5, 0.2, 900.0, 0.5, 0.2, 1e-3, 100.0)
    assert u == pytest.approx(16.4) and i == pytest.approx(0.2 + 0.45)
    # saturated: the command is limited; the integral holds while e drives into the limit
    u, i = R.velocity_pi(2.0, 1.0, 3.0, 10.0, 0.5, 0.2, 900.0, 0.5, 0.2, 1e-3, 10.0)
    assert u == 10.0 and i == 0.2
    # ... and integrates when e leads out of it
    u, i = R.velocity_pi(2.0, 1.0, 30.0, 10.0, 0.5, 0.2, 900.0, -0.5, 0.2, 1e-3, 10.0)
    assert u == 10.0 and i == pytest.approx(0.2 - 0.45)
    u, i = R.velocity_pi(2.0, 1.0, -30.0, 10.0, 0.5, 0.2, 900.0, -0.5, 0.2, 1e-3, 10.0)
    assert u == -10.0 and i == 0.2


def test_slave_inputs_by_hand():
    # shares 1 and 0.75 (the defaults): the master's integral, 3/4 of its error
    e_p, i_part = R.slave_inputs(0.2, 0.1, 0.6, 0.5, 1.0, 0.75)
    assert e_p == pytest.approx(0.2 + 0.75 * 0.4) and i_part == pytest.approx(0.5)
    assert R.slave_inputs(0.2, 0.1, 0.6, 0.5, 0.0, 0.0) == (0.2, 0.1)  # Figure 4.1 verbatim


# ---------------------------------------------------------------------------------------
# actuators, friction, mechanics: closed forms


def test_actuator_lag_is_the_first_order_step_response():
    dt, tau, cmd = 1e-3, 20e-3, 8.0
    alpha = 1.0 - math.exp(-dt / tau)
    m = 0.0
    for n in range(1, 201):
        m = P.actuator_lag(m, cmd, alpha)
        assert m == pytest.approx(cmd * (1 - math.exp(-n * dt / tau)), rel=1e-12)


def _belt(fs, fc, d):
    t = np.zeros(1, TABLE)[0]
    t["breakaway"], t["coulomb"], t["viscous"] = fs, fc, d
    return t


def _alone(q, v, torque, tab, m, dt):
    """One step of a table alone without a panel or slip (the first mode of 5.2.1)."""
    return P.longitudinal_step(q, v, False, torque, 0.0, 0.036, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                               tab, tab, 0.02, m, dt)


def test_belt_under_constant_force_moves_by_the_closed_form_of_coulomb_friction():
    # F_s = F_c = 50 N (no Stribeck dip), no viscous: at rest under 40 N the belt sticks;
    # under 80 N it accelerates at (80 - 50) / m, x = a t^2 / 2 exactly (trapezoid on a
    # linear velocity); released, it decelerates at 50 / m and stays at rest
    m, dt, r = 4.0, 1e-3, 0.036
    tab = _belt(50.0, 50.0, 0.0)
    q, v = _alone(0.0, 0.0, 40.0 * r, tab, m, dt)
    assert (q, v) == (0.0, 0.0)
    q, v = 0.0, 0.0
    a = (80.0 - 50.0) / m
    for n in range(1, 501):
        q, v = _alone(q, v, 80.0 * r, tab, m, dt)
        assert v == pytest.approx(a * n * dt, rel=1e-12)
        assert q == pytest.approx(0.5 * a * (n * dt) ** 2, rel=1e-9)
    v0, q0 = v, q
    stop = v0 / (50.0 / m)  # time to rest [s]
    for _ in range(int(stop / dt) + 20):
        q, v = _alone(q, v, 0.0, tab, m, dt)
    assert v == 0.0
    assert q - q0 == pytest.approx(v0**2 / (2 * 50.0 / m), rel=2e-3)


def test_viscous_belt_approaches_the_exponential_closed_form():
    # F_s = F_c = 0, d = 100 N s/m: m v' = F - d v, v(t) = F/d (1 - exp(-d t / m))
    m, dt, r, f, d = 4.0, 1e-4, 0.036, 20.0, 100.0
    tab = _belt(0.0, 0.0, d)
    q, v = 0.0, 0.0
    for _ in range(2000):
        q, v = _alone(q, v, f * r, tab, m, dt)
    t = 2000 * dt
    assert v == pytest.approx(f / d * (1 - math.exp(-d * t / m)), rel=1e-3)


def test_stribeck_breakaway_then_coulomb_level():
    # the kinetic friction equals the breakaway force as v -> 0 and F_c + d v at speed
    f = P.kinetic_friction
    assert f(1e-9, 96.0, 84.0, 0.02, 157.0) == pytest.approx(96.0)
    assert f(1.0, 96.0, 84.0, 0.02, 157.0) == pytest.approx(84.0 + 157.0)
    assert f(-1.0, 96.0, 84.0, 0.02, 157.0) == pytest.approx(-(84.0 + 157.0))


def test_rigid_slides_share_the_force_and_the_friction():
    # two slides, 2 x 14 N breakaway: 20 N holds, 40 N accelerates (40 - 2 F_kin) / m
    slide = np.array([14.0, 14.0, 0.01, 0.0])
    assert P.lateral_rigid_step(0.1, 0.0, 20.0, 2, slide, 260.0, 1e-3) == (0.1, 0.0)
    y, v = P.lateral_rigid_step(0.1, 0.0, 40.0, 2, slide, 260.0, 1e-3)
    assert v == pytest.approx((40.0 - 28.0) / 260.0 * 1e-3)


def test_slip_stays_within_its_cap_and_follows_the_filter():
    cap, tf, dt, u = 0.003, 0.02, 1e-3, 0.01
    s = sd = 0.0
    for n in range(1, 400):
        s, sd, sdd, eps, eps_d, _ = P.slip_step(s, sd, u, tf, cap, dt)
        assert sd == pytest.approx(u * (1 - (1 - dt / tf) ** n), rel=1e-9)  # Euler filter
        assert abs(eps) < cap and eps == pytest.approx(cap * math.tanh(s / cap))


# ---------------------------------------------------------------------------------------
# trajectories


def test_trajectory_record_samples_the_motion_planner():
    tr = np.zeros(1, TRAJECTORY)[0]
    assert trajectory_plan(tr, 0.25, 0.1, 0.0, 0.0, 0.7, 1.0, 7.898, 394.9) >= 0
    ref = p2p_trajectory(0.1, 0.7, 1.0, 7.898, 394.9)
    assert tr["duration"] == pytest.approx(ref.duration, abs=1e-12)
    ts = np.linspace(0.0, ref.duration + 0.1, 37)
    rx, rv, ra, _ = ref.sample(ts)
    for i, t in enumerate(ts):
        x, v, a = trajectory_sample(tr, 0.25 + t)
        assert (x, v, a) == pytest.approx((rx[i], rv[i], ra[i]), abs=1e-12)


def test_the_record_types_are_aligned_structs():
    # numba reads the records in place: every nested record is an aligned struct
    for dt in (SETTINGS, TABLE, C.CAMERA, TRAJECTORY):
        assert dt.isalignedstruct


def test_trajectory_record_samples_bit_for_bit_like_the_motion_kernel():
    # the stored phase states reproduce sample_kernel exactly, also for trajectories
    # re-planned from a sampled state (Algorithm 6 line 8) and after their end
    rng = np.random.default_rng(11)
    tr = np.zeros(1, TRAJECTORY)[0]
    for _ in range(40):
        x0, x1 = rng.uniform(-0.5, 1.5, 2)
        assert trajectory_plan(tr, 0.0, x0, 0.0, 0.0, x1, 1.0, 7.898, 394.9) >= 0
        t_up = rng.uniform(0.0, tr["duration"])
        x, v, a = trajectory_sample(tr, t_up)
        assert trajectory_replan(tr, t_up, x, v, a, x1 + rng.uniform(-0.01, 0.01), 1.0, 7.898,
                                 394.9) >= 0
        for t in np.concatenate([[t_up - 1e-3, t_up], t_up + rng.uniform(0, 2.0, 200)]):
            ref = sample_kernel(tr["x0"], tr["v0"], tr["a0"], tr["jerks"], tr["durations"],
                                t - t_up)[:3]
            assert trajectory_sample(tr, t) == ref


@settings(max_examples=300, deadline=None)
@given(w=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
       om=st.lists(st.floats(3.0, 32.0), min_size=3, max_size=3),
       ph=st.lists(st.floats(0.0, 6.3), min_size=3, max_size=3),
       ratio=st.floats(0.0, 1.0), t=st.floats(0.0, 10.0), a_t=st.sampled_from([0.0, -0.0, 2.5]),
       v_t=st.floats(-1.0, 1.0), load=st.floats(0.1, 4.0))
def test_slip_rate_law_equals_its_formula_bit_for_bit(w, om, ph, ratio, t, a_t, v_t, load):
    # u = -c a_t load (1 + r noise), c = g_a w + g_b (1 - w), w = (1 + tanh(a v / b)) / 2,
    # evaluated plainly in Python; the kernel skips the sines while a_t = 0 (same zero)
    blend = 0.05
    w_ref = 0.5 * (1.0 + math.tanh(a_t * v_t / blend))
    assert P.slip_blend(a_t, v_t, blend) == w_ref
    gain = 1e-3 * w_ref + 2e-3 * (1.0 - w_ref)
    noise = 0.0
    for k in range(3):
        noise += w[k] * math.sin(om[k] * t + ph[k])
    ref = -gain * a_t * load * (1.0 + ratio * noise)
    bound = ratio * sum(abs(x) for x in w)
    u = P.slip_rate_law(1e-3, 2e-3, np.array(w), np.array(om), np.array(ph), w_ref, load,
                        ratio, bound, t, a_t)
    assert u == ref and math.copysign(1.0, u) == math.copysign(1.0, ref)


def test_action_draws_are_the_stream_of_one_call_per_quantity():
    # the per-action draws come in three calls of the generator; they equal those of one
    # numpy call per quantity (uniform(lo, hi) = lo + (hi - lo) random())
    from linesim.control.positioning import _action_inputs

    params = ControlParams(camera={"dropout": 0.2}, friction_x={"table2_scale": 1.25})
    d = pack_settings(params)[0]["derived"]
    normal, high = tuple(d["belt_normal"]), tuple(d["belt_high"])
    for seed in range(30):
        for mode in ("table1", "coupled"):
            a = _action_inputs(mode, 0.1, 0.2, 0.5, 0.3, 12.0, 2.0, params,
                               np.random.default_rng(seed))[1][0]
            rng = np.random.default_rng(seed)
            high_draw = rng.random(2) < params.friction_x.high_breakaway_probability
            gains = np.exp(params.slip.variation * rng.standard_normal((2, 2)))
            if mode == "coupled":
                gains[1] = gains[0]
            weights = rng.standard_normal((2, 3)) / np.sqrt(3.0)
            omega = rng.uniform(2 * np.pi * 0.5, 2 * np.pi * 5.0, (2, 3))
            phase = rng.uniform(0.0, 2 * np.pi, (2, 3))
            cam_phase = rng.uniform(0.0, params.camera.sample_time)
            cam_seed = rng.integers(2**53)
            tab = a["tables"]
            for i, scale in enumerate((1.0, 1.25)):
                f = high if high_draw[i] else normal
                assert (tab[i]["breakaway"], tab[i]["coulomb"], tab[i]["viscous"]) == (
                    f[0] * scale, f[1] * scale, f[3] * scale)
                assert tab[i]["gain_accel"] == params.slip.gain_accel * gains[i, 0]
                assert tab[i]["gain_brake"] == params.slip.gain_brake * gains[i, 1]
            assert np.array_equal(tab["noise_weight"], weights)
            assert np.array_equal(tab["noise_omega"], omega)
            assert np.array_equal(tab["noise_phase"], phase)
            assert a["camera_phase"] == cam_phase and a["camera_seed"] == cam_seed
            assert a["camera_dropout"] == 0.2
            assert a["slip_load"] == 12.0 / (10.0 * 1.0 * (2 if mode == "coupled" else 1))
