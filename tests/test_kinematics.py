"""Conveyor motion profiles (5.2.1: maximum velocity v_gamma, rise time T_gamma) and the
plant's time-optimal move durations (3.38-3.44)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.plant.kinematics import (
    P2P,
    conveyor_duration,
    conveyor_position,
    conveyor_time_at,
    p2p_duration,
)


@given(d=st.floats(1e-4, 5.0), v=st.floats(0.05, 2.0), rise=st.floats(0.0, 2.0),
       frac=st.floats(0.0, 1.0))
def test_time_at_inverts_position(d, v, rise, frac):
    t = conveyor_time_at(frac * d, d, v, rise)
    assert 0.0 <= t <= conveyor_duration(d, v, rise) + 1e-12
    assert float(conveyor_position(t, d, v, rise)) == pytest.approx(frac * d, abs=1e-9)


@given(d=st.floats(1e-4, 5.0), v=st.floats(0.05, 2.0), rise=st.floats(0.0, 2.0))
def test_profile_limits(d, v, rise):
    total = conveyor_duration(d, v, rise)
    t = np.linspace(0, total, 2001)
    x = conveyor_position(t, d, v, rise)
    assert x[0] == 0.0 and x[-1] == pytest.approx(d)
    vel = np.diff(x) / np.diff(t)
    assert vel.max() <= v * (1 + 1e-6) + 1e-9
    assert (vel >= -1e-9).all()


def test_trapezoid_duration():
    # 1.45 m at 0.5 m/s with 0.2 s ramps: 1.45 / 0.5 + 0.2
    assert conveyor_duration(1.45, 0.5, 0.2) == pytest.approx(3.1)
    # too short to reach v: triangular, 2 sqrt(d / a)
    assert conveyor_duration(0.01, 0.5, 0.2) == pytest.approx(2 * np.sqrt(0.01 / 2.5))


# -- the plant's kinematic positioning: the compiled closed form's floats in plain Python ---
_LIMITS = st.tuples(st.floats(0.05, 5.0), st.floats(0.5, 100.0), st.floats(5.0, 5000.0))


@settings(max_examples=60, deadline=None)
@given(limits=_LIMITS, distances=st.lists(st.one_of(
    st.floats(-12.0, 12.0), st.floats(-1e-3, 1e-3), st.just(0.0), st.just(-0.0)),
    min_size=1, max_size=50))
def test_p2p_duration_equals_the_compiled_kernel_bit_for_bit(limits, distances):
    from linesim.motion import p2p_duration_scalar

    for d in distances:
        assert p2p_duration(d, *limits) == p2p_duration_scalar(d, *limits), (d, limits)


@settings(max_examples=60, deadline=None)
@given(limits=_LIMITS, distances=st.lists(st.one_of(
    st.floats(-12.0, 12.0), st.floats(-1e-3, 1e-3), st.just(0.0), st.just(-0.0)),
    min_size=1, max_size=50))
def test_p2p_of_one_axis_equals_p2p_duration_bit_for_bit(limits, distances):
    """:class:`P2P` (the limits' terms computed once) gives :func:`p2p_duration`'s floats."""
    axis = P2P(*limits)
    for d in distances:
        assert axis(d) == p2p_duration(d, *limits), (d, limits)


def test_p2p_duration_bit_for_bit_over_a_shift_of_moves():
    """The thesis's axis limits (Table 6.x, the defaults) over many moves of all sizes."""
    from linesim.config import ControlParams
    from linesim.motion import p2p_duration_scalar

    lim = ControlParams().limits
    d = np.random.default_rng(3).uniform(-3.0, 3.0, 20_000)
    d[::7] *= 1e-3  # short moves (Cases 2 and 3)
    for axis in (lim.x.as_tuple(), lim.y.as_tuple()):
        got = [p2p_duration(float(v), *axis) for v in d]
        want = [p2p_duration_scalar(float(v), *axis) for v in d]
        assert got == want
        assert [P2P(*axis)(float(v)) for v in d] == want


@settings(max_examples=100, deadline=None)
@given(mode=st.sampled_from(["table1", "table2", "coupled", "empty1", "empty2"]),
       start=st.tuples(st.floats(-2.0, 4.0), st.floats(0.0, 0.6)),
       target=st.tuples(st.floats(-2.0, 4.0), st.floats(0.0, 0.6)),
       settling=st.floats(0.0, 0.5))
def test_kinematic_positioner_equals_the_control_sub_simulation(mode, start, target,
                                                                settling):
    from linesim.config import ControlParams, apply_overrides
    from linesim.control import simulate_positioning
    from linesim.plant.robot.positioning import kinematic_positioner

    control = apply_overrides(ControlParams(), {"action.settling_time": settling})
    rng = np.random.default_rng(0)
    want = simulate_positioning(mode, start, target, panel_mass=10.0, panel_length=2.0,
                                params=control, fidelity="kinematic", rng=rng)
    got = kinematic_positioner(control)(mode, start, target, panel_mass=10.0,
                                        panel_length=2.0, fidelity="kinematic", rng=rng)
    assert (got.duration, got.error_x, got.error_y, got.updates, got.confirmed) == (
        want.duration, want.error_x, want.error_y, want.updates, want.confirmed)
    assert rng.random() == np.random.default_rng(0).random()  # no draw taken
