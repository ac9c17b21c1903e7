"""Faults and bad days: breakdowns, breaks, positioning failures, lost camera
samples, fingerprinting failures, too-big defects, corrupt scanner data.

Every plant run here uses ``check=True``: the ledger is checked against a census of the
stations at every panel transition, so a lost or duplicated panel fails the test.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from robot_helpers import Result, kinematic_positioner

import linesim
from linesim.api import resolve_layout
from linesim.config import ConfigError, ControlParams, RobotConfig, apply_overrides, parse_model
from linesim.config.plant import PlantLayout
from linesim.control import simulate_positioning
from linesim.plant.faults import draw_duration, fault_rng
from linesim.plant.jobs import job_from_patches
from linesim.plant.robot import simulate_robot

HOURS = 0.4
WARMUP = 0.05


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    """One program cache for the session: every run below uses the same 80 panels."""
    return tmp_path_factory.mktemp("fault_cache") / "programs.sqlite"


def layout(**faults) -> PlantLayout:
    """The envisaged line (robot - turner - robot), one of it, 80 panels in stock."""
    base, _ = resolve_layout("envisaged")
    return apply_overrides(base, {"lines.0.count": 1, "source.count": 80,
                                  **{k.replace("__", "."): v for k, v in faults.items()}})


def run(lay: PlantLayout, cache, seed: int = 3):
    return linesim.run(lay, hours=HOURS, seed=seed, cache=cache, check=True, report=False,
                       warmup=WARMUP)


def accounted(res) -> None:
    """Every panel the scanner took has exactly one fate, or is still in process; the
    ledger at the end agrees (the run's own conservation check passed already)."""
    panels = res.tables["panels"]
    scanned = panels[panels["scanned"].notna()]
    fates = scanned["fate"].value_counts().to_dict()
    assert set(fates) <= {"outbound", "reject", "rework", "in_process"}
    assert sum(fates.values()) == len(scanned)
    assert panels["panel"].is_unique
    gone = scanned[scanned["fate"] != "in_process"]
    assert gone["finished"].notna().all()
    assert gone.loc[gone.fate != "outbound", "reason"].notna().all()


def intervals(states: pd.DataFrame, component: str, name: str) -> list[tuple[float, float]]:
    s = states[(states.component == component) & (states.state_name == name)]
    return [(a, b) for a, b in zip(s["start"], s["end"], strict=True) if b > a]


def inside(t: np.ndarray, spans: list[tuple[float, float]]) -> np.ndarray:
    """Which times lie strictly inside one of the spans."""
    t = np.asarray(t, float)
    hit = np.zeros(t.shape, bool)
    for a, b in spans:
        hit |= (t > a + 1e-9) & (t < b - 1e-9)
    return hit


def work_starts(res, station: str) -> np.ndarray:
    """When ``station`` started a piece of work: state entries of its working states, and
    for a robot every positioning and patching action."""
    tb, st = res.tables, res.tables["states"]
    if ".robot" in station:
        return np.concatenate([
            tb["positioning"].loc[tb["positioning"].station == station, "start"].to_numpy(),
            tb["patches"].loc[tb["patches"].station == station, "start"].to_numpy()])
    working = {"scanning", "identifying", "transfer", "turning"}
    rows = st[(st.component == station) & st.state_name.isin(working)]
    return rows["start"].to_numpy(float)


STATIONS = ("scanner", "line.fingerprinter", "line.robot1", "line.turner1", "line.robot2")


def component(station: str) -> str:
    return f"{station}.flow" if ".robot" in station else station


def with_breakdowns(**extra) -> PlantLayout:
    bd = {"mtbf": 0.08, "mttr": 0.04, "ttr": "lognormal", "ttr_cv": 0.5}
    return layout(scanner__faults={"breakdowns": bd},
                  lines__0__fingerprinter__faults={"breakdowns": bd},
                  lines__0__stations__0__faults={"breakdowns": bd},
                  lines__0__stations__1__faults={"breakdowns": bd},
                  # a constant 9-minute repair outlasts the robot's deadlock watchdog
                  lines__0__stations__2__faults={"breakdowns": {**bd, "ttr": "constant",
                                                                "mttr": 0.15}},
                  lines__0__robot__watchdog_timeout=300.0, **extra)


@pytest.mark.slow
def test_breakdowns_keep_conservation_and_cut_throughput(cache):
    clean = run(layout(lines__0__robot__watchdog_timeout=300.0), cache)
    faulty = run(with_breakdowns(), cache)
    accounted(faulty)
    out_clean = clean.kpis["throughput"]["panels_out"]
    out_faulty = faulty.kpis["throughput"]["panels_out"]
    assert out_faulty < out_clean
    ev = faulty.tables["events"]
    st = faulty.tables["states"]
    for station in STATIONS:
        down = intervals(st, component(station), "down")
        assert down, f"{station} never broke down"
        n_fail = ((ev.component == station) & (ev.event == "breakdown")).sum()
        assert n_fail == len(down)
        # nothing starts on a station while it is down
        assert not inside(work_starts(faulty, station), down).any(), station
        shares = faulty.kpis["state_shares"][component(station)]
        assert shares["down"] > 0
    # the 9-minute constant repairs of robot 2 are exact
    down2 = intervals(st, "line.robot2.flow", "down")
    ends = [b for a, b in down2 if b < faulty.kpis["window"]["end"]]
    assert all(b - a == pytest.approx(540.0) for a, b in down2 if b in ends)
    # a robot that is down is not busy: utilisation (the working share) drops
    assert (faulty.kpis["utilisation"]["line.robot1.flow"]
            < clean.kpis["utilisation"]["line.robot1.flow"])


@pytest.mark.slow
def test_breaks_show_as_states_and_stop_work(cache):
    # plant-wide: a 3-minute break 6 minutes into every 12-minute "shift"; the turner
    # has a calendar of its own without breaks
    cal = {"shift_hours": 0.2, "breaks": [{"start": 0.1, "duration": 0.05}]}
    res = run(layout(calendar=cal,
                     lines__0__stations__1__faults={"calendar": {"breaks": []}}), cache)
    accounted(res)
    st, ev = res.tables["states"], res.tables["events"]
    end = res.kpis["window"]["end"]
    scheduled = [(k * 720.0 + 360.0, k * 720.0 + 540.0) for k in range(4)
                 if k * 720.0 + 360.0 < end]
    for station in ("scanner", "line.fingerprinter", "line.robot1", "line.robot2"):
        brk = intervals(st, component(station), "break")
        starts = ev[(ev.component == station) & (ev.event == "break_start")]
        assert len(brk) == len(starts) >= 1, station
        for a, b in brk:
            # a break begins at the first safe point after its scheduled start and ends on
            # schedule (or at the end of the run)
            sa, sb = next(s for s in scheduled if s[0] <= a + 1e-9 < s[1])
            assert b == pytest.approx(min(sb, end))
            assert a - sa < 60.0  # the longest action (a turn, a scan, a move) is shorter
        assert not inside(work_starts(res, station), brk).any(), station
        assert res.kpis["state_shares"][component(station)]["break"] > 0
    assert not intervals(st, "line.turner1", "break")
    skipped = ev[ev.event == "break_skipped"]
    assert len(skipped) + sum(
        len(intervals(st, component(s), "break"))
        for s in ("scanner", "line.fingerprinter", "line.robot1", "line.robot2")
    ) == 4 * len(scheduled)


@pytest.mark.slow
def test_a_stopped_fingerprinter_takes_no_panel_from_the_buffer(cache):
    """A breakdown or break that comes due while a fingerprinter waits for a panel withdraws
    its request: the buffer hands no panel to a stopped station (two lines, frequent
    breakdowns and a break on both fingerprinters, a scanner slower than the lines so that
    they wait for panels); the other line takes panels meanwhile."""
    bd = {"mtbf": 0.05, "mttr": 0.04, "ttr": "constant"}
    cal = {"shift_hours": 0.2, "breaks": [{"start": 0.1, "duration": 0.03}]}
    res = run(layout(lines__0__count=2, scanner__cycle=30.0, lines__0__fingerprinter__faults={
        "breakdowns": bd, "calendar": cal}), cache)
    accounted(res)
    ev, st = res.tables["events"], res.tables["states"]
    taken = {fp: ev.loc[(ev.component == fp) & (ev.event == "taken_from_buffer"), "time"]
             for fp in ("line1.fingerprinter", "line2.fingerprinter")}
    assert sum(len(t) for t in taken.values()) >= 30
    during_other_stop = 0
    for fp, other in (("line1.fingerprinter", "line2.fingerprinter"),
                      ("line2.fingerprinter", "line1.fingerprinter")):
        stopped = intervals(st, fp, "down") + intervals(st, fp, "break")
        assert intervals(st, fp, "down") and intervals(st, fp, "break"), fp
        assert not inside(taken[fp].to_numpy(), stopped).any(), fp
        during_other_stop += inside(taken[other].to_numpy(), stopped).sum()
    assert during_other_stop > 0


@pytest.mark.slow
def test_a_stopped_turner_takes_no_panel_off_its_infeed(cache):
    """While the turner is down, the robot before it hands on at most one panel (onto the
    turner's infeed, one place), then it blocks: the turner takes none while stopped."""
    bd = {"mtbf": 0.06, "mttr": 0.08, "ttr": "constant"}
    res = run(layout(lines__0__stations__1__faults={"breakdowns": bd}), cache)
    accounted(res)
    ev, st = res.tables["events"], res.tables["states"]
    down = intervals(st, "line.turner1", "down")
    assert len(down) >= 2
    leaves = ev.loc[(ev.component == "line.robot1") & (ev.event == "leave"), "time"].to_numpy()
    per_stop = [int(inside(leaves, [span]).sum()) for span in down]
    assert max(per_stop) == 1, per_stop  # robot 1 keeps working into each stop, then blocks
    turning = intervals(st, "line.turner1", "turning")
    assert not inside(np.array([a for a, _ in turning]), down).any()


@pytest.mark.slow
def test_same_seed_same_results_with_faults(cache):
    lay = with_breakdowns(lines__0__robot__p_unconfirmed=0.02,
                          calendar={"shift_hours": 0.2,
                                    "breaks": [{"start": 0.15, "duration": 0.02}]})
    a, b = run(lay, cache, seed=7), run(lay, cache, seed=7)
    for name in ("events", "states", "patches", "positioning", "panels"):
        pd.testing.assert_frame_equal(a.tables[name], b.tables[name])
    c = run(lay, cache, seed=8)
    ev_a, ev_c = a.tables["events"], c.tables["events"]
    assert not ev_a[ev_a.event == "breakdown"]["time"].reset_index(drop=True).equals(
        ev_c[ev_c.event == "breakdown"]["time"].reset_index(drop=True))


@pytest.mark.slow
def test_faults_off_leave_the_run_unchanged(cache):
    """Fault configs that are present but switched off change nothing, bit for bit."""
    plain = run(layout(), cache, seed=4)
    off = run(layout(scanner__faults={"breakdowns": None},
                     lines__0__robot__p_unconfirmed=0.0, control={"camera": {"dropout": 0.0}},
                     calendar={"shift_hours": 8.0, "breaks": []}), cache, seed=4)
    for name in ("events", "states", "patches", "positioning", "panels"):
        pd.testing.assert_frame_equal(plain.tables[name], off.tables[name])


# -- positioning that does not reach 1 mm ---------------------------------------------------

class Confirmable(Result):
    def __init__(self, duration: float, error_x: float, confirmed: bool) -> None:
        super().__init__(duration, error_x, 0.0, 0)
        self.confirmed = confirmed


class FailAt:
    """A kinematic positioner whose actions to the chosen targets are not confirmed (with
    a 1.5 mm error) the first ``fails[target]`` times, then confirmed."""

    def __init__(self, fails: dict[tuple[float, float], int]) -> None:
        self.fails = fails
        self.count: dict[tuple[float, float], int] = {}

    def __call__(self, mode, start, target, **kw):
        res = kinematic_positioner(mode, start, target, **kw)
        key = (round(target[0], 9), round(target[1], 9))
        n = self.count.get(key, 0)
        self.count[key] = n + 1
        ok = n >= self.fails.get(key, 0)
        return Confirmable(res.duration, 0.0 if ok else 1.5e-3, ok)


PATCHES = [(0.2, 0.2), (0.6, 0.3), (1.0, 0.25), (1.4, 0.3), (1.8, 0.2)]


def key_of(job, patch: int) -> tuple[float, float]:
    s = next(s for s in job.steps if s.patch == patch)
    return (round(s.x, 9), round(s.y, 9))


@pytest.mark.parametrize("retries", [0, 2])
def test_unconfirmed_positioning_retries_then_diverts(retries):
    cfg = RobotConfig(positioning_retries=retries)
    # distinct targets per panel (shifted along y), so failures can be aimed at one panel
    jobs = [job_from_patches(f"p{k}", 2.0, 0.515, 10.0,
                             [(x, y + 0.01 * k) for x, y in PATCHES], cfg=cfg)
            for k in range(3)]
    # p1: its third patch never confirms -> diverted; p2: its second patch confirms on the
    # last allowed attempt -> processed in full
    pos = FailAt({key_of(jobs[1], 2): 10**6, key_of(jobs[2], 1): retries})
    rr = simulate_robot(jobs, cfg=cfg, positioner=pos)
    fr = rr.log.frames()
    ev, patches, sides = fr["events"], fr["patches"], fr["sides"]
    assert sorted(sides["panel"]) == ["p0", "p1", "p2"]  # every panel left the robot
    unconf = ev[ev.event == "positioning_unconfirmed"]
    assert (unconf.panel == "p1").sum() == retries + 1
    assert (unconf.panel == "p2").sum() == retries
    assert unconf.detail.str.contains("error x=1.50 mm").all()
    div = ev[ev.event == "divert"]
    assert list(div.panel) == ["p1"]
    assert "not confirmed within 1 mm" in div.detail.iloc[0]
    assert f"after {retries + 1} attempts" in div.detail.iloc[0]
    assert [j.diverted is not None for j in jobs] == [False, True, False]
    # the diverted panel skipped every patch from the failed one on; the others got all
    assert sorted(patches.loc[patches.panel == "p1", "order"]) == [0, 1]
    assert sorted(patches.loc[patches.panel == "p0", "order"]) == list(range(len(PATCHES)))
    assert sorted(patches.loc[patches.panel == "p2", "order"]) == list(range(len(PATCHES)))
    # after the divert, p1's remaining positions are the special ones only
    p1 = fr["positioning"].query("panel == 'p1'")
    after = p1[p1.start > div.time.iloc[0]]
    assert set(after.kind) <= {"ho1", "ho2", "move_out"} and "move_out" in set(after.kind)


@pytest.mark.slow
def test_injected_positioning_failures_go_to_rework(cache):
    res = run(layout(lines__0__robot__p_unconfirmed=0.03, lines__0__robot__positioning_retries=1),
              cache)
    accounted(res)
    panels, ev, sides = res.tables["panels"], res.tables["events"], res.tables["sides"]
    div = ev[ev.event == "divert"]
    assert len(div) > 0
    rework = panels[panels.reason.fillna("").str.startswith("positioning not confirmed")]
    assert set(rework.fate) == {"rework"}
    finished = set(rework.panel)
    assert finished <= set(div.panel)
    assert set(div.panel) - finished <= set(panels.loc[panels.fate == "in_process", "panel"])
    # a panel diverted on the top robot never reaches the bottom robot
    top = set(div[div.component == "line.robot1"].panel)
    assert not top & set(sides.loc[sides.station == "line.robot2", "panel"])
    # with p = 0.03 and 2 attempts a divert needs two failures in a row: roughly
    # 0.03 of the actions fail once
    n_act = len(res.tables["positioning"])
    n_unconf = (ev.event == "positioning_unconfirmed").sum()
    assert 0.01 < n_unconf / n_act < 0.06


# -- camera samples missing -----------------------------------------------------------------

def params(dropout: float) -> ControlParams:
    return apply_overrides(ControlParams(), {"camera.dropout": dropout})


CASES = int(__import__("os").environ.get("LINESIM_TEST_CASES", "12"))


@pytest.mark.parametrize("dropout", [0.3, 0.8, 1.0])
def test_camera_dropout_ends_within_1mm_or_unconfirmed(dropout):
    prm = params(dropout)
    rng = np.random.default_rng(11)
    tol = prm.action.tolerance
    n_unconfirmed = 0
    for _ in range(CASES):
        mode = rng.choice(["table1", "coupled", "table2"])
        x1 = {"table1": -0.3, "coupled": 0.0, "table2": 1.2}[mode] + rng.uniform(-0.1, 0.1)
        x0 = x1 + rng.uniform(-0.6, 0.6)
        r = simulate_positioning(mode, (x0, 0.3), (x1, 0.3 + rng.uniform(-0.1, 0.1)),
                                 panel_mass=rng.uniform(4, 20), panel_length=2.0, params=prm,
                                 rng=rng, record=True)
        samples = r.trace["camera_sample"].notna().sum()
        if r.confirmed:
            assert abs(r.error_x) <= tol and abs(r.error_y) <= tol
            assert r.duration < prm.action.max_duration
        else:
            n_unconfirmed += 1
            assert r.duration == pytest.approx(prm.action.max_duration, abs=2e-3)
        if dropout == 1.0:
            assert samples == 0
    if dropout == 1.0:
        # the camera sees a 2 m panel in every one of these positions: nothing confirms x
        assert n_unconfirmed == CASES


def test_camera_dropout_loses_the_drawn_share_of_samples():
    """The kernel's lost-sample draws match the configured probability, and dropout 0
    reproduces the fault-free action bit for bit."""
    kw = dict(panel_mass=10.0, panel_length=3.0, record=True)
    clean = simulate_positioning("coupled", (0.8, 0.3), (0.1, 0.3), params=params(0.0),
                                 rng=np.random.default_rng(5), **kw)
    ref = simulate_positioning("coupled", (0.8, 0.3), (0.1, 0.3),
                               rng=np.random.default_rng(5), **kw)
    pd.testing.assert_frame_equal(clean.trace, ref.trace)
    prm = params(0.5)
    prm = apply_overrides(prm, {"action.max_duration": 60.0})
    # an unreachable panel target keeps the camera sampling for the whole minute
    taken = lost = 0
    for seed in range(4):
        r = simulate_positioning("coupled", (0.3, 0.3), (0.3, 0.3), params=prm,
                                 rng=np.random.default_rng(seed), **kw)
        n = int(r.trace["camera_sample"].notna().sum())
        ticks = int(math.floor(r.duration / prm.camera.sample_time))
        taken += n
        lost += ticks - n
    share = lost / (taken + lost)
    assert taken > 0 and share == pytest.approx(0.5, abs=0.1)


def test_camera_dropout_on_the_robot_diverts():
    """Dynamic fidelity with every camera sample lost: the actions the camera would
    confirm time out, are retried, and the panel is diverted with the reason."""
    cfg = RobotConfig(positioning_retries=0)
    job = job_from_patches("c0", 2.0, 0.515, 10.0, [(1.0, 0.25)], cfg=cfg)
    rr = simulate_robot([job], cfg=cfg, control=params(1.0), fidelity="dynamic")
    ev = rr.log.frames()["events"]
    assert (ev.event == "divert").sum() == 1
    assert job.diverted is not None and "within 1 mm" in str(job.diverted)
    assert list(rr.log.frames()["sides"].panel) == ["c0"]


# -- the other faults: fingerprinting, too-big defects, corrupt scanner data ----------------

@pytest.mark.parametrize("on_fail, fate", [("retry", "rework"), ("rework", "rework"),
                                           ("reject", "reject")])
@pytest.mark.slow
def test_fingerprinting_failures(cache, on_fail, fate):
    lay = layout(lines__0__fingerprinter__p_fail=1.0, lines__0__fingerprinter__on_fail=on_fail,
                 lines__0__fingerprinter__retries=2)
    res = run(lay, cache)
    accounted(res)
    panels, ev = res.tables["panels"], res.tables["events"]
    failed = panels[panels.reason == "fingerprinting failed"]
    assert len(failed) > 0 and set(failed.fate) == {fate}
    assert not (panels.fate == "outbound").any()
    per_panel = ev[ev.event == "identification_failed"].groupby("panel").size()
    attempts = 3 if on_fail == "retry" else 1
    assert set(per_panel.loc[list(failed.panel)]) == {attempts}


@pytest.mark.slow
def test_too_big_defects_and_corrupt_data(cache):
    lay = layout(source__corrupt_share=0.2, source__generator__big_share=0.05)
    res = run(lay, cache)
    accounted(res)
    panels = res.tables["panels"]
    corrupt = panels[panels.reason == "corrupt scanner data"]
    assert len(corrupt) > 0 and set(corrupt.fate) == {"rework"}
    rejected = panels[panels.fate == "reject"]
    assert len(rejected) > 0
    assert rejected.reason.str.contains("side (?:top|bottom)").all()
    cats = res.kpis["rejects_by_reason"]
    assert any(k.startswith("reject: ") for k in cats)
    # diverted and rejected panels never reach a robot
    sides = res.tables["sides"]
    assert not (set(corrupt.panel) | set(rejected.panel)) & set(sides.panel)


# -- the fault model's parts ----------------------------------------------------------------

@pytest.mark.parametrize("kind, cv", [("exponential", 1.0), ("lognormal", 0.5),
                                      ("lognormal", 2.0), ("constant", 1.0)])
def test_duration_draws_have_the_configured_mean(kind, cv):
    rng = np.random.default_rng(0)
    x = np.array([draw_duration(rng, kind, 3.0, cv) for _ in range(20000)])
    assert (x > 0).all()
    expected_cv = {"exponential": 1.0, "constant": 0.0}.get(kind, cv)
    se = 3.0 * max(expected_cv, 1e-9) / math.sqrt(x.size)
    assert abs(x.mean() - 3.0) < 5 * se + 1e-12
    if kind == "lognormal":
        assert x.std() / x.mean() == pytest.approx(cv, rel=0.15)


def test_fault_streams_are_per_station_and_seeded():
    a = fault_rng(1, "line.robot1").random(4)
    assert np.array_equal(a, fault_rng(1, "line.robot1").random(4))
    assert not np.array_equal(a, fault_rng(1, "line.robot2").random(4))
    assert not np.array_equal(a, fault_rng(2, "line.robot1").random(4))


BAD = [
    ("calendar: {breaks: [{start: 1, duration: 1}, {start: 1.5, duration: 1}]}\n",
     r"calendar\.breaks\.1: breaks overlap: \(1\.0, 2\.0\) h and \(1\.5, 2\.5\) h"),
    ("calendar: {shift_hours: 2, breaks: [{start: 1.5, duration: 1}]}\n",
     r"ends at 2\.5 h, after the shift of shift_hours = 2\.0 h"),
    ("scanner: {faults: {breakdowns: {mtbf: 0}}}\n",
     r"scanner\.faults\.breakdowns\.mtbf: Input should be greater than or equal to 0\.01 "
     r"\(got 0\); allowed \[0\.01, 100000\] h"),
    ("scanner: {faults: {breakdowns: {ttr: weibull}}}\n",
     r"scanner\.faults\.breakdowns\.ttr: Input should be 'exponential', 'lognormal' or "
     r"'constant'"),
    ("lines:\n  - robot: {p_unconfirmed: 1.5}\n",
     r"lines\.0\.robot\.p_unconfirmed: Input should be less than or equal to 1"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_invalid_fault_configs(text, message):
    with pytest.raises(ConfigError, match=message):
        parse_model(text, PlantLayout, name="<s>")


def test_camera_dropout_has_no_effect_in_kinematic_fidelity():
    """The kinematic model has no camera: the fault is ignored, and says so."""
    cfg = RobotConfig(positioning_retries=0)
    job = job_from_patches("k0", 2.0, 0.515, 10.0, [(1.0, 0.25)], cfg=cfg)
    rr = simulate_robot([job], cfg=cfg, control=params(1.0), fidelity="kinematic")
    ev = rr.log.frames()["events"]
    assert not (ev.event == "divert").any() and job.diverted is None
    note = ev[ev.event == "fault_ignored"]
    assert len(note) == 1 and "no camera" in note.detail.iloc[0]


# -- a station that stops at the very instant a panel reaches it ---------------------------

def _stub_availability(env, log, start: float = 100.0, duration: float = 50.0):
    """A station's availability with one shift break [start, start + duration) s."""
    from linesim.config.plant import BreakConfig, CalendarConfig, StationFaults
    from linesim.plant.faults import Availability

    cal = CalendarConfig(shift_hours=1.0, breaks=[BreakConfig(start=start / 3600,
                                                              duration=duration / 3600)])
    return Availability(env, log, "s", "s", StationFaults(calendar=cal), None,
                        np.random.default_rng(0))


def test_a_panel_arriving_as_the_fingerprinter_stops_waits_in_the_buffer():
    """The break comes due at t = 100 s and a panel reaches the buffer at the same instant
    (the break's process runs first): the fingerprinter takes it only after the break."""
    import types

    import simpy

    from linesim.plant.buffer import Buffer
    from linesim.plant.fingerprinter import Fingerprinter
    from linesim.plant.scheduling import Fifo
    from linesim.record import EventLog

    env, log = simpy.Environment(), EventLog()
    taken = []
    plant = types.SimpleNamespace(env=env, log=log, buffer=Buffer(env, 10, Fifo(), ["L"]),
                                  availability=lambda *a: _stub_availability(env, log),
                                  move=lambda state, where: taken.append(env.now),
                                  finish=lambda *a: None)
    robot = types.SimpleNamespace(  # a first robot with no place for a panel
        inbox=types.SimpleNamespace(reserve=lambda: iter([env.timeout(1e9)])))
    line = types.SimpleNamespace(plant=plant, name="L", robots=[(robot, "top")], state_of={},
                                 rng=np.random.default_rng(1))
    cfg = types.SimpleNamespace(retries=0, t_identify=1.0, p_fail=0.0, on_fail="retry",
                                faults=None)
    Fingerprinter(line, "fp", cfg)

    def producer():
        yield env.timeout(100.0)
        plant.buffer.reserved += 1
        plant.buffer.add(types.SimpleNamespace(panel=types.SimpleNamespace(id="P1"),
                                               predicted=1.0), 1.0)

    env.process(producer())
    env.run(until=200)
    assert taken == [150.0]


def test_a_panel_arriving_as_the_turner_stops_stays_on_its_infeed():
    """The turner's break comes due at t = 100 s as the robot before it puts a panel on the
    infeed (one place): the turner takes it off only after the break, and the next panel
    reaches the infeed only then."""
    import types

    import simpy

    from linesim.plant.turner import Turner
    from linesim.record import EventLog

    env, log = simpy.Environment(), EventLog()
    turned, put = [], []

    def hand_on(state, nxt):
        turned.append((env.now, state.panel.id))
        yield env.timeout(0)

    plant = types.SimpleNamespace(env=env, log=log,
                                  availability=lambda *a: _stub_availability(env, log))
    line = types.SimpleNamespace(plant=plant, hand_on=hand_on)
    t = Turner(line, "turner", types.SimpleNamespace(t_turn=5.0, faults=None))

    def robot_before():
        yield env.timeout(100.0)
        for k in range(3):
            yield t.inbox.put(types.SimpleNamespace(panel=types.SimpleNamespace(id=f"P{k}")))
            put.append(env.now)

    env.process(robot_before())
    env.run(until=200)
    assert put == [100.0, 150.0, 155.0]
    assert turned == [(155.0, "P0"), (160.0, "P1"), (165.0, "P2")]
