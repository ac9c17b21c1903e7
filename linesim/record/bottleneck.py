"""The shifting bottleneck by the active-period method (Roser, Nakano, Tanaka 2001, 2002).

Roser, Nakano, Tanaka, *A practical bottleneck detection method*, Proc. 2001 Winter
Simulation Conference, 949-953, and *Shifting bottleneck detection*, Proc. 2002 Winter
Simulation Conference, 1079-1086:

* every station is at any instant either **active** (working, and also being repaired,
  serviced or changed over: the station is not waiting for anything else) or **inactive**
  (waiting: starved for a part, blocked by the station after it; a planned break in which
  the station waits for the clock is inactive too);
* an **active period** is an uninterrupted run of active states (working, then down,
  then working again is one period);
* the **momentary bottleneck** at an instant is the station whose active period covering
  that instant is the longest; it stays the bottleneck through that whole active period,
  and the next bottleneck is the station with the longest active period at the instant it
  ends;
* where the active period of one bottleneck overlaps the active period of the next, the
  bottleneck is **shifting** (both are shifting bottlenecks); elsewhere the bottleneck is the
  **sole** bottleneck;
* the shares of time each station is the sole and the shifting bottleneck rank the
  stations; the **main bottleneck** is the station with the largest sum of both.

A **robot** is a station of two xy-tables and a tool (linesim's definition: the papers treat
every station as one machine).  Its flow state says ``starved`` as soon as XY-Table 1 waits
for a panel, while XY-Table 2 may still position, patch and move out the panel before; so
the robot is active while its flow is ``working`` or ``down`` and, with the flow
``starved``, while XY-Table 2 or the tool works (:func:`robot_states`, state
``parts_working``).  It is inactive with both tables idle, while ``blocked`` (XY-Table 2
holds a finished panel that Conveyor 2 cannot take; XY-Table 1 then waits for it) and on a
``break`` (:data:`PARTS_DECIDE`).

Which states of which station are active is :data:`ACTIVE_STATES`, by the kind of the
component (the last part of its name); an assumption of linesim where the papers name no
such state (listed there).  Every analysis takes its own mapping, so a study can count,
for example, breaks as active.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from linesim.record.source import TableSource

#: Active states by component kind (the rest is inactive).  The stations' own work states
#: and ``down`` (in repair, Roser 2001: "being repaired ... is active") are active;
#: ``starved``, ``blocked`` (waiting for a part / for its removal) and ``break`` (planned
#: time off, in which the station waits for the clock) are not.  Parts of a robot: an
#: xy-table is active in every state but Idle (it holds a panel; Table 5.1), the tool
#: while it patches (``patching``, from the patches table).  The robot as a station
#: (kind ``robot``, the states of :func:`robot_states`) is active while its flow is
#: ``working`` or ``down`` and while, with the flow ``starved`` (XY-Table 1 waits for a
#: panel), XY-Table 2 or the tool still works (``parts_working``).  ``flow`` is the
#: robot's flow state alone (XY-Table 1 holds or takes a panel and XY-Table 2 is not
#: blocked).
ACTIVE_STATES: dict[str, frozenset[str]] = {
    "scanner": frozenset({"scanning", "down"}),
    "fingerprinter": frozenset({"identifying", "transfer", "down"}),
    "turner": frozenset({"turning", "down"}),
    "robot": frozenset({"working", "parts_working", "down"}),
    "flow": frozenset({"working", "down"}),
    "table1": frozenset({"feed_in", "position", "patch", "coupled", "down"}),
    "table2": frozenset({"coupled_enter", "coupled_position", "coupled_patch",
                         "coupled_exit", "position", "patch", "move_out", "down"}),
    "tool": frozenset({"patching", "down"}),
}

#: The kinds that are stations of the plant (the robot by :func:`robot_states`); the
#: xy-tables and the tool are the parts of a robot, analysed within it.
STATION_KINDS = ("scanner", "fingerprinter", "turner", "robot")
PART_KINDS = ("table1", "table2", "tool")

#: The robot's flow states in which its parts decide whether the robot works: ``starved``
#: says only that XY-Table 1 waits for a panel, while XY-Table 2 may still position and
#: patch the panel before (an assumption of linesim: Roser et al. treat a station as one
#: machine; a robot is two tables and a tool).  ``blocked`` is not among them: XY-Table 2
#: holds a finished panel that Conveyor 2 cannot take, and XY-Table 1 then mostly waits
#: for it (at Handover Position 1 or in Feed-In; on the envisaged plant it positions or
#: patches in about 2 % of the blocked time), so the robot waits for the station after it.
PARTS_DECIDE: frozenset[str] = frozenset({"starved"})

#: The state of a robot (:func:`robot_states`) whose flow is in :data:`PARTS_DECIDE` while
#: one of its parts works.
PARTS_WORKING = "parts_working"


def component_kind(component: str) -> str:
    """The kind of a component from its name: ``line1.robot2.table1`` -> ``table1``."""
    last = component.rsplit(".", 1)[-1]
    for k in ("fingerprinter", "turner", "table1", "table2", "flow", "tool", "scanner",
              "robot"):
        if last.startswith(k):
            return k
    return last


def station_name(component: str) -> str:
    """The station a component stands for: a robot's flow names the robot."""
    return component.removesuffix(".flow")


