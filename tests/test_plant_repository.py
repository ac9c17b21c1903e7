"""The knowledge repository's file: the rows a run leaves, whether a side is returned, still
out at the end, or never requested, as the thesis's data flow writes them (5.1: entry at the
scan, requested at feed-in, returned with the patches marked at move-out)."""

from __future__ import annotations

import json
import sqlite3

import simpy

from linesim.config.plant import RepositoryConfig
from linesim.optimize.program import Move, Program
from linesim.panels.stock import PanelSummary
from linesim.plant import repository as repo_mod
from linesim.plant.programs import ComputedProgram
from linesim.plant.repository import KnowledgeRepository
from linesim.record import EventLog


def _panel(k: int) -> PanelSummary:
    return PanelSummary(f"P{k}", 2.0 + k / 10, 1.0, 0.027, 30.0 + k, (), (), b"")


def _program(k: int, side: str) -> Program:
    moves = tuple(Move("patch", "table1", (0.5 * i, 0.3), (0.5 * i, 0.7), 0.25 + k / 100, "d",
                       i) for i in range(k % 3))
    return Program(f"P{k}", side, 2.0 + k / 10, 1.0, True, None, moves, "lsrh")


def test_rows_are_those_of_the_entries_requests_and_returns(tmp_path, monkeypatch):
    # a small batch, so that rows are written during the run as well as at the close
    monkeypatch.setattr(repo_mod, "_BATCH_ROWS", 3)
    env = simpy.Environment()
    path = tmp_path / "repository.sqlite"
    cfg = RepositoryConfig()
    rep = KnowledgeRepository(path, env, cfg)
    rep.bind(env, EventLog())
    expected_panels, expected_programs = {}, {}
    n = 11
    for k in range(n):
        panel = _panel(k)
        progs = {side: _program(k, side) for side in ("top", "bottom")}
        comp = {(panel.id, s): ComputedProgram(p, 0.01) for s, p in progs.items()}
        rep.create(panel, progs, comp, float(k))
        expected_panels[panel.id] = (panel.id, panel.length, panel.width, panel.thickness,
                                     panel.mass, float(k))
        t = float(k)
        for side, p in progs.items():
            t += cfg.base_time + cfg.per_patch_time * p.n_patches
            expected_programs[(panel.id, side)] = [panel.id, side, 1, None, p.n_patches,
                                                   p.duration, t - k, t, p.to_json(), None,
                                                   None, None]
    env.run(until=100.0)
    for k in range(n):  # panel k: top requested unless k % 4 == 3, returned if k % 4 < 2
        pid = f"P{k}"
        if k % 4 == 3:
            continue
        assert rep.request(pid, "top") is None  # ready by t = 100
        expected_programs[(pid, "top")][9] = 100.0
        if k % 4 < 2:
            rep.give_back(pid, "top", 100.0 + k, [0, k])
            expected_programs[(pid, "top")][10:] = [100.0 + k, json.dumps([0, k])]
    # an entry made again replaces the row before, its requests and returns too
    panel = _panel(0)
    progs = {"top": _program(5, "top")}
    rep.create(panel, progs, {("P0", "top"): ComputedProgram(progs["top"], 0.01)}, 100.0)
    expected_panels["P0"] = (*expected_panels["P0"][:5], 100.0)
    p = progs["top"]
    t = 100.0 + cfg.base_time + cfg.per_patch_time * p.n_patches
    expected_programs[("P0", "top")] = ["P0", "top", 1, None, p.n_patches, p.duration,
                                        t - 100.0, t, p.to_json(), None, None, None]
    assert rep.program("P1", "bottom") == _program(1, "bottom")
    rep.settle("P7")  # (never requested: a panel rejected at the scanner) final at once
    assert ("P7", "top") not in rep._open and ("P7", "bottom") not in rep._open
    rep.close()
    con = sqlite3.connect(path)
    try:
        got_panels = {r[0]: r for r in con.execute("SELECT * FROM panels")}
        got_programs = {(r[0], r[1]): list(r) for r in con.execute("SELECT * FROM programs")}
        assert con.execute("PRAGMA user_version").fetchone()[0] >= 1  # complete
    finally:
        con.close()
    assert got_panels == expected_panels
    assert got_programs == expected_programs
