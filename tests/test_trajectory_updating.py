"""When a camera sample re-plans the trajectory (4.2.2, Algorithm 6; 6.4).

``ControllerParams.update_rule = "refresh"`` is Algorithm 6 as the thesis states it: every new
absolute position of a moving panel (line 6: ``x_p(t - T_dv) != x_p(t - T_sv - T_dv)``) is a
trajectory update (line 9), except the sample that shows the action positioned (6.4: "only
after the third absolute position measurement is received ... the positioning action is
finished").  The checks below read the samples off the 1 ms trace, independently of the
kernel's bookkeeping.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.config import ControlParams
from linesim.control import simulate_positioning

#: Experiment 1 of 6.4 (Figures 6.6/6.7): 3 m, 20 kg panel over 0.9 m at half clamping
#: pressure, the current panel position used (T_dv = 0).
EXPERIMENT_1 = dict(slip={"clamping_pressure": 0.5}, camera={"delay": 0.0})
START, GOAL = -0.25, 0.65


def _experiment_1(rule: str, seed: int):
    params = ControlParams(**EXPERIMENT_1, controller={"update_rule": rule})
    r = simulate_positioning("table1", (START, 0.2), (GOAL, 0.2), panel_mass=20.0,
                             panel_length=3.0, params=params, rng=np.random.default_rng(seed),
                             record=True)
    return r, params


def _samples(r, params):
    """The delivered camera samples: time, position, updated, moved since the previous one."""
    t, xp, updated, moved, _ = _samples_confirming(r, params)
    return t, xp, updated, moved


def _samples_confirming(r, params):
    """:func:`_samples` and whether each sample confirms the panel on target (6.4): taken
    with the reference at rest (its trajectory over) and within the tolerance narrowed by
    half the camera resolution."""
    d = r.trace
    used = d[d["camera_used"].notna()]
    res = params.camera.resolution
    xp = used["camera_used"].to_numpy()
    before = np.concatenate([[np.floor(START / res + 0.5) * res], xp[:-1]])
    moved = np.abs(xp - before) > 0.5 * res
    at_rest = (used["v_t"].to_numpy() == 0.0) & (used["a_t"].to_numpy() == 0.0)
    confirms = at_rest & (np.abs(xp - GOAL) <= params.action.tolerance - 0.5 * res)
    return used["t"].to_numpy(), xp, used["updated"].to_numpy(), moved, confirms


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_every_new_position_of_a_moving_panel_replans_until_the_action_is_positioned(seed):
    r, params = _experiment_1("refresh", seed)
    assert r.confirmed and abs(r.error_x) <= params.action.tolerance
    t, xp, updated, moved, confirms = _samples_confirming(r, params)
    before = t < r.positioned_time - 1e-9
    # Algorithm 6, line 6: each sample of a moving panel before the action is positioned,
    # unless it confirms the panel on target (it re-plans nothing; if the panel then slips
    # out of the band while settling, a later sample re-plans and the action is positioned
    # anew, after it: seed 695)
    assert updated[before & moved & ~confirms].all()
    assert not updated[confirms].any()
    # the sample that shows the panel positioned re-plans nothing (6.4, Figure 6.8)
    at = np.isclose(t, r.positioned_time)
    assert at.sum() == 1 and not updated[at].any()
    assert abs(xp[at][0] - GOAL) <= params.action.tolerance
    assert r.updates == int(updated.sum())


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_0_9_m_move_sampled_every_0_2_s_makes_an_update_per_sample_in_motion(seed):
    """Figure 6.6's structure: a 0.9 m move takes about 1.05 s at 1 m/s, so T_sv = 0.2 s
    samples it 5 or 6 times in motion, each an update, plus the final corrections of the
    panel's forward slip after braking (6.4: "x_t,5 needs to be corrected a final time")."""
    r, params = _experiment_1("refresh", seed)
    t, _, updated, _ = _samples(r, params)
    t_traj0 = 1.047  # 0.9 m, 1 m/s, 7.898 m/s^2, 394.9 m/s^3 (6.1 limits)
    in_motion = int(((t > 0.0) & (t < t_traj0)).sum())
    assert in_motion in (5, 6)
    assert r.updates >= in_motion - 1  # a sample before the panel moved makes none
    assert 5 <= r.updates <= 8


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_the_correction_rule_replans_only_when_the_end_point_moves(seed):
    """linesim's alternative (``update_rule = "correction"``): a sample re-plans only if it
    moves the end point by more than ``update_deadband``; at constant velocity the slip law
    leaves the correction unchanged, so the cruise samples make no update."""
    r_c, params = _experiment_1("correction", seed)
    r_r, _ = _experiment_1("refresh", seed)
    assert r_c.updates < r_r.updates
    d = r_c.trace
    upd = d[d["updated"]]
    ends = np.concatenate([[GOAL], upd["x_target"].to_numpy()])
    assert (np.abs(np.diff(ends)) > params.controller.update_deadband).all()


def test_update_rule_is_checked():
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="update_rule"):
        ControlParams(controller={"update_rule": "always"})