def tool_states(patches: pd.DataFrame | None) -> pd.DataFrame:
    """State rows (``states`` schema) of every robot's tool: ``patching`` during each
    patch of the patches table (the tool is idle in between; no rows)."""
    cols = ["component", "state", "state_name", "panel", "start", "end"]
    if patches is None or patches.empty:
        return pd.DataFrame(columns=cols)
    p = patches.sort_values(["station", "start"], kind="stable")
    rows = pd.DataFrame({
        "component": p["station"].astype(str) + ".tool", "state": 1,
        "state_name": "patching", "panel": p["panel"], "start": p["start"].astype(float),
        "end": p["end"].astype(float)})
    return rows.reset_index(drop=True)


def _covers(start: np.ndarray, end: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Which instants ``t`` lie in one of the intervals ``[start, end)`` (sorted and
    disjoint, as one component's states are)."""
    i = np.searchsorted(start, t, side="right") - 1
    ok = i >= 0
    ok[ok] = t[ok] < end[i[ok]]
    return ok


def robot_states(states: pd.DataFrame, patches: pd.DataFrame | None,
                 active: Mapping[str, Iterable[str]] | None = None,
                 parts_decide: Iterable[str] | None = None) -> pd.DataFrame:
    """Every robot as a station: state rows (``states`` schema; component the robot,
    ``line1.robot1``; ``state`` -1 for the derived state) from its flow and its parts.

    The robot is in its flow's state, except that where the flow is in ``parts_decide``
    (:data:`PARTS_DECIDE`) and one of its parts works (XY-Table 1 or 2 or the tool in a
    state ``active`` names, :data:`ACTIVE_STATES`) it is in :data:`PARTS_WORKING`.  A
    robot without a flow record is left out."""
    active = ACTIVE_STATES if active is None else active
    decide = PARTS_DECIDE if parts_decide is None else frozenset(parts_decide)
    cols = ["component", "state", "state_name", "panel", "start", "end"]
    if states.empty:
        return pd.DataFrame(columns=cols)
    tools = tool_states(patches)
    allst = pd.concat([states, tools], ignore_index=True) if len(tools) else states
    # every component's rows as one slice of arrays sorted by component, then start
    comp_code, comp_names = pd.factorize(allst["component"].astype(str), sort=True)
    name_code, state_names = pd.factorize(allst["state_name"].astype(str))
    start_all = allst["start"].to_numpy(float)
    end_all = allst["end"].to_numpy(float)
    order = np.lexsort((start_all, comp_code))
    comp_code, name_code = comp_code[order], name_code[order]
    start_all, end_all = start_all[order], end_all[order]
    state_all = allst["state"].to_numpy()[order]
    lo = np.searchsorted(comp_code, np.arange(len(comp_names)), side="left")
    hi = np.searchsorted(comp_code, np.arange(len(comp_names)), side="right")
    index = {c: i for i, c in enumerate(comp_names)}
    names_arr = np.asarray(state_names, dtype=object)
    robots = sorted(c.removesuffix(".flow") for c in comp_names if component_kind(c) == "flow")
    out = []
    for robot in robots:
        i = index[f"{robot}.flow"]
        sl = slice(lo[i], hi[i])
        keep = end_all[sl] > start_all[sl]
        fa, fb = start_all[sl][keep], end_all[sl][keep]
        names = names_arr[name_code[sl][keep]]
        codes = state_all[sl][keep]
        dec = np.isin(names, list(decide))
        if not dec.any():
            out.append(pd.DataFrame({"component": robot, "state": codes,
                                     "state_name": names, "panel": None, "start": fa,
                                     "end": fb}))
            continue
        parts = []
        for k in PART_KINDS:
            j = index.get(f"{robot}.{k}")
            if k not in active or j is None:
                continue
            psl = slice(lo[j], hi[j])
            works = np.isin(names_arr[name_code[psl]], list(active[k])) \
                & (end_all[psl] > start_all[psl])
            parts.append((start_all[psl][works], end_all[psl][works]))
        # the flow's intervals cut at every boundary of a part; each piece labelled
        b = np.unique(np.concatenate([fa, fb, *[x for ab in parts for x in ab]]))
        b = b[(b >= fa[0]) & (b <= fb[-1])]
        mid = (b[:-1] + b[1:]) / 2
        fi = np.searchsorted(fa, mid, side="right") - 1
        inflow = (fi >= 0) & (mid < fb[np.maximum(fi, 0)])
        works = np.zeros(mid.size, dtype=bool)
        for pa, pb in parts:
            works |= _covers(pa, pb, mid)
        derived = inflow & dec[np.maximum(fi, 0)] & works
        # runs of pieces of one flow interval with one label
        lab = np.where(derived, -1, fi)
        keep = np.flatnonzero(inflow)
        if keep.size == 0:
            continue
        lab_k, fi_k = lab[keep], fi[keep]
        new = np.ones(keep.size, dtype=bool)
        new[1:] = (lab_k[1:] != lab_k[:-1]) | (fi_k[1:] != fi_k[:-1]) \
            | (keep[1:] != keep[:-1] + 1)
        first = np.flatnonzero(new)
        last = np.append(first[1:] - 1, keep.size - 1)
        start, end = b[keep[first]], b[keep[last] + 1]
        is_d = lab_k[first] == -1
        src = fi_k[first]
        out.append(pd.DataFrame({
            "component": robot, "state": np.where(is_d, -1, codes[src]),
            "state_name": np.where(is_d, PARTS_WORKING, names[src]), "panel": None,
            "start": start, "end": end}))
    if not out:
        return pd.DataFrame(columns=cols)
    return pd.concat(out, ignore_index=True)[cols]


@dataclass(frozen=True)
class Periods:
    """Active periods of a set of components: parallel arrays, sorted by start."""

    component: np.ndarray  # object (str)
    start: np.ndarray
    end: np.ndarray

    @property
    def length(self) -> np.ndarray:
        return self.end - self.start

    def __len__(self) -> int:
        return int(self.start.size)


def active_periods(states: pd.DataFrame,
                   active: Mapping[str, Iterable[str]] | None = None) -> Periods:
    """Merge each component's consecutive active state intervals into active periods.

    ``states`` has the columns ``component``, ``state_name``, ``start``, ``end`` (the
    results store's ``states`` table); a gap between two intervals of a component
    interrupts its period.  Components of a kind missing from ``active`` are left out.
    """
    active = ACTIVE_STATES if active is None else active
    e = np.array([], dtype=float)
    if states.empty:
        return Periods(np.array([], dtype=object), e, e.copy())
    # components and state names as codes: which (kind, state) pairs are active is a
    # small table looked up by code, and the sort is over integers
    comp_code, comp_names = pd.factorize(states["component"].astype(str), sort=True)
    name_code, state_names = pd.factorize(states["state_name"].astype(str))
    table = np.array([[n in active.get(component_kind(c), ()) for n in state_names]
                      for c in comp_names], dtype=bool).reshape(len(comp_names),
                                                                len(state_names))
    start = states["start"].to_numpy(float)
    end = states["end"].to_numpy(float)
    keep = table[comp_code, name_code] & (end > start)
    comp_code, start, end = comp_code[keep], start[keep], end[keep]
    if comp_code.size == 0:
        return Periods(np.array([], dtype=object), e, e.copy())
    order = np.lexsort((end, start, comp_code))
    comp_code, start, end = comp_code[order], start[order], end[order]
    # a new period starts where the component changes or the previous active interval
    # did not end where this one starts (an inactive state or a gap in between)
    new = np.ones(comp_code.size, dtype=bool)
    new[1:] = (comp_code[1:] != comp_code[:-1]) | (start[1:] != end[:-1])
    first = np.flatnonzero(new)
    last = np.append(first[1:] - 1, comp_code.size - 1)
    pc, ps, pe = comp_code[first], start[first], end[last]
    order = np.lexsort((pc, ps))  # by start, then by name (codes are in name order)
    return Periods(np.asarray(comp_names, dtype=object)[pc[order]], ps[order], pe[order])


@dataclass(frozen=True)
class BottleneckWalk:
    """The chain of momentary bottlenecks (Roser 2002) and their sole / shifting parts."""

    periods: Periods  # the active periods analysed
    chain: np.ndarray  # indices into ``periods`` of the successive momentary bottlenecks
    sole_start: np.ndarray
    sole_end: np.ndarray
    shift_start: np.ndarray  # the part of each chain period shared with a neighbour
    shift_end: np.ndarray  # (a prefix and a suffix each; empty where start == end)
    shift2_start: np.ndarray
    shift2_end: np.ndarray

    def intervals(self) -> pd.DataFrame:
        """One row per sole or shifting interval: component, kind, start, end."""
        c = self.periods.component[self.chain]
        parts = []
        for kind, a, b in (("sole", self.sole_start, self.sole_end),
                           ("shifting", self.shift_start, self.shift_end),
                           ("shifting", self.shift2_start, self.shift2_end)):
            m = b > a
            parts.append(pd.DataFrame({"component": c[m], "kind": kind, "start": a[m],
                                       "end": b[m]}))
        df = pd.concat(parts, ignore_index=True)
        return df.sort_values(["start", "component"], kind="stable").reset_index(drop=True)


def bottleneck_walk(periods: Periods) -> BottleneckWalk:
    """Walk the momentary bottlenecks through time (Roser 2002, section 3).

    From the earliest instant on: the bottleneck is the longest active period covering the
    instant; it holds through that period's end, where the longest period covering the end
    instant takes over (an instant with no active station has no bottleneck: the walk jumps
    to the next period's start).  Equal lengths go to the earlier start, then the name.
    The overlap of two successive bottleneck periods is shifting for both.
    """
    n = len(periods)
    if n == 0:
        e = np.array([], dtype=float)
        return BottleneckWalk(periods, np.array([], dtype=int), e, e, e, e, e, e)
    start, end, length = periods.start, periods.end, periods.length
    names = periods.component
    chain: list[int] = []
    heap: list[tuple[float, float, str, int]] = []
    i = 0  # next period (by start) not yet on the heap
    t = float(start[0])
    while True:
        while i < n and start[i] <= t:
            heapq.heappush(heap, (-float(length[i]), float(start[i]), str(names[i]), i))
            i += 1
        while heap and end[heap[0][3]] <= t:
            heapq.heappop(heap)
        if heap:
            k = heap[0][3]
            chain.append(k)
            t = float(end[k])
        elif i < n:
            t = float(start[i])
        else:
            break
    idx = np.asarray(chain, dtype=int)
    a, b = start[idx], end[idx]
    prev_end = np.concatenate([[-np.inf], b[:-1]])
    next_start = np.concatenate([a[1:], [np.inf]])
    # the overlap with the previous bottleneck is a prefix of this period, the overlap with
    # the next one a suffix; the sole part is what lies between them
    pre_end = np.minimum(np.maximum(prev_end, a), b)
    suf_start = np.maximum(np.minimum(next_start, b), a)
    sole_a, sole_b = pre_end, np.maximum(suf_start, pre_end)
    suf_a = np.maximum(suf_start, pre_end)  # a suffix overlapping the prefix: count once
    return BottleneckWalk(periods, idx, sole_a, sole_b, a, pre_end, suf_a, b)


def _clipped(a: np.ndarray, b: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return np.maximum(np.minimum(b, t1) - np.maximum(a, t0), 0.0)


def bottleneck_shares(walk: BottleneckWalk, t0: float, t1: float,
                      names: Iterable[str] = ()) -> dict[str, dict[str, float]]:
    """Per component: the shares of ``[t0, t1]`` it is the sole and the shifting
    bottleneck, their sum, and its mean active period [s] (periods that overlap the
    window, full lengths).  ``names`` adds components that never were a bottleneck."""
    span = t1 - t0
    out: dict[str, dict[str, float]] = {}
    comps = walk.periods.component
    for c in sorted(set(map(str, comps)) | set(names)):
        out[c] = {"sole": 0.0, "shifting": 0.0, "total": 0.0, "mean_active_period": 0.0}
    if span <= 0:
        return out
    c = comps[walk.chain]
    for key, parts in (("sole", ((walk.sole_start, walk.sole_end),)),
                       ("shifting", ((walk.shift_start, walk.shift_end),
                                     (walk.shift2_start, walk.shift2_end)))):
        for a, b in parts:
            d = _clipped(a, b, t0, t1)
            for name, v in pd.Series(d).groupby(c).sum().items():
                out[str(name)][key] += float(v) / span
    p = walk.periods
    inside = (p.end > t0) & (p.start < t1)
    if inside.any():
        for name, v in pd.Series(p.length[inside]).groupby(comps[inside]).mean().items():
            out[str(name)]["mean_active_period"] = float(v)
    for v in out.values():
        v["total"] = v["sole"] + v["shifting"]
    return out


def main_bottleneck(shares: Mapping[str, Mapping[str, float]]) -> str | None:
    """The station with the largest share of time as the (sole or shifting) bottleneck;
    equal totals go to the larger sole share, then the name.  None if none ever was."""
    best = sorted(((-v["total"], -v["sole"], c) for c, v in shares.items()
                   if v["total"] > 0))
    return best[0][2] if best else None


def station_periods(states: pd.DataFrame, patches: pd.DataFrame | None,
                    active: Mapping[str, Iterable[str]] | None = None,
                    parts_decide: Iterable[str] | None = None,
                    robots: pd.DataFrame | None = None) -> Periods:
    """The active periods of every station: the scanner, fingerprinters and turners from
    their states, the robots from :func:`robot_states` (named by the robot; ``robots``: its
    result for these ``states``, ``patches``, ``active`` and ``parts_decide`` if the caller
    has it already)."""
    active = ACTIVE_STATES if active is None else active
    own = {k: v for k, v in active.items() if k in STATION_KINDS and k != "robot"}
    parts = [active_periods(states, own)]
    if "robot" in active:
        if robots is None:
            robots = robot_states(states, patches, active, parts_decide)
        parts.append(active_periods(robots, {"robot": active["robot"]}))
    return merged_periods(parts)


def merged_periods(parts: Iterable[Periods]) -> Periods:
    """Active periods of several sets of components, as one sorted by start, then name."""
    parts = list(parts)
    if not parts:
        e = np.array([], dtype=float)
        return Periods(np.array([], dtype=object), e, e.copy())
    comp = np.concatenate([p.component for p in parts])
    start = np.concatenate([p.start for p in parts])
    end = np.concatenate([p.end for p in parts])
    order = np.lexsort((comp.astype(str), start))
    return Periods(comp[order], start[order], end[order])


def station_names(states: pd.DataFrame,
                  active: Mapping[str, Iterable[str]] | None = None) -> list[str]:
    """The stations of a run: scanner, fingerprinters, turners and robots."""
    return stations_of(states["component"].astype(str).unique(), active)


def stations_of(components: Iterable[str],
                active: Mapping[str, Iterable[str]] | None = None) -> list[str]:
    """The stations among the components of a states table (a robot by its flow)."""
    active = ACTIVE_STATES if active is None else active
    kinds = {k for k in active if k in STATION_KINDS}
    out = set()
    for c in components:
        k = component_kind(c)
        if k in kinds:
            out.add(c)
        elif k == "flow" and "robot" in kinds:
            out.add(station_name(c))
    return sorted(out)


# -- a run part by part ---------------------------------------------------------------------

#: The kinds of component that belong to a robot in the states table (its tool's states
#: come from the patches table).
ROBOT_COMPONENT_KINDS = ("flow", "table1", "table2")


@dataclass(frozen=True)
class Part:
    """One part of a run's states (:func:`run_parts`): a robot's flow and tables with its
    patches (``robot`` its name), or one other component (``robot`` None)."""

    robot: str | None
    components: tuple[str, ...]
    states: pd.DataFrame
    patches: pd.DataFrame | None  # the robot's patches (its tool), if it has any


def run_parts(source: TableSource) -> Iterator[Part]:
    """A run's states (and patches) a part at a time, each in the tables' order: every robot
    (its flow, XY-Tables and tool) in name order, then every other component.  Each figure
    of this module is computed within one part, so the parts give the figures of the whole
    tables (:mod:`linesim.record.source`) while only one part is read at a time."""
    comps = source.names("states", "component")
    stations = source.names("patches", "station") if source.has("patches") else []
    robots: dict[str, list[str]] = {}
    others = []
    for c in comps:
        if component_kind(c) in ROBOT_COMPONENT_KINDS:
            robots.setdefault(c.rsplit(".", 1)[0], []).append(c)
        else:
            others.append(c)
    for s in stations:
        robots.setdefault(s, [])
    empty = pd.DataFrame(columns=["component", "state", "state_name", "panel", "start", "end"])
    for r in sorted(robots):
        members = tuple(robots[r])
        st = source.rows("states", "component", members) if members else empty
        pa = source.rows("patches", "station", [r]) if r in stations else None
        yield Part(r, members, st, pa)
    for c in others:
        yield Part(None, (c,), source.rows("states", "component", [c]), None)


@dataclass
class PartsAnalysis:
    """What :func:`analyse_parts` collects from the parts of a run."""

    components: list[str]  # of the states table
    periods: list[Periods]  # of the stations, part by part (:func:`station_periods`)
    within: dict[str, dict]  # robot -> its parts' bottleneck (see bottleneck_analysis)


def part_periods(part: Part, active: Mapping[str, Iterable[str]] | None = None,
                 parts_decide: Iterable[str] | None = None,
                 robots: pd.DataFrame | None = None) -> Periods:
    """The active periods of the station a part is (:func:`station_periods` of the part;
    ``robots``: :func:`robot_states` of a robot's part, if the caller has it)."""
    active = ACTIVE_STATES if active is None else active
    if part.robot is None:
        own = {k: v for k, v in active.items() if k in STATION_KINDS and k != "robot"}
        return active_periods(part.states, own)
    if "robot" not in active:
        return merged_periods([])
    if robots is None:
        robots = robot_states(part.states, part.patches, active, parts_decide)
    return active_periods(robots, {"robot": active["robot"]})


def analyse_part(part: Part, t0: float, t1: float, out: PartsAnalysis,
                 active: Mapping[str, Iterable[str]] | None = None,
                 parts_decide: Iterable[str] | None = None,
                 robots: pd.DataFrame | None = None) -> None:
    """Add a part's station periods and, for a robot, its parts' bottleneck to ``out``
    (``robots``: :func:`robot_states` of the part, if the caller has it)."""
    active = ACTIVE_STATES if active is None else active
    out.components.extend(part.components)
    out.periods.append(part_periods(part, active, parts_decide, robots))
    if part.robot is None:
        return
    # within the robot: its xy-tables and tool
    part_kinds = {k: v for k, v in active.items() if k in PART_KINDS}
    tools = tool_states(part.patches)
    parts_states = pd.concat([part.states, tools], ignore_index=True) if len(tools) \
        else part.states
    comps = parts_states["component"].astype(str)
    members = [c for c in comps.unique() if component_kind(c) in part_kinds]
    if not members:
        return
    sub = parts_states[comps.isin(members)]
    w = bottleneck_walk(active_periods(sub, part_kinds))
    sh = bottleneck_shares(w, t0, t1, members)
    out.within[part.robot] = {"component": main_bottleneck(sh), "parts": sh}


def bottleneck_analysis(states: pd.DataFrame, patches: pd.DataFrame, t0: float, t1: float,
                        active: Mapping[str, Iterable[str]] | None = None,
                        parts_decide: Iterable[str] | None = None) -> dict:
    """The bottleneck KPIs of a run over the window ``[t0, t1]``.

    The walk runs over the whole run (an active period that began before the warm-up
    keeps its full length); the shares count what lies inside the window.  Stations:
    scanner, fingerprinters, turners and robots (:func:`robot_states`: their flow and
    parts); within each robot its xy-tables and tool, by the same method among themselves.
    """
    from linesim.record.source import FrameSource

    got = PartsAnalysis([], [], {})
    for part in run_parts(FrameSource({"states": states, "patches": patches})):
        analyse_part(part, t0, t1, got, active, parts_decide)
    return bottleneck_summary(got, t0, t1, active)


def bottleneck_summary(got: PartsAnalysis, t0: float, t1: float,
                       active: Mapping[str, Iterable[str]] | None = None) -> dict:
    """:func:`bottleneck_analysis` from what :func:`analyse_part` collected of every part."""
    active = ACTIVE_STATES if active is None else active
    span = t1 - t0
    per = merged_periods(got.periods)
    walk = bottleneck_walk(per)
    stations = stations_of(got.components, active)
    shares = bottleneck_shares(walk, t0, t1, stations)
    covered = 0.0
    if span > 0 and len(walk.chain):
        # the union of the chain's periods: successive ones overlap, later ones start later
        a, b = per.start[walk.chain], per.end[walk.chain]
        a = np.maximum(a, np.concatenate([[-np.inf], b[:-1]]))
        covered = float(_clipped(a, b, t0, t1).sum()) / span
    main = main_bottleneck(shares)
    out: dict = {
        "method": "active period (Roser, Nakano, Tanaka 2002)",
        "component": main,
        "sole": shares[main]["sole"] if main else 0.0,
        "shifting": shares[main]["shifting"] if main else 0.0,
        "total": shares[main]["total"] if main else 0.0,
        "no_bottleneck": max(0.0, 1.0 - covered) if span > 0 else 0.0,
        "stations": shares,
    }
    out["within"] = dict(sorted(got.within.items()))
    # within each line: its own stations among themselves (the lines run in parallel, so
    # the plant's bottleneck is one of the lines' bottlenecks)
    lines: dict[str, list[str]] = {}
    for c in stations:
        if "." in c:
            lines.setdefault(c.split(".", 1)[0], []).append(c)
    by_line = {}
    for line, members in sorted(lines.items()):
        keep = np.isin(per.component, members)
        w = bottleneck_walk(Periods(per.component[keep], per.start[keep], per.end[keep]))
        sh = bottleneck_shares(w, t0, t1, members)
        m = main_bottleneck(sh)
        by_line[line] = {"component": m, "total": sh[m]["total"] if m else 0.0}
    out["by_line"] = by_line
    return out
