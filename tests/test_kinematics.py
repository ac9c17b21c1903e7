"""Conveyor motion profiles (5.2.1: maximum velocity v_gamma, rise time T_gamma)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from linesim.plant.kinematics import conveyor_duration, conveyor_position, conveyor_time_at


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
