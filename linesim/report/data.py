"""What the report draws, derived from the results store's tables (pandas in, numpy out).

Every function takes the tables of a run as :func:`linesim.record.read_store` returns them;
a store of a run with replications has a ``replication`` column in every table, and the
functions that draw one trajectory (Gantt, animation, WIP) take replication 0 of it
(:func:`one_replication`), while rates and distributions use all replications.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from linesim.record.bottleneck import component_kind, robot_states, station_name

# the colours of the states live in a module of their own (no pandas: the PNG worker
# process imports only numpy and matplotlib); re-exported here
from linesim.report.colors import STATE_COLORS as STATE_COLORS
from linesim.report.colors import STATE_ORDER as STATE_ORDER
from linesim.report.colors import state_color as state_color
from linesim.report.colors import state_rank as state_rank


def replications(tables: Mapping[str, pd.DataFrame]) -> int:
    """The number of replications in the tables (1 for a store without the column)."""
    p = tables.get("panels")
    if p is None or "replication" not in p.columns or p.empty:
        return 1
    return int(p["replication"].max()) + 1


def one_replication(tables: Mapping[str, pd.DataFrame], r: int = 0
                    ) -> dict[str, pd.DataFrame]:
    """The tables of replication ``r`` (all tables as they are without the column)."""
    out = {}
    for name, df in tables.items():
        if "replication" in df.columns:
            df = df[df["replication"] == r].drop(columns="replication")
        out[name] = df
    return out


def robots(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Every robot as a station (:func:`linesim.record.bottleneck.robot_states`): the
    tables' ``robots`` if :func:`with_robots` derived it, else derived here."""
    got = tables.get("robots")
    return robot_states(tables["states"], tables.get("patches")) if got is None else got


