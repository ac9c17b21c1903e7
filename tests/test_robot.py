"""The patching robot's state machines (5.1) as a DES: the thesis scenario and invariants."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robot_helpers import kinematic_positioner, noisy_positioner, sample_times

from linesim.config import (
    ConfigError,
    ControlParams,
    RobotConfig,
    RobotScenario,
    load_model,
    parse_model,
)
from linesim.plant import (
    DeadlockError,
    RobotJob,
    RobotStep,
    Table1State,
    Table2State,
    job_from_patches,
    panel_positions,
    run_robot_scenario,
    sensor_signals,
    simulate_robot,
    zone_of,
)

ROOT = Path(__file__).resolve().parents[1]
FIG53 = ROOT / "configs" / "fig5_3.yaml"


def _frames(run, cfg=None):
    frames = run.frames()
    frames.update(sensor_signals(frames, cfg=cfg))
    return frames


@pytest.fixture(scope="module")
def fig53():
    scenario = load_model(FIG53, RobotScenario)
    run = run_robot_scenario(scenario, positioner=kinematic_positioner)
    return scenario, run, _frames(run, scenario.robot)


# -- the thesis scenario (5.2.2) ---------------------------------------------------------

def test_fig53_panel2_patches_follow_the_thesis_account(fig53):
    _, _, frames = fig53
    p2 = frames["patches"].query("panel == 'panel2'").sort_values("start")
    # 5.2.2: "XY-Table 1 approaches Patch Position 1. Positions 2 and 3 are processed in
    # the Coupled States, which leaves Position 4 to XY-Table 2."
    assert p2["x"].tolist() == [0.10, 0.80, 0.50, 2.95]
    assert p2["done_by"].tolist() == ["table1", "coupled", "coupled", "table2"]
    assert frames["patches"].query("panel == 'panel1'").empty


def test_fig53_five_kinds_of_stops(fig53):
    _, _, frames = fig53
    st_ = frames["states"]

    def visited(component, state):
        return not st_[(st_.component == f"robot.{component}") & (st_.state == int(state))].empty

    assert visited("table1", Table1State.FEED_IN)  # 1: feed-in
    assert visited("table2", Table2State.COUPLED_ENTER)  # 2: entering coupled positioning
    assert visited("table2", Table2State.COUPLED_EXIT)  # 3: leaving coupled positioning
    assert visited("table2", Table2State.MOVE_OUT)  # 4: move-out
    for comp, state in (("table1", Table1State.PATCH), ("table2", Table2State.COUPLED_PATCH),
                        ("table2", Table2State.PATCH)):
        assert visited(comp, state)  # 5: patching


def test_fig53_camera_intervals_overlap(fig53):
    _, _, frames = fig53
    cams = frames["cameras"]
    for panel in ("panel1", "panel2", "panel3"):  # noqa: B007 (used in the queries)
        c1 = cams.query("panel == @panel and camera == 'camera1'")
        c2 = cams.query("panel == @panel and camera == 'camera2'")
        assert len(c1) >= 1 and len(c2) >= 1
        # 5.2.2: "The intervals [t_c1s, t_c1e] and [t_c2s, t_c2e] overlap."
        assert c2["start"].min() < c1["end"].max()


def test_fig53_panel1_camera1_interval_matches_geometry(fig53):
    scenario, _, frames = fig53
    cfg = scenario.robot
    cam = frames["cameras"].query("panel == 'panel1' and camera == 'camera1'").iloc[0]
    t = np.array([cam.start, cam.end])
    x = panel_positions(frames["motion"], "panel1", t, cfg=cfg)
    # t_c1s: front reaches -0.350 m; t_c1e: rear end leaves at -0.175 m (5.2.2)
    view = scenario.control.camera.view_1
    assert x[0] == pytest.approx(view[0], abs=2e-3)
    assert x[1] - 1.0 == pytest.approx(view[1], abs=2e-3)


# -- invariants --------------------------------------------------------------------------

def check_invariants(jobs: list[RobotJob], run, cfg: RobotConfig | None = None) -> None:
    cfg = cfg or RobotConfig()
    frames = _frames(run, cfg)
    t = sample_times(run.end, 0.005)
    fronts = {j.panel: panel_positions(frames["motion"], j.panel, t, cfg=cfg) for j in jobs}
    lengths = {j.panel: j.length for j in jobs}
    # never two panels under the tool (x = 0)
    under = sum(((x >= 0) & (x - lengths[p] <= 0)).astype(int) for p, x in fronts.items())
    assert under.max() <= 1
    # panels never overlap along the line (front of a later panel behind the rear of the
    # one ahead), in feed order
    order = [j.panel for j in jobs]
    left_at = dict(zip(frames["sides"]["panel"], frames["sides"]["left"], strict=True))
    for a, b in zip(order, order[1:], strict=False):
        on_line = t < left_at[a]  # until ``a`` has left on Conveyor 2
        gap = (fronts[a] - lengths[a]) - fronts[b]
        assert np.nanmin(gap[on_line]) > -1e-9, f"{b} runs into {a}"
    # every patch of every program done exactly once, in order, by the right table(s)
    patches = frames["patches"]
    for job in jobs:
        done = patches[patches.panel == job.panel].sort_values("start")
        expected = [s for s in job.steps if s.kind == "patch"]
        assert done["order"].tolist() == [s.patch for s in expected]
        assert done["done_by"].tolist() == [s.mode for s in expected]
    # patching actions never overlap (one tool)
    p = patches.sort_values("start")
    assert (p["start"].to_numpy()[1:] >= p["end"].to_numpy()[:-1] - 1e-12).all()
    # every panel that enters leaves, in order
    left = frames["sides"].sort_values("left")
    assert left["panel"].tolist() == order
    # XY-Table 2 clamps only after the handshake: while in Coupled Enter, with table 1
    # holding the same panel positioned at Handover Position 1
    states = frames["states"]
    sig = frames["signals"]
    for row in sig[(sig.signal == "robot.table2.clp") & (sig.value == 1.0)].itertuples():
        s2 = _state_at(states, "robot.table2", row.time - 1e-9)
        assert s2 == int(Table2State.COUPLED_ENTER)
        s1 = _state_at(states, "robot.table1", row.time - 1e-9)
        assert s1 == int(Table1State.POSITION)
    # utilisation-like sanity: state intervals tile the run for each table
    for comp in ("robot.table1", "robot.table2"):
        s = states[states.component == comp].sort_values("start")
        assert s["start"].iloc[0] == 0.0 and s["end"].iloc[-1] == pytest.approx(run.end)
        np.testing.assert_allclose(s["start"].to_numpy()[1:], s["end"].to_numpy()[:-1])


def _state_at(states: pd.DataFrame, comp: str, t: float) -> int:
    s = states[(states.component == comp) & (states.start <= t) & (states.end > t)]
    assert len(s) == 1
    return int(s.state.iloc[0])


def test_fig53_invariants(fig53):
    scenario, run, _ = fig53
    from linesim.plant import scenario_jobs

    check_invariants(scenario_jobs(scenario), run, scenario.robot)


LENGTHS = [1.015, 1.515, 2.015, 2.515, 3.015]


@st.composite
def panel_jobs(draw):
    n = draw(st.integers(1, 4))
    jobs = []
    for k in range(n):
        length = draw(st.sampled_from(LENGTHS)) if draw(st.booleans()) else draw(
            st.floats(1.015, 3.015))
        m = draw(st.integers(0, 8))
        xs = sorted(draw(st.lists(st.floats(0.02, length - 0.02), min_size=m, max_size=m)))
        ys = draw(st.lists(st.floats(0.02, 0.49), min_size=m, max_size=m))
        x_ho = 0.375
        # within a zone the order is free: shuffle inside each zone
        rng = np.random.default_rng(draw(st.integers(0, 2**16)))
        by_zone = {z: [(x, y) for x, y in zip(xs, ys, strict=True)
                       if zone_of(x, length, x_ho) == z] for z in ("table1", "coupled", "table2")}
        patches = []
        for z in ("table1", "coupled", "table2"):
            grp = by_zone[z]
            patches += [grp[i] for i in rng.permutation(len(grp))]
        jobs.append(job_from_patches(f"p{k}", length, 0.515, draw(st.floats(4, 20)), patches))
    return jobs


#: Examples of the property runs below: a few in the fast lane (``-m "not slow"``), the full
#: count in the whole suite, which runs both.
FAST_EXAMPLES = {"random": 4, "kinematic": 3, "dynamic": 1}


@pytest.mark.parametrize("examples", [pytest.param(25, marks=pytest.mark.slow),
                                      FAST_EXAMPLES["random"]])
def test_invariants_random_panels(examples):
    @settings(max_examples=examples, deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(jobs=panel_jobs(), seed=st.integers(0, 1000))
    def check(jobs, seed):
        run = simulate_robot(jobs, seed=seed, positioner=noisy_positioner)
        check_invariants(jobs, run)

    check()


def test_same_seed_same_event_log():
    scenario = load_model(FIG53, RobotScenario)
    a = run_robot_scenario(scenario, positioner=noisy_positioner, seed=3).frames()
    b = run_robot_scenario(scenario, positioner=noisy_positioner, seed=3).frames()
    c = run_robot_scenario(scenario, positioner=noisy_positioner, seed=4).frames()
    for name in a:
        pd.testing.assert_frame_equal(a[name], b[name])
    assert not a["positioning"]["error_x"].equals(c["positioning"]["error_x"])


def test_watchdog_names_the_states():
    import simpy

    from linesim.plant import Robot

    env = simpy.Environment()
    never = env.event()  # the knowledge repository never answers
    robot = Robot(env, cfg=RobotConfig(watchdog_timeout=100.0), positioner=kinematic_positioner,
                  on_feed_in=lambda job: never)
    robot.feed(job_from_patches("stuck", 2.0, 0.515, 10.0, []))
    with pytest.raises(DeadlockError, match=r"table1 in FEED_IN .*panel stuck.*table2 in IDLE"):
        env.run(until=1000.0)


# -- bad input ---------------------------------------------------------------------------

def test_zones():
    assert zone_of(0.1, 2.0, 0.375) == "table1"
    assert zone_of(0.375, 2.0, 0.375) == "coupled"
    assert zone_of(1.625, 2.0, 0.375) == "coupled"
    assert zone_of(1.7, 2.0, 0.375) == "table2"


def test_patch_order_leaving_a_zone_is_rejected():
    with pytest.raises(ValueError, match=r"patch 1 at x=0.100 m belongs to zone .table1., "
                                         r"after a patch of zone .coupled."):
        job_from_patches("a", 2.0, 0.515, 10.0, [(1.0, 0.2), (0.1, 0.2)])


def test_patch_outside_panel_is_rejected():
    with pytest.raises(ValueError, match=r"patch 0 at \(2.5, 0.2\) lies outside"):
        job_from_patches("a", 2.0, 0.515, 10.0, [(2.5, 0.2)])


def test_handover_must_reach_table2():
    with pytest.raises(ValueError, match="x_ho = 0.1 m must exceed x_lb21"):
        job_from_patches("a", 2.0, 0.515, 10.0, [], x_ho=0.1)


def test_program_steps_validated():
    steps = (RobotStep("ho1", 0.375, 0.25, "table1"), RobotStep("move_out", 2.175, 0.25, "table2"))
    with pytest.raises(ValueError, match="exactly one 'ho2'"):
        RobotJob("a", "top", 2.0, 0.515, 10.0, steps)
    steps = (RobotStep("ho1", 0.375, 0.25, "table1"), RobotStep("ho2", 1.6, 0.25, "table1"),
             RobotStep("move_out", 2.175, 0.25, "table2"))
    with pytest.raises(ValueError, match="must be done by coupled"):
        RobotJob("a", "top", 2.0, 0.515, 10.0, steps)


def test_scenario_errors_name_path_and_line():
    text = "kind: robot\nx_ho: 0.2\npanels:\n  - id: a\n    length: -1\n    colour: red\n"
    with pytest.raises(ConfigError) as exc:
        parse_model(text, RobotScenario, name="s.yaml")
    msg = str(exc.value)
    assert "s.yaml:5: panels.0.length: Input should be greater than 0" in msg
    assert "s.yaml:6: panels.0.colour: unknown key" in msg


def test_duplicate_panel_ids_rejected():
    text = "panels:\n  - {id: a, length: 1}\n  - {id: a, length: 2}\n"
    with pytest.raises(ConfigError, match="repeated: \\['a'\\]"):
        parse_model(text, RobotScenario)


@pytest.mark.parametrize("fidelity, examples", [
    pytest.param("kinematic", 15, marks=pytest.mark.slow),
    pytest.param("dynamic", 4, marks=pytest.mark.slow),
    ("kinematic", FAST_EXAMPLES["kinematic"]), ("dynamic", FAST_EXAMPLES["dynamic"])])
def test_invariants_with_the_control_sub_simulation(fidelity, examples):
    """The same invariants with every action through linesim.control.simulate_positioning."""

    @settings(max_examples=examples, deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(jobs=panel_jobs(), seed=st.integers(0, 1000))
    def check(jobs, seed):
        cfg = RobotConfig()
        run = simulate_robot(jobs, cfg=cfg, seed=seed, fidelity=fidelity)
        check_invariants(jobs, run, cfg)
        pos = run.frames()["positioning"]
        # the sub-simulation confirms every action on the panel within 1 mm (4.2.2); the
        # move-out, which takes the panel out of both cameras' views towards Conveyor 2, is
        # confirmed by the encoders alone, so the belt's slip (at most max_slip, 5.3) stays
        # uncorrected there
        out = (pos["kind"] == "move_out").to_numpy()
        err = np.maximum(pos["error_x"].abs(), pos["error_y"].abs()).to_numpy()
        ctl = ControlParams()
        assert (err[~out] <= 1e-3).all(), pos[~out & (err > 1e-3)]
        assert (err[out] <= ctl.action.tolerance + ctl.slip.max_slip).all(), pos[out]
        if fidelity == "dynamic":
            assert (pos["updates"] >= 0).all()

    check()
