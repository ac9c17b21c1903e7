"""Key performance indicators of a plant run, computed from its event log tables.

Every KPI covers the window ``[warmup, end]``: events before the warm-up are excluded
(state shares are clipped to the window, throughput counts completions inside it).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from linesim.record.bottleneck import (
    PARTS_WORKING,
    PartsAnalysis,
    analyse_part,
    bottleneck_summary,
    component_kind,
    robot_states,
    run_parts,
)
from linesim.record.source import TableSource, as_source

#: States that count as "busy" for a station's utilisation, by component kind.  A robot
#: (:func:`linesim.record.bottleneck.robot_states`) is busy while its flow works and while
#: XY-Table 2 or the tool works with XY-Table 1 starved; its ``flow`` alone while XY-Table 1
#: holds or takes a panel.
BUSY_STATES = {
    "scanner": {"scanning"},
    "fingerprinter": {"identifying", "transfer"},
    "turner": {"turning"},
    "robot": {"working", PARTS_WORKING},
    "flow": {"working"},
}


_REASONS = (
    (re.compile(r"more than max_patches"), "a defect needs more patches than max_patches"),
    (re.compile(r"no pose of the grid meets the constraints"),
     "no patch placement meets the constraints"),
    (re.compile(r"shorter than 2 x_ho"), "panel shorter than 2 x_ho"),
)


def reason_category(reason: str) -> str:
    """The kind of a divert/reject reason, without the panel- and defect-specific parts."""
    for pattern, category in _REASONS:
        if pattern.search(reason):
            return category
    return re.sub(r"'[^']*'|\d+(\.\d+)?", "…", reason)


def state_shares(states: pd.DataFrame, t0: float, t1: float) -> dict[str, dict[str, float]]:
    """Share of ``[t0, t1]`` each component spent in each of its states."""
    out: dict[str, dict[str, float]] = {}
    span = t1 - t0
    if span <= 0 or states.empty:
        return out
    s = states.assign(a=states["start"].clip(t0, t1), b=states["end"].clip(t0, t1))
    s = s.assign(d=s["b"] - s["a"])
    g = s.groupby(["component", "state_name"], sort=True)["d"].sum()
    for (comp, name), d in g.items():
        out.setdefault(comp, {})[name] = float(d / span)
    return out


def utilisation(shares: dict[str, dict[str, float]]) -> dict[str, float]:
    """Busy share per component: tables are busy when not idle; stations by BUSY_STATES."""
    util = {}
    for comp, sh in shares.items():
        kind = component_kind(comp)
        if kind in ("table1", "table2"):
            util[comp] = float(sum(v for k, v in sh.items() if k != "idle"))
        elif kind in BUSY_STATES:
            util[comp] = float(sum(sh.get(k, 0.0) for k in BUSY_STATES[kind]))
    return util


def _time_average(times: np.ndarray, values: np.ndarray, t0: float, t1: float) -> float:
    """Time average over [t0, t1] of the step signal (times, values)."""
    if t1 <= t0 or len(times) == 0:
        return 0.0
    order = np.argsort(times, kind="stable")
    times, values = times[order], values[order]
    edges = np.clip(np.append(times, t1), t0, t1)
    widths = np.diff(edges)
    return float(np.sum(widths * values) / (t1 - t0))


def compute_kpis(tables: Mapping[str, pd.DataFrame] | TableSource, *, end: float,
                 warmup: float = 0.0) -> dict[str, Any]:
    """The KPI summary of a run (a JSON-serialisable dict).

    ``tables``: the run's tables, or a :class:`~linesim.record.source.TableSource` (the
    results store of a run, read a part at a time: the states and patches a robot or a
    component at a time, of the signals the buffer level only; every figure is the one
    the whole tables give, :func:`linesim.record.bottleneck.run_parts`)."""
    source = as_source(tables)
    t0, t1 = min(warmup, end), end
    hours = (t1 - t0) / 3600.0
    panels = source.table("panels")
    kpi: dict[str, Any] = {"window": {"start": t0, "end": t1, "hours": hours}}

    # the states and patches part by part: state shares (every robot as a station too:
    # its flow, with XY-Table 2 or the tool working while XY-Table 1 is starved as a state
    # of its own, linesim.record.bottleneck), the tools' busy time, the patches in the
    # window and the bottleneck's active periods
    own: dict[str, dict[str, float]] = {}
    derived: dict[str, dict[str, float]] = {}
    tools: dict[str, float] = {}
    n_patches = 0
    parts = PartsAnalysis([], [], {})
    for part in run_parts(source):
        own.update(state_shares(part.states, t0, t1))
        robots = None
        if part.robot is not None:
            robots = robot_states(part.states, part.patches)
            derived.update(state_shares(robots, t0, t1))
        if part.patches is not None and len(part.patches):
            g = part.patches
            n_patches += int(((g["end"] >= t0) & (g["end"] <= t1)).sum())
            busy = (g["end"].clip(t0, t1) - g["start"].clip(t0, t1)).sum()
            tools[f"{part.robot}.tool"] = float(busy / (t1 - t0)) if t1 > t0 else 0.0
        analyse_part(part, t0, t1, parts, robots=robots)
    # the components of the states table in name order, then the robots
    shares = {c: own[c] for c in sorted(own)}
    shares.update({c: derived[c] for c in sorted(derived)})

    fin = panels[(panels["fate"] == "outbound") & (panels["finished"] >= t0)]
    n_out = int(len(fin))
    kpi["throughput"] = {
        "panels_per_hour": n_out / hours if hours > 0 else 0.0,
        "patches_per_hour": n_patches / hours if hours > 0 else 0.0,
        "m2_per_hour": float(fin["area"].sum()) / hours if hours > 0 else 0.0,
        "panels_out": n_out,
        "patches": n_patches,
    }
    lead = (fin["finished"] - fin["scanned"]).to_numpy(float)
    kpi["lead_time"] = (
        {"mean": float(lead.mean()), "p50": float(np.percentile(lead, 50)),
         "p90": float(np.percentile(lead, 90)), "p95": float(np.percentile(lead, 95)),
         "max": float(lead.max()), "n": int(lead.size)}
        if lead.size else {"mean": None, "p50": None, "p90": None, "p95": None, "max": None,
                           "n": 0}
    )
    # work in process: panels scanned and not finished, averaged over the window
    sc = panels["scanned"].dropna().to_numpy(float)
    fi = panels["finished"].dropna().to_numpy(float)
    times = np.concatenate([sc, fi])
    steps = np.concatenate([np.ones_like(sc), -np.ones_like(fi)])
    order = np.argsort(times, kind="stable")
    level = np.cumsum(steps[order])
    t_sorted = times[order]
    before = level[t_sorted <= t0]
    start_level = float(before[-1]) if before.size else 0.0
    inside = t_sorted > t0
    wip = _time_average(np.concatenate([[t0], t_sorted[inside]]),
                        np.concatenate([[start_level], level[inside]]), t0, t1)
    kpi["wip"] = {"mean": wip}
    buf = source.rows("signals", "signal", ["buffer.level"])
    if not buf.empty:
        bt, bv = buf["time"].to_numpy(float), buf["value"].to_numpy(float)
        before = bv[bt <= t0]
        first = float(before[-1]) if before.size else 0.0
        inside = bt > t0
        kpi["buffer"] = {
            "mean": _time_average(np.concatenate([[t0], bt[inside]]),
                                  np.concatenate([[first], bv[inside]]), t0, t1),
            "max": float(max([first, *bv[inside]])),
        }
    kpi["state_shares"] = dict(sorted(shares.items()))
    util = utilisation(shares)
    util.update(tools)  # the patching tool: busy while patching
    kpi["utilisation"] = dict(sorted(util.items()))
    kpi["blocking"] = {c: sh.get("blocked", 0.0) for c, sh in shares.items()
                       if "blocked" in sh or component_kind(c) in BUSY_STATES}
    kpi["starving"] = {c: sh.get("starved", 0.0) for c, sh in shares.items()
                       if "starved" in sh or component_kind(c) in BUSY_STATES}
    fates = panels["fate"].value_counts().to_dict()
    kpi["panels"] = {k: int(v) for k, v in sorted(fates.items())}
    rej = panels[panels["fate"].isin(["reject", "rework"])]
    cats = rej["reason"].fillna("").map(reason_category)
    kpi["rejects_by_reason"] = {
        f"{f}: {r}": int(n)
        for (f, r), n in rej.assign(cat=cats).groupby(["fate", "cat"]).size().items()
    }
    kpi["deadline_misses"] = source.count("events", "event", "deadline_miss")
    # the bottleneck by the active-period method (linesim.record.bottleneck)
    kpi["bottleneck"] = bottleneck_summary(parts, t0, t1)
    main = kpi["bottleneck"]["component"]
    kpi["bottleneck"]["utilisation"] = util.get(main, 0.0) if main else 0.0
    return kpi