def with_robots(tables: Mapping[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """The tables (of one replication) with ``robots`` (:func:`robots`), derived once for
    the charts that draw it."""
    return {**tables, "robots": robots(tables)}


def split(tables: Mapping[str, pd.DataFrame]) -> list[dict[str, pd.DataFrame]]:
    """The tables of every replication, in order."""
    n = replications(tables)
    if n == 1 and "replication" not in tables.get("panels", pd.DataFrame()).columns:
        return [dict(tables)]
    return [one_replication(tables, r) for r in range(n)]


# -- the plant as a graph ------------------------------------------------------------------

@dataclass
class Node:
    id: str  # the component or station name, or source / buffer / outbound / reject / rework
    label: str
    kind: str  # source, scanner, buffer, fingerprinter, robot, turner, sink
    x: float
    y: float
    line: str | None = None


def plant_nodes(layout: Mapping[str, Any] | None, tables: Mapping[str, pd.DataFrame]
                ) -> tuple[list[Node], list[tuple[str, str]]]:
    """Nodes (with positions for drawing) and edges of the plant's flow.

    The lines and their stations come from the layout (names as the plant makes them:
    ``<line><k>`` for a line with ``count`` copies, ``robot<i>`` / ``turner<i>`` in the
    order of the stations); without a layout, from the components of the state table.
    """
    lines: list[tuple[str, list[tuple[str, str]]]] = []
    if layout and layout.get("lines"):
        for lc in layout["lines"]:
            count = int(lc.get("count", 1))
            for c in range(count):
                name = lc["name"] if count == 1 else f"{lc['name']}{c + 1}"
                n_robot = n_turner = 0
                stations = []
                for st in lc.get("stations", []):
                    if st.get("kind") == "robot":
                        n_robot += 1
                        stations.append((f"{name}.robot{n_robot}", "robot"))
                    elif st.get("kind") == "turner":
                        n_turner += 1
                        stations.append((f"{name}.turner{n_turner}", "turner"))
                lines.append((name, stations))
    else:
        comps = sorted({station_name(str(c)) for c in tables["states"]["component"].unique()})
        by_line: dict[str, list[tuple[str, str]]] = {}
        for c in comps:
            if "." not in c or component_kind(c) in ("table1", "table2", "fingerprinter"):
                continue
            kind = "turner" if component_kind(c) == "turner" else "robot"
            by_line.setdefault(c.split(".", 1)[0], []).append((c, kind))
        lines = sorted(by_line.items())
    n = max(len(lines), 1)
    nodes = [Node("source", "inbound", "source", 0, 0), Node("scanner", "scanner", "scanner", 1, 0),
             Node("buffer", "buffer", "buffer", 2, 0)]
    edges = [("source", "scanner"), ("scanner", "buffer")]
    width = max((len(st) for _, st in lines), default=1)
    for i, (name, stations) in enumerate(lines):
        y = (n - 1) / 2 - i
        fp = f"{name}.fingerprinter"
        nodes.append(Node(fp, f"{name} fingerprinter", "fingerprinter", 3, y, name))
        edges.append(("buffer", fp))
        prev = fp
        for k, (comp, kind) in enumerate(stations):
            nodes.append(Node(comp, comp.split(".", 1)[1], kind, 4 + k, y, name))
            edges.append((prev, comp))
            prev = comp
        edges.append((prev, "outbound"))
        edges.append((prev, "rework"))
    low = -(n - 1) / 2 - 1
    nodes += [Node("outbound", "outbound", "sink", 4 + width, 0),
              Node("reject", "reject", "sink", 2, low), Node("rework", "rework", "sink",
                                                            4 + width, low)]
    edges.append(("scanner", "reject"))
    return nodes, edges


# -- series over time ----------------------------------------------------------------------

def throughput_bins(tables: Mapping[str, pd.DataFrame], end: float, width: float = 900.0
                    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Bin edges and, per line and ``total``, panels to outbound per hour in each bin,
    one row per replication (shape ``(replications, bins)``)."""
    edges = np.arange(0.0, end + width, width)
    edges[-1] = min(edges[-1], end) if edges[-1] > end else edges[-1]
    if edges.size < 2:
        edges = np.array([0.0, max(end, 1e-9)])
    widths = np.maximum(np.diff(edges), 1e-9)
    reps = split(tables)
    lines = sorted({str(x) for r in reps for x in
                    r["panels"].loc[r["panels"]["fate"] == "outbound", "line"].dropna()})
    out = {k: np.zeros((len(reps), edges.size - 1)) for k in [*lines, "total"]}
    for i, r in enumerate(reps):
        p = r["panels"]
        fin = p[p["fate"] == "outbound"]
        for k in [*lines, "total"]:
            sel = fin if k == "total" else fin[fin["line"] == k]
            counts, _ = np.histogram(sel["finished"].to_numpy(float), bins=edges)
            out[k][i] = counts / widths * 3600.0
    return edges, out


def step_series(times: np.ndarray, values: np.ndarray, end: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """A step signal (value from each time on) as points for a ``hv`` line to ``end``."""
    order = np.argsort(times, kind="stable")
    t, v = times[order], values[order]
    if t.size == 0:
        return np.array([0.0, end]), np.array([0.0, 0.0])
    return np.append(t, end), np.append(v, v[-1])


def wip_series(panels: pd.DataFrame, end: float) -> tuple[np.ndarray, np.ndarray]:
    """Work in process (scanned, not finished) as a step signal."""
    sc = panels["scanned"].dropna().to_numpy(float)
    fi = panels["finished"].dropna().to_numpy(float)
    t = np.concatenate([[0.0], sc, fi])
    d = np.concatenate([[0.0], np.ones_like(sc), -np.ones_like(fi)])
    order = np.argsort(t, kind="stable")
    return step_series(t[order], np.cumsum(d[order]), end)


def buffer_series(signals: pd.DataFrame, end: float) -> tuple[np.ndarray, np.ndarray]:
    buf = signals[signals["signal"] == "buffer.level"]
    return step_series(buf["time"].to_numpy(float), buf["value"].to_numpy(float), end)


def lead_times(tables: Mapping[str, pd.DataFrame], t0: float) -> np.ndarray:
    """Lead times [s] scan -> outbound of the panels finished after ``t0`` (all
    replications)."""
    p = tables["panels"]
    fin = p[(p["fate"] == "outbound") & (p["finished"] >= t0)]
    return (fin["finished"] - fin["scanned"]).to_numpy(float)


# -- states --------------------------------------------------------------------------------

def gantt_rows(states: pd.DataFrame) -> list[str]:
    """The Gantt chart's rows: the scanner, then per line its fingerprinter, tables and
    turners in flow order."""
    comps = [str(c) for c in states["component"].unique()]
    keep = [c for c in comps if component_kind(c) in
            ("scanner", "fingerprinter", "turner", "table1", "table2")]

    def key(c: str) -> tuple:
        if c == "scanner":
            return ("", 0, 0, "")
        line, rest = c.split(".", 1)
        order = {"fingerprinter": 0}.get(component_kind(c), 1)
        num = int("".join(ch for ch in rest.split(".")[0] if ch.isdigit()) or 0)
        return (line, order, num, rest)

    return sorted(keep, key=key)


def utilisation_rows(kpis: Mapping[str, Any], stations: list[str] | None = None
                     ) -> list[str]:
    """Rows of the state-share chart: every station, a robot as a station
    (:func:`linesim.record.bottleneck.robot_states`; its flow in a store without them),
    its tables and its tool, in flow order: ``stations`` (the station names in the order
    of the plant's flow, :func:`plant_nodes`), else by line, fingerprinter first, then by
    name."""
    shares = kpis.get("state_shares", {})
    comps = set(shares) | {c for c in kpis.get("utilisation", {}) if c.endswith(".tool")}
    # a robot as a station (its flow and its parts) stands for its flow where the KPIs
    # have it (stores written before that have the flow only)
    comps -= {f"{c}.flow" for c in comps if component_kind(c) == "robot"}
    rank = {s: i for i, s in enumerate(stations or [])}

    def key(c: str) -> tuple:
        kind = component_kind(c)
        sub = {"flow": 0, "table1": 1, "table2": 2, "tool": 3}.get(kind, 0)
        station = c.rsplit(".", 1)[0] if kind in ("flow", "table1", "table2", "tool") else c
        if station in rank:
            return (0, "", rank[station], station, sub)
        line = "" if c == "scanner" else c.split(".", 1)[0]
        return (1, line, 0 if kind in ("scanner", "fingerprinter") else 1, station, sub)

    return sorted(comps, key=key)


def shares_with_tool(kpis: Mapping[str, Any]) -> dict[str, dict[str, float]]:
    """The KPIs' state shares with a row per tool (``patching`` and ``idle``)."""
    out = {c: dict(v) for c, v in kpis.get("state_shares", {}).items()}
    for c, u in kpis.get("utilisation", {}).items():
        if c.endswith(".tool"):
            out[c] = {"patching": float(u), "idle": max(0.0, 1.0 - float(u))}
    return out


#: The longest run [h] whose state intervals and panel movements the Gantt chart and the
#: animation draw whole; of a longer run they draw this many hours from the end of the
#: warm-up, and say so (a week's 3 million state intervals would make a page of some
#: 100 MB that a browser draws slowly if at all).  Every other chart covers the whole run.
DRAWN_HOURS = 24.0


def drawn_window(kpis: Mapping[str, Any]) -> tuple[float, float] | None:
    """The time window [s] the Gantt chart and the animation draw (:data:`DRAWN_HOURS`), or
    None for the whole run."""
    w = kpis["window"]
    end = float(w["end"])
    if end <= DRAWN_HOURS * 3600.0:
        return None
    a = float(w["start"])
    return a, min(end, a + DRAWN_HOURS * 3600.0)


def window_note(kpis: Mapping[str, Any]) -> str:
    """What a chart of :func:`drawn_window` says of its window ("" for the whole run)."""
    window = drawn_window(kpis)
    if window is None:
        return ""
    return f" — {drawn_span(kpis)}"


def drawn_span(kpis: Mapping[str, Any]) -> str:
    """The time a chart of :func:`drawn_window` covers, in words."""
    window = drawn_window(kpis)
    if window is None:
        return "the whole run"
    a, b = (x / 3600.0 for x in window)
    return (f"hours {a:g} to {b:g} of {float(kpis['window']['end']) / 3600.0:g} (at most "
            f"{DRAWN_HOURS:g} h are drawn, from the end of the warm-up)")


def in_window(df: pd.DataFrame, window: tuple[float, float] | None, start: str = "start",
              end: str = "end") -> pd.DataFrame:
    """The rows of ``df`` whose interval ``[start, end]`` overlaps ``window`` (all: None)."""
    if window is None:
        return df
    return df[(df[end] > window[0]) & (df[start] < window[1])]


def gantt_intervals(tables: Mapping[str, pd.DataFrame],
                    window: tuple[float, float] | None = None) -> pd.DataFrame:
    """The state intervals of the Gantt rows (one replication; those overlapping
    ``window``)."""
    st = in_window(tables["states"], window)
    rows = gantt_rows(st)
    g = st[st["component"].isin(rows)]
    return g[g["end"] > g["start"]]


def _visits(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Where each panel was when: panel, node, t_in, t_out (one replication)."""
    st = tables["states"]
    kinds = st["component"].astype(str).map(
        {c: component_kind(c) for c in st["component"].astype(str).unique()})
    withp = st[st["panel"].notna() & kinds.isin(["scanner", "fingerprinter", "turner"])]
    parts = [withp.groupby(["panel", "component"], sort=False)
             .agg(t_in=("start", "min"), t_out=("end", "max")).reset_index()
             .rename(columns={"component": "node"})]
    sides = tables.get("sides")
    if sides is not None and len(sides):
        parts.append(sides.rename(columns={"station": "node", "arrived": "t_in",
                                           "left": "t_out"})[["panel", "node", "t_in",
                                                              "t_out"]])
    v = pd.concat(parts, ignore_index=True).dropna(subset=["t_in"])
    v["t_out"] = v["t_out"].fillna(v["t_in"])
    v = v.sort_values(["panel", "t_in"], kind="stable")
    # the buffer: from the end of the scan to the first station of a line
    sc = v[v["node"] == "scanner"].set_index("panel")["t_out"]
    first = v[v["node"] != "scanner"].groupby("panel")["t_in"].min()
    both = sc.index.intersection(first.index)
    buf = pd.DataFrame({"panel": both, "node": "buffer", "t_in": sc.loc[both].to_numpy(),
                        "t_out": first.loc[both].to_numpy()})
    p = tables["panels"]
    fin = p[p["finished"].notna() & p["fate"].isin(["outbound", "reject", "rework"])]
    sink = pd.DataFrame({"panel": fin["panel"], "node": fin["fate"],
                         "t_in": fin["finished"], "t_out": fin["finished"] + 30.0})
    v = pd.concat([v, buf, sink], ignore_index=True)
    return v.sort_values(["panel", "t_in"], kind="stable").reset_index(drop=True)


def animation_data(tables: Mapping[str, pd.DataFrame], nodes: list[Node],
                   end: float, window: tuple[float, float] | None = None) -> dict[str, Any]:
    """Compact arrays for the animation of the line: panel visits and station states (those
    overlapping ``window``; its start is ``begin``, its end ``end``)."""
    index = {n.id: i for i, n in enumerate(nodes)}
    v = in_window(_visits(tables), window, "t_in", "t_out")
    v = v[v["node"].isin(index)]
    panels = sorted(v["panel"].astype(str).unique())
    # the stations' states; every robot as a station (its flow and its parts), as the
    # bottleneck method and the state-share chart see it
    st = in_window(pd.concat([tables["states"], robots(tables)], ignore_index=True), window)
    # per distinct component (not per row): is it a station of the diagram, and which node
    comp_code, comps = pd.factorize(st["component"].astype(str))
    node_of = np.array([index[c] if c in index
                        and component_kind(c) in ("scanner", "fingerprinter", "turner", "robot")
                        else -1 for c in comps], dtype=np.int32)
    node = node_of[comp_code] if comps.size else np.zeros(0, np.int32)
    keep = (node >= 0) & (st["end"] > st["start"]).to_numpy(bool)
    station_rows, node = st[keep], node[keep]
    state = station_rows["state_name"].astype(str)
    names = sorted(state.unique(), key=state_rank)
    return {
        "end": float(end if window is None else window[1]),
        **({} if window is None else {"begin": float(window[0])}),
        "panels": panels,
        "visit_panel": pd.Categorical(v["panel"].astype(str), categories=panels).codes
        .astype(np.int32),
        "visit_node": v["node"].map(index).to_numpy(np.int32),
        "visit_in": v["t_in"].to_numpy(np.float64),
        "visit_out": v["t_out"].to_numpy(np.float64),
        "state_names": names,
        "state_colors": [state_color(s) for s in names],
        "state_node": node,
        "state_code": pd.Categorical(state, categories=names).codes.astype(np.int32),
        "state_start": station_rows["start"].to_numpy(np.float64),
        "state_end": station_rows["end"].to_numpy(np.float64),
    }


def fate_links(tables: Mapping[str, pd.DataFrame]) -> tuple[list[str], list[tuple[int, int,
                                                                                  float]]]:
    """Nodes and links (source, target, panels per replication) of the Sankey of fates."""
    from linesim.record.kpi import reason_category

    p = tables["panels"]
    n_rep = replications(tables)
    labels: list[str] = ["scanned"]
    idx = {"scanned": 0}

    def node(name: str) -> int:
        if name not in idx:
            idx[name] = len(labels)
            labels.append(name)
        return idx[name]

    links: dict[tuple[int, int], float] = {}
    scanned = p[p["scanned"].notna()]
    for row in scanned.assign(
            cat=scanned["reason"].fillna("").map(lambda r: reason_category(r) if r else "")
    ).groupby(["line", "fate", "cat"], dropna=False).size().reset_index(name="n").itertuples():
        fate = str(row.fate)
        target = {"outbound": "outbound", "in_process": "in process",
                  "inbound": "in process"}.get(fate, f"{fate}: {row.cat}" if row.cat else fate)
        if isinstance(row.line, str) and row.line:
            a = node(row.line)
            links[(0, a)] = links.get((0, a), 0.0) + row.n / n_rep
            src = a
        else:
            src = 0
        b = node(target)
        links[(src, b)] = links.get((src, b), 0.0) + row.n / n_rep
    return labels, [(a, b, v) for (a, b), v in links.items()]
