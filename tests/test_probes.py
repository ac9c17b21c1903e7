"""Typed probe records: the model hands the event log records, not text; the text in the
results is made from them when the tables are made, exactly as the results always held it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import linesim.plant
from linesim.record import EventLog
from linesim.record import probes as P

PLANT = Path(linesim.plant.__file__).parent


@pytest.mark.parametrize("record, text", [
    (P.FeedInHeld(1.23456), "feed-in held 1.235 s for the panel ahead"),
    (P.WaitedForPanelAhead(0.5), "waited 0.500 s for the panel ahead"),
    (P.FaultIgnored("camera_dropout", "kinematic fidelity has no camera"),
     "camera_dropout has no effect: kinematic fidelity has no camera"),
    (P.PositioningUnconfirmed("top", 3, "patch", 2, 3, 0.0015, -0.00025),
     "side top step 3 (patch) attempt 2/3: error x=1.50 mm, y=-0.25 mm"),
    (P.PositioningNotConfirmed("bottom", 4, "ho1", 3),
     "positioning not confirmed within 1 mm: side bottom step 4 (ho1) after 3 attempts"),
    (P.Rejected("top", "defect 'd1': defect too big to patch"),
     "side top: defect 'd1': defect too big to patch"),
    (P.DeadlineMiss(12.3456, 30.0), "programs ready after 12.346 s > 30.0 s"),
    (P.WaitForProgram("bottom", 101.25), "side bottom ready at 101.250 s"),
    (P.Breakdown(100.0, 2.25, 333.333), "failed at t=100.0 s, stopped after 2.2 s, "
                                        "repair 333.3 s"),
    (P.BreakStart(360.0, 180.0), "shift break (0.10 h + 0.05 h)"),
    (P.BreakSkipped(7200.0, 900.0), "break 2.00 h + 0.25 h: the action in progress outlasted "
                                    "it"),
    (P.TakenFromBuffer(61.04), "after 61.0 s in the buffer"),
    (P.IdentificationFailed(2), "attempt 2"),
    (P.Interrupted(ValueError("census: 3 panels missing")), "census: 3 panels missing"),
    (P.REPAIRED, "breakdown repaired"),
    (P.BREAK_OVER, "shift break over"),
    (P.CORRUPT_SCAN, "corrupt scanner data"),
    (P.FINGERPRINTING_FAILED, "fingerprinting failed"),
])
def test_records_read_as_the_stored_text(record, text):
    assert str(record) == text
    assert not hasattr(record, "__dict__")  # slots: cheap to hold


def test_the_tables_hold_text_and_keep_what_was_text():
    log = EventLog()
    log.event(1.0, "line.robot1", "interlock", "p1", P.FeedInHeld(2.0))
    log.event(2.0, "line.robot1", "feed_in", "p1")
    log.event(3.0, "scanner", "breakdown", None, "written as text by older code")
    log.add("panels", panel="p1", length=2.0, width=0.5, thickness=0.02, mass=10.0, area=1.0,
            defects_top=1, defects_bottom=0, patches_top=1, patches_bottom=0, scanned=0.0,
            finished=5.0, fate="reject", reason=P.Rejected("top", "too big"), line=None)
    log.add("panels", panel="p2", length=2.0, width=0.5, thickness=0.02, mass=10.0, area=1.0,
            defects_top=0, defects_bottom=0, patches_top=0, patches_bottom=0, scanned=1.0,
            finished=6.0, fate="outbound", reason=None, line="line")
    fr = log.frames()
    assert list(fr["events"].detail) == ["feed-in held 2.000 s for the panel ahead", "",
                                         "written as text by older code"]
    reason = fr["panels"].reason
    assert reason.iloc[0] == "side top: too big" and reason.isna().iloc[1]


def _detail_args(tree: ast.AST):
    """The detail argument of every ``.event(t, component, event, panel, detail)`` call and the
    reason argument of every ``.finish(state, fate, reason)`` call."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if node.func.attr == "event" and len(node.args) >= 5:
                yield node.args[4]
            elif node.func.attr == "finish" and len(node.args) >= 3:
                yield node.args[2]
            for kw in node.keywords:
                if kw.arg in ("detail", "reason") and node.func.attr in ("event", "finish"):
                    yield kw.value


def _is_text(node: ast.AST) -> bool:
    if isinstance(node, ast.JoinedStr | ast.BinOp):
        return True
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str) and node.value != ""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return node.func.id in ("str", "repr", "format")
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        return node.func.attr == "format"
    return False


def test_model_code_formats_no_text_for_its_probes():
    offenders = []
    files = sorted(PLANT.rglob("*.py"))
    assert len(files) > 15  # the scan sees the plant's modules
    for path in files:
        for arg in _detail_args(ast.parse(path.read_text())):
            if _is_text(arg):
                offenders.append(f"{path.relative_to(PLANT)}:{arg.lineno}")
    assert offenders == []


def test_the_scan_finds_formatted_text():
    tree = ast.parse('log.event(t, "x", "e", None, f"held {h:.3f} s")\n'
                     'acc.finish(state, "reject", "side " + side)\n'
                     'log.event(t, "x", "e", None, P.FeedInHeld(h))\n')
    assert [_is_text(a) for a in _detail_args(tree)] == [True, True, False]


def test_every_event_with_a_detail_declares_its_records():
    # each record class of the module is declared for at least one event kind
    declared = {cls for kinds in P.EVENTS.values() for cls in kinds}
    records = {obj for obj in vars(P).values()
               if isinstance(obj, type) and issubclass(obj, P.Detail) and obj is not P.Detail}
    assert records == declared


def test_a_robot_run_hands_the_log_declared_records():
    """Positioning that is never confirmed: the retries and the divert reach the log as the
    records declared for their events, and the job keeps the record as its reason."""
    from robot_helpers import kinematic_positioner

    from linesim.config import RobotConfig
    from linesim.plant.jobs import job_from_patches
    from linesim.plant.robot import simulate_robot

    cfg = RobotConfig(positioning_retries=1, p_unconfirmed=1.0)
    jobs = [job_from_patches("p0", 2.0, 0.515, 10.0, [(0.6, 0.2), (1.2, 0.3)], cfg=cfg)]
    rr = simulate_robot(jobs, cfg=cfg, positioner=kinematic_positioner)
    rows = rr.log._events
    with_detail = [(ev, d) for _, _, ev, _, d in rows if d != ""]
    assert {ev for ev, _ in with_detail} >= {"positioning_unconfirmed", "divert"}
    for ev, d in with_detail:
        assert isinstance(d, P.EVENTS[ev]), (ev, d)
    assert isinstance(jobs[0].diverted, P.PositioningNotConfirmed)
    assert jobs[0].diverted.attempts == 2


@pytest.mark.parametrize("table", ["motion", "positioning", "patches"])
def test_positional_probes_take_their_tables_columns_in_order(table):
    """The hot tables' probes take the row as positional parameters: named and ordered as
    the table's columns, so that a row lands in its columns."""
    import inspect

    from linesim.record.log import SCHEMA

    probe = {"motion": EventLog.motion, "positioning": EventLog.positioning,
             "patches": EventLog.patch}[table]
    params = list(inspect.signature(probe).parameters)[1:]
    assert tuple(params) == SCHEMA[table]
    log = EventLog()
    values = [f"v{k}" for k in range(len(params))]
    probe(log, *values)
    log.add(table, **dict(zip(params, values, strict=True)))
    frame = log.frames()[table]
    assert frame.columns.tolist() == list(SCHEMA[table])
    assert frame.iloc[0].tolist() == values == frame.iloc[1].tolist()
