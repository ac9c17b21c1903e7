"""The interactive report of a run: one offline HTML page of plotly charts.

The page holds plotly.js once (inline: it opens without a network) and one element per
section (``plant``, ``bottleneck``, ``utilisation``, ``throughput``, ``wip``, ``lead-time``,
``fates``, ``gantt``, ``animation``, ``kpis``).  Figures are plain plotly JSON (no figure
objects: building 100k-interval Gantt charts through plotly's validators would take seconds);
large arrays go in as base64 typed arrays, which plotly.js reads directly.  The Gantt chart
and the long series are WebGL traces (``scattergl``, one trace per row and state); where the
browser has no WebGL the page draws them as SVG traces instead.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import pandas as pd

from linesim.report import SECTIONS as SECTIONS
from linesim.report import data as D

_FONT = {"family": "system-ui, sans-serif", "size": 12}


class Typed:
    """A numpy array written as a plotly typed array (``{"dtype", "bdata"}``)."""

    def __init__(self, a: np.ndarray, dtype: str = "f8") -> None:
        self.a = np.ascontiguousarray(a, dtype={"f8": "<f8", "f4": "<f4", "i4": "<i4",
                                                "i2": "<i2", "u2": "<u2", "u1": "u1"}[dtype])
        self.dtype = dtype


def _default(o: Any) -> Any:
    if isinstance(o, Typed):
        return {"dtype": o.dtype, "bdata": base64.b64encode(o.a.tobytes()).decode("ascii")}
    if isinstance(o, np.ndarray):
        return [None if isinstance(x, float) and not math.isfinite(x) else x
                for x in o.tolist()]
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return None if not np.isfinite(o) else float(o)
    raise TypeError(f"cannot write {type(o).__name__} to the report")


def to_js(obj: Any) -> str:
    """JSON for a ``<script>`` block (``</`` escaped)."""
    return json.dumps(obj, default=_default, separators=(",", ":")).replace("</", "<\\/")


#: The top margin of every chart [px]: the tool bar (plotly's mode bar, at the top right
#: while the mouse is over the chart) has the upper row of it, the title the lower
#: (``_TITLE_PAD`` below the top), so that a long title never runs under the tool bar.
_TOP_MARGIN = 80
_TITLE_PAD = 34


def _layout(title: str, **kw: Any) -> dict[str, Any]:
    base = {"title": {"text": title, "x": 0.01, "xanchor": "left", "yref": "container",
                      "y": 1.0, "yanchor": "top", "pad": {"t": _TITLE_PAD}}, "font": _FONT,
            "margin": {"l": 60, "r": 20, "t": _TOP_MARGIN, "b": 50}, "template": None,
            "plot_bgcolor": "#ffffff", "paper_bgcolor": "#ffffff",
            "legend": {"orientation": "h", "y": -0.18}}
    base.update(kw)
    return base


def _axis(title: str, **kw: Any) -> dict[str, Any]:
    return {"title": {"text": title}, "gridcolor": "#eeeeee", "zeroline": False, **kw}


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


# -- sections ----------------------------------------------------------------------------

def fig_plant(nodes: list[D.Node], edges: list[tuple[str, str]], kpis: Mapping[str, Any]
              ) -> dict[str, Any]:
    """The layout as a flow diagram: every station coloured by its utilisation, the main
    bottleneck marked; the sinks labelled with their panel counts."""
    pos = {n.id: n for n in nodes}
    util = kpis.get("utilisation", {})
    b = kpis.get("bottleneck", {})
    bst = b.get("stations", {})
    main = b.get("component")
    fates = kpis.get("panels", {})
    ex, ey = [], []
    annotations = []
    for a, c in edges:
        pa, pc = pos[a], pos[c]
        ex += [pa.x, pc.x, None]
        ey += [pa.y, pc.y, None]
        annotations.append({"x": pc.x - 0.18 * (pc.x - pa.x), "y": pc.y - 0.18 * (pc.y - pa.y),
                            "ax": pa.x + 0.5 * (pc.x - pa.x), "ay": pa.y + 0.5 * (pc.y - pa.y),
                            "xref": "x", "yref": "y", "axref": "x", "ayref": "y", "text": "",
                            "showarrow": True, "arrowhead": 2, "arrowwidth": 1.2,
                            "arrowcolor": "#999999"})
    st_x, st_y, st_u, st_text, st_hover, st_line = [], [], [], [], [], []
    sk_x, sk_y, sk_text, sk_hover = [], [], [], []
    for n in nodes:
        if n.kind in ("source", "sink", "buffer"):
            if n.kind == "buffer":
                bf = kpis.get("buffer", {})
                txt = f"buffer<br>{bf.get('mean', 0):.1f} mean"
                hov = (f"buffer: mean {bf.get('mean', 0):.1f}, max {bf.get('max', 0):.0f} "
                       "panels (after warm-up)")
            elif n.kind == "source":
                txt, hov = "inbound", "inbound storage (panels waiting to be scanned)"
            else:
                count = fates.get(n.id, 0)
                txt = f"{n.label}<br>{count:.0f}"
                hov = f"{n.label}: {count:.0f} panels (whole run)"
            sk_x.append(n.x)
            sk_y.append(n.y)
            sk_text.append(txt)
            sk_hover.append(hov)
            continue
        # a robot as a station (its flow and parts); its flow in stores without that
        comp = f"{n.id}.flow" if n.kind == "robot" and n.id not in util else n.id
        u = float(util.get(comp, 0.0))
        sh = bst.get(n.id, {})
        st_x.append(n.x)
        st_y.append(n.y)
        st_u.append(u)
        st_line.append(4 if n.id == main else 1)
        st_text.append(f"{n.label}<br>{100 * u:.0f} %")
        parts = [f"<b>{n.id}</b>", f"utilisation {_pct(u)} (after warm-up)"]
        if sh:
            parts.append(f"bottleneck: sole {_pct(sh.get('sole', 0))}, shifting "
                         f"{_pct(sh.get('shifting', 0))} of the time")
        for s, v in sorted(kpis.get("state_shares", {}).get(comp, {}).items(),
                           key=lambda kv: D.state_rank(kv[0])):
            parts.append(f"{s}: {_pct(v)}")
        st_hover.append("<br>".join(parts))
    data = [
        {"type": "scatter", "mode": "lines", "x": ex, "y": ey, "hoverinfo": "skip",
         "line": {"color": "#bbbbbb", "width": 1.5}, "showlegend": False},
        {"type": "scatter", "mode": "markers+text", "x": sk_x, "y": sk_y, "text": sk_text,
         "hovertext": sk_hover, "hoverinfo": "text", "textposition": "middle center",
         "marker": {"symbol": "circle", "size": 46, "color": "#f3f3f3",
                    "line": {"color": "#888888", "width": 1}}, "showlegend": False,
         "textfont": {"size": 10}},
        {"type": "scatter", "mode": "markers+text", "x": st_x, "y": st_y, "text": st_text,
         "hovertext": st_hover, "hoverinfo": "text", "textposition": "middle center",
         "textfont": {"size": 10, "color": "#000000"},
         "marker": {"symbol": "square", "size": 58, "color": st_u, "cmin": 0, "cmax": 1,
                    "colorscale": [[0, "#f7fbff"], [0.5, "#9ecae1"], [0.8, "#fdae6b"],
                                   [1, "#e6550d"]],
                    "colorbar": {"title": {"text": "utilisation"}, "tickformat": ".0%",
                                 "len": 0.8},
                    "line": {"color": ["#c00000" if w > 1 else "#555555" for w in st_line],
                             "width": st_line}},
         "showlegend": False},
    ]
    if main is not None and main in pos:
        n = pos[main]
        annotations.append({"x": n.x, "y": n.y + 0.42, "xref": "x", "yref": "y",
                            "text": "<b>bottleneck</b>", "showarrow": False,
                            "font": {"color": "#c00000", "size": 12}})
    xs = [n.x for n in nodes]
    ys = [n.y for n in nodes]
    return {"data": data, "layout": _layout(
        "The plant: stations coloured by utilisation after warm-up; red frame: the main "
        "bottleneck (active periods)",
        xaxis={"visible": False, "range": [min(xs) - 0.6, max(xs) + 0.6]},
        yaxis={"visible": False, "range": [min(ys) - 0.7, max(ys) + 0.7]},
        annotations=annotations, height=max(320, 130 * (max(ys) - min(ys) + 1.4)),
        hovermode="closest", margin={"l": 10, "r": 10, "t": _TOP_MARGIN, "b": 10})}


def fig_bottleneck(kpis: Mapping[str, Any]) -> dict[str, Any]:
    """Shares of time each station is the sole and the shifting bottleneck (stacked), with
    replications the mean and its interval and the share of replications each station is
    the main bottleneck."""
    b = kpis["bottleneck"]
    st = b.get("stations", {})
    iv = kpis.get("intervals", {})
    order = sorted(st, key=lambda c: (st[c]["total"], st[c]["sole"]))
    data: list[dict[str, Any]] = []
    for key, color in (("sole", "#c00000"), ("shifting", "#f4a582")):
        tr: dict[str, Any] = {
            "type": "bar", "orientation": "h", "name": f"{key} bottleneck",
            "y": order, "x": [st[c][key] for c in order], "marker": {"color": color},
            "hovertemplate": f"%{{y}}: {key} %{{x:.1%}} of the time<extra></extra>"}
        if iv:
            hi = [(iv.get(f"bottleneck.stations.{c}.{key}") or {}).get("high") for c in order]
            lo = [(iv.get(f"bottleneck.stations.{c}.{key}") or {}).get("low") for c in order]
            m = [st[c][key] for c in order]
            tr["error_x"] = {"type": "data", "symmetric": False,
                             "array": [0 if h is None else h - v for h, v in zip(hi, m,
                                                                                   strict=True)],
                             "arrayminus": [0 if lo_ is None else v - lo_ for lo_, v in
                                            zip(lo, m, strict=True)],
                             "color": "#333333", "thickness": 1}
        data.append(tr)
    reps = b.get("replications")
    title = (f"Main bottleneck: <b>{b.get('component')}</b>. Share of the time after warm-up"
             " each station is the sole / shifting bottleneck"
             + (" (mean and 95 % interval)" if iv else ""))
    lay = _layout(title, barmode="stack" if not iv else "group",
                  xaxis=_axis("share of time", tickformat=".0%"),
                  yaxis=_axis("", automargin=True),
                  height=max(300, 24 * len(order) + 140))
    if reps:
        data.append({"type": "bar", "orientation": "h", "name": "main bottleneck in (share of "
                     "replications)", "y": order, "x": [reps.get(c, 0.0) for c in order],
                     "marker": {"color": "#5e3c99"}, "xaxis": "x2",
                     "hovertemplate": "%{y}: main bottleneck in %{x:.0%} of the replications"
                                      "<extra></extra>"})
        lay["xaxis"]["domain"] = [0, 0.62]
        lay["xaxis2"] = _axis("share of replications", domain=[0.7, 1.0], tickformat=".0%",
                              range=[0, 1], anchor="y")
    return {"data": data, "layout": lay}


def fig_bottleneck_timeline(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any],
                            walk_intervals: pd.DataFrame) -> dict[str, Any]:
    """The momentary bottleneck over time: sole and shifting intervals per station."""
    comps = sorted(walk_intervals["component"].unique()) if len(walk_intervals) else []
    data = []
    for kind, color in (("sole", "#c00000"), ("shifting", "#f4a582")):
        g = walk_intervals[walk_intervals["kind"] == kind]
        x = np.full(3 * len(g), np.nan)
        x[0::3] = g["start"].to_numpy(float) / 3600.0
        x[1::3] = g["end"].to_numpy(float) / 3600.0
        y = np.full(3 * len(g), np.nan)
        rows = g["component"].map({c: i for i, c in enumerate(comps)}).to_numpy(float)
        y[0::3] = rows
        y[1::3] = rows
        data.append({"type": "scattergl", "mode": "lines", "name": f"{kind} bottleneck",
                     "x": Typed(x, "f4"), "y": Typed(y, "f4"),
                     "line": {"color": color, "width": 10 if kind == "sole" else 6},
                     "hovertemplate": f"{kind} bottleneck at %{{x:.3f}} h<extra></extra>"})
    t0 = kpis["window"]["start"] / 3600.0
    lay = _layout("The momentary bottleneck over time (one replication)",
                  xaxis=_axis("simulated time [h]"),
                  yaxis=_axis("", tickvals=list(range(len(comps))), ticktext=comps,
                              automargin=True, range=[-0.7, len(comps) - 0.3]),
                  shapes=[_warmup_shape(t0)], height=max(220, 26 * len(comps) + 120))
    return {"data": data, "layout": lay}


def _warmup_shape(t0_h: float) -> dict[str, Any]:
    return {"type": "rect", "xref": "x", "yref": "paper", "x0": 0, "x1": t0_h, "y0": 0,
            "y1": 1, "fillcolor": "#000000", "opacity": 0.07, "line": {"width": 0},
            "layer": "below"}


def fig_utilisation(kpis: Mapping[str, Any], stations: list[str] | None = None
                    ) -> dict[str, Any]:
    """Share of the time after warm-up in each state, per component (robots: flow, tables,
    tool; ``stations`` in flow order), one colour per state."""
    shares = D.shares_with_tool(kpis)
    rows = [r for r in D.utilisation_rows(kpis, stations) if r in shares]
    names = sorted({s for r in rows for s in shares[r]}, key=D.state_rank)
    data = [{"type": "bar", "orientation": "h", "name": s, "y": rows,
             "x": [shares[r].get(s, 0.0) for r in rows], "marker": {"color": D.state_color(s)},
             "hovertemplate": f"%{{y}}: {s} %{{x:.1%}}<extra></extra>"} for s in names]
    return {"data": data, "layout": _layout(
        "Share of the time after warm-up in each state (robots: as stations, XY-Tables, tool)"
        + (f"; mean of {kpis['replications']} replications" if kpis.get("replications")
           else ""),
        barmode="stack", xaxis=_axis("share of time", tickformat=".0%", range=[0, 1]),
        yaxis=_axis("", autorange="reversed", automargin=True),
        height=max(360, 20 * len(rows) + 160),
        legend={"orientation": "h", "y": -0.08, "traceorder": "normal"})}


def fig_throughput(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any]
                   ) -> dict[str, Any]:
    """Panels to outbound per hour in 15-minute bins, per line and in total; warm-up
    shaded; with replications the mean and its 95 % interval per bin."""
    end = kpis["window"]["end"]
    edges, series = D.throughput_bins(tables, end)
    mid = (edges[:-1] + edges[1:]) / 2 / 3600.0
    data: list[dict[str, Any]] = []
    palette = ["#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
    n_rep = next(iter(series.values())).shape[0]
    for i, (name, v) in enumerate(series.items()):
        color = "#000000" if name == "total" else palette[i % len(palette)]
        mean = v.mean(axis=0)
        if n_rep > 1:
            from linesim.study.stats import t_interval  # scipy: only with replications

            ci = [t_interval(v[:, k]) for k in range(v.shape[1])]
            lo = np.array([c["ci_low"] for c in ci])
            hi = np.array([c["ci_high"] for c in ci])
            data.append({"type": "scatter", "mode": "lines", "x": mid, "y": hi,
                         "line": {"width": 0}, "showlegend": False, "hoverinfo": "skip",
                         "legendgroup": name})
            data.append({"type": "scatter", "mode": "lines", "x": mid, "y": lo,
                         "fill": "tonexty", "fillcolor": color, "opacity": 0.2,
                         "line": {"width": 0}, "name": f"{name}: 95 % interval",
                         "hoverinfo": "skip", "legendgroup": name})
        data.append({"type": "scatter", "mode": "lines+markers", "x": mid, "y": mean,
                     "name": name, "legendgroup": name,
                     "line": {"color": color, "width": 2.5 if name == "total" else 1.5},
                     "hovertemplate": f"{name}: %{{y:.1f}} panels/h at %{{x:.2f}} h"
                                      "<extra></extra>"})
    th = kpis["throughput"]["panels_per_hour"]
    t0 = kpis["window"]["start"] / 3600.0
    return {"data": data, "layout": _layout(
        f"Throughput to outbound, 15-minute bins; mean after warm-up {th:.1f} panels/h"
        + (f" ({n_rep} replications, mean and 95 % interval per bin)" if n_rep > 1 else ""),
        xaxis=_axis("simulated time [h]"), yaxis=_axis("panels / h", rangemode="tozero"),
        shapes=[_warmup_shape(t0), {"type": "line", "xref": "paper", "x0": 0, "x1": 1,
                                    "y0": th, "y1": th, "line": {"dash": "dash",
                                                                 "color": "#2ca02c"}}],
        annotations=[{"x": t0 / 2, "y": 1, "xref": "x", "yref": "paper", "text": "warm-up",
                      "showarrow": False, "yanchor": "bottom"}], height=420)}


def fig_wip(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any],
            capacity: float | None) -> dict[str, Any]:
    """Work in process and buffer level over time (one replication)."""
    end = kpis["window"]["end"]
    t, w = D.wip_series(tables["panels"], end)
    tb, vb = D.buffer_series(tables["signals"], end)
    data = [{"type": "scattergl", "mode": "lines", "x": Typed(t / 3600.0, "f4"),
             "y": Typed(w, "f4"),
             "name": "work in process (scanned, not finished)", "line": {"shape": "hv",
                                                                         "color": "#1f77b4"},
             "hovertemplate": "%{y:.0f} panels in process at %{x:.3f} h<extra></extra>"},
            {"type": "scattergl", "mode": "lines", "x": Typed(tb / 3600.0, "f4"),
             "y": Typed(vb, "f4"),
             "name": "panels in the buffer", "line": {"shape": "hv", "color": "#ff7f0e"},
             "hovertemplate": "%{y:.0f} panels in the buffer at %{x:.3f} h<extra></extra>"}]
    shapes = [_warmup_shape(kpis["window"]["start"] / 3600.0)]
    if capacity:
        shapes.append({"type": "line", "xref": "paper", "x0": 0, "x1": 1, "y0": capacity,
                       "y1": capacity, "line": {"dash": "dot", "color": "#d62728"}})
    n = kpis.get("replications")
    return {"data": data, "layout": _layout(
        "Work in process and buffer level" + (f" (replication 0 of {n})" if n else "")
        + (f"; buffer capacity {capacity:g} (dotted)" if capacity else ""),
        xaxis=_axis("simulated time [h]"), yaxis=_axis("panels", rangemode="tozero"),
        shapes=shapes, height=380)}


def fig_lead_time(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any]
                  ) -> dict[str, Any]:
    """The distribution of lead times (scan to outbound) after warm-up, with p50, p90, p95."""
    lead = D.lead_times(tables, kpis["window"]["start"]) / 60.0
    shapes, ann = [], []
    for q, dash in ((50, "solid"), (90, "dash"), (95, "dot")):
        if lead.size:
            v = float(np.percentile(lead, q))
            shapes.append({"type": "line", "xref": "x", "yref": "paper", "x0": v, "x1": v,
                           "y0": 0, "y1": 1, "line": {"dash": dash, "color": "#000000"}})
            ann.append({"x": v, "y": 1, "xref": "x", "yref": "paper", "yanchor": "bottom",
                        "text": f"p{q} {v:.1f} min", "showarrow": False})
    n = kpis.get("replications")
    return {"data": [{"type": "histogram", "x": lead, "nbinsx": 50,
                      "marker": {"color": "#1f77b4"}, "name": "panels",
                      "hovertemplate": "%{x} min: %{y} panels<extra></extra>"}],
            "layout": _layout(
                f"Lead time scan → outbound of the {lead.size} panels finished after warm-up"
                + (f" (all {n} replications)" if n else ""),
                xaxis=_axis("lead time [min]"), yaxis=_axis("panels"), shapes=shapes,
                annotations=ann, height=380, bargap=0.02)}


def fig_fates(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any]) -> dict[str, Any]:
    labels, links = D.fate_links(tables)
    n = kpis.get("replications")
    return {"data": [{"type": "sankey", "arrangement": "snap",
                      "node": {"label": labels, "pad": 12, "thickness": 16,
                               "color": ["#6baed6" if lb.startswith(("scanned", "line"))
                                         else "#31a354" if lb == "outbound"
                                         else "#bdbdbd" if lb == "in process"
                                         else "#de2d26" for lb in labels]},
                      "link": {"source": [a for a, _, _ in links],
                               "target": [b for _, b, _ in links],
                               "value": [v for _, _, v in links],
                               "hovertemplate": "%{source.label} → %{target.label}: "
                                                "%{value:.1f} panels<extra></extra>"}}],
            "layout": _layout("Fates of the scanned panels over the whole run"
                              + (f" (mean panels per replication, {n} replications)"
                                 if n else " (panels)"), height=460)}


def int_typed(a: np.ndarray) -> Typed:
    """Whole numbers as the smallest typed array that holds them (``u1``, ``i2``, ``i4``)."""
    a = np.asarray(a)
    lo, hi = (int(a.min()), int(a.max())) if a.size else (0, 0)
    dtype = "u1" if lo >= 0 and hi < 256 else "i2" if -32768 <= lo and hi < 32768 else "i4"
    return Typed(a, dtype)


def fig_gantt(tables: Mapping[str, pd.DataFrame], kpis: Mapping[str, Any]
              ) -> tuple[dict[str, Any], list[str]]:
    """States of every xy-table, the scanner, the fingerprinters and the turners over the
    whole run (zoom with the mouse; the panel id on hover): one WebGL trace per row and
    state, each interval a thick line segment.

    Each trace carries its intervals compactly (``intervals``: start and end [h] as
    float32, the panel as an index into the page's list of panels); the page's script
    makes the segments (start, end, gap) and the hover text from them."""
    g = D.gantt_intervals(tables, D.drawn_window(kpis))
    rows = D.gantt_rows(g) if len(g) else []
    pv = g["panel"]
    pv = pv.astype(str).where(pv.notna())
    panels = sorted(pv.dropna().unique())
    row = g["component"].astype(str).map({c: i for i, c in enumerate(rows)}).to_numpy(np.int64)
    names = sorted(g["state_name"].astype(str).unique())
    code = pd.Categorical(g["state_name"].astype(str), categories=names).codes.astype(np.int64)
    pi = pd.Categorical(pv, categories=panels).codes.astype(np.int64)  # -1: no panel
    start = g["start"].to_numpy(float) / 3600.0
    end = g["end"].to_numpy(float) / 3600.0
    order = np.lexsort((start, code, row))
    row, code, pi, start, end = row[order], code[order], pi[order], start[order], end[order]
    key = row * len(names) + code
    cut = np.flatnonzero(np.diff(key)) + 1
    data = []
    seen: set[str] = set()
    for lo, hi in zip(np.r_[0, cut], np.r_[cut, key.size], strict=True):
        if hi <= lo:
            continue
        r, name = int(row[lo]), names[int(code[lo])]
        data.append({
            "type": "scattergl", "mode": "lines", "name": name, "legendgroup": name,
            "showlegend": name not in seen, "legendrank": 1000 + D.state_rank(name),
            "intervals": {"row": r, "start": Typed(start[lo:hi], "f4"),
                          "end": Typed(end[lo:hi], "f4"), "panel": int_typed(pi[lo:hi])},
            "line": {"color": D.state_color(name), "width": 9},
            "hovertemplate": f"%{{text}}<br>{rows[r]}: {name}<br>%{{x:.4f}} h"
                             "<extra></extra>"})
        seen.add(name)
    n = kpis.get("replications")
    t0 = kpis["window"]["start"] / 3600.0
    lay = _layout("States of the scanner, fingerprinters, XY-Tables and turners over "
                  + D.drawn_span(kpis) + (f" (replication 0 of {n})" if n else "")
                  + " — drag to zoom, double-click to reset; hover for the panel",
                  xaxis=_axis("simulated time [h]"),
                  yaxis=_axis("", tickvals=list(range(len(rows))), ticktext=rows,
                              autorange="reversed", automargin=True, fixedrange=True),
                  shapes=[_warmup_shape(t0)], height=max(360, 24 * len(rows) + 150),
                  hovermode="closest")
    return {"data": data, "layout": lay}, panels


def animation(tables: Mapping[str, pd.DataFrame], nodes: list[D.Node],
              edges: list[tuple[str, str]], kpis: Mapping[str, Any]) -> dict[str, Any]:
    """The figure and the data of the animation (driven by the page's script)."""
    anim = D.animation_data(tables, nodes, kpis["window"]["end"], D.drawn_window(kpis))
    ex, ey = [], []
    pos = {n.id: n for n in nodes}
    for a, c in edges:
        ex += [pos[a].x, pos[c].x, None]
        ey += [pos[a].y, pos[c].y, None]
    fig = {"data": [
        {"type": "scatter", "mode": "lines", "x": ex, "y": ey, "hoverinfo": "skip",
         "line": {"color": "#cccccc", "width": 1.5}, "showlegend": False},
        {"type": "scatter", "mode": "markers+text", "x": [n.x for n in nodes],
         "y": [n.y for n in nodes], "text": [n.label for n in nodes],
         "textposition": "bottom center", "textfont": {"size": 9}, "hoverinfo": "text",
         "hovertext": [n.id for n in nodes], "showlegend": False,
         "marker": {"symbol": "square", "size": 34, "color": ["#eeeeee"] * len(nodes),
                    "line": {"color": "#555555", "width": 1}}},
        {"type": "scatter", "mode": "markers", "x": [], "y": [], "text": [],
         "hovertemplate": "%{text}<extra></extra>", "showlegend": False,
         "marker": {"symbol": "diamond", "size": 9, "color": "#1f1f1f",
                    "line": {"color": "#ffffff", "width": 1}}},
    ] + [{"type": "scatter", "mode": "markers", "x": [None], "y": [None], "name": s,
          "marker": {"symbol": "square", "size": 12, "color": c}}
         for s, c in zip(anim["state_names"], anim["state_colors"], strict=True)],
        "layout": _layout(
            "The line, animated from the results store: panels (diamonds) and station "
            "states (colours)" + (" — replication 0" if kpis.get("replications") else "")
            + D.window_note(kpis),
            xaxis={"visible": False, "range": [min(n.x for n in nodes) - 0.6,
                                               max(n.x for n in nodes) + 0.6]},
            yaxis={"visible": False, "range": [min(n.y for n in nodes) - 0.8,
                                               max(n.y for n in nodes) + 0.8]},
            height=max(320, 120 * (max(n.y for n in nodes) - min(n.y for n in nodes) + 1.6)),
            margin={"l": 10, "r": 10, "t": _TOP_MARGIN, "b": 10}, hovermode="closest")}
    payload = {
        "end": anim["end"], **({"begin": anim["begin"]} if "begin" in anim else {}),
        "panels": anim["panels"],
        "nodes": [[n.x, n.y] for n in nodes],
        "vp": int_typed(anim["visit_panel"]), "vn": int_typed(anim["visit_node"]),
        "vi": Typed(anim["visit_in"], "f4"), "vo": Typed(anim["visit_out"], "f4"),
        "colors": anim["state_colors"], "names": anim["state_names"],
        "sn": int_typed(anim["state_node"]), "sc": int_typed(anim["state_code"]),
        "ss": Typed(anim["state_start"], "f4"), "se": Typed(anim["state_end"], "f4"),
    }
    return {"figure": fig, "data": payload}


# -- the key figures -----------------------------------------------------------------------

def _value(kpis: Mapping[str, Any], path: str | tuple[str, ...], scale: float = 1.0,
           nd: int = 1) -> str:
    """A KPI by its path (a tuple of keys, or a dotted path whose keys hold no dot), with its
    95 % interval when the run has replications."""
    keys = tuple(path.split(".")) if isinstance(path, str) else path
    iv = kpis.get("intervals", {}).get(".".join(keys))
    v: Any = kpis
    for k in keys:
        v = v.get(k) if isinstance(v, Mapping) else None
    if v is None or isinstance(v, str | bool):
        return "—" if v is None else html.escape(str(v))
    text = f"{v * scale:,.{nd}f}"
    if iv is not None:
        if iv["low"] is None or iv["high"] is None:
            text += f" <span class='ci'>(n = {iv['n']}, no interval)</span>"
        else:
            half = (iv["high"] - iv["low"]) / 2 * scale
            text += (f" ± {half:,.{nd}f} <span class='ci'>[{iv['low'] * scale:,.{nd}f}, "
                     f"{iv['high'] * scale:,.{nd}f}], n = {iv['n']}</span>")
    return text


def kpi_tables(kpis: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """The key figures as grouped tables, each with its unit and time window."""
    w = kpis["window"]
    win = f"after warm-up: {w['start'] / 3600:.2f} – {w['end'] / 3600:.2f} h ({w['hours']:.2f} h)"
    whole = f"whole run: 0 – {kpis.get('simulated_seconds', w['end']) / 3600:.2f} h"
    reps = kpis.get("replications")
    groups: list[tuple[str, str, list[tuple[str, str, str]]]] = []
    groups.append(("Throughput", win, [
        ("panels to outbound", _value(kpis, "throughput.panels_per_hour"), "panels / h"),
        ("patches", _value(kpis, "throughput.patches_per_hour", nd=0), "patches / h"),
        ("panel area to outbound", _value(kpis, "throughput.m2_per_hour"), "m² / h"),
        ("panels out", _value(kpis, "throughput.panels_out", nd=0 if not reps else 1),
         "panels"),
        ("patches set", _value(kpis, "throughput.patches", nd=0 if not reps else 1),
         "patches")]))
    groups.append(("Lead time, scan → outbound",
                   f"panels finished {win}", [
                       (k, _value(kpis, f"lead_time.{k}", 1 / 60), "min")
                       for k in ("mean", "p50", "p90", "p95", "max")]
                   + [("panels", _value(kpis, "lead_time.n", nd=0 if not reps else 1),
                       "panels")]))
    wip = [("work in process (mean)", _value(kpis, "wip.mean"), "panels")]
    if "buffer" in kpis:
        wip += [("buffer level (mean)", _value(kpis, "buffer.mean"), "panels"),
                ("buffer level (max)", _value(kpis, "buffer.max", nd=0 if not reps else 1),
                 "panels")]
    groups.append(("Work in process and buffer", f"time averages {win}", wip))
    b = kpis["bottleneck"]
    brows = [("main bottleneck", html.escape(str(b.get("component"))), "station"),
             ("… sole bottleneck", _value(kpis, "bottleneck.sole", 100), "% of time"),
             ("… shifting bottleneck", _value(kpis, "bottleneck.shifting", 100), "% of time"),
             ("no station active", _value(kpis, "bottleneck.no_bottleneck", 100),
              "% of time")]
    if b.get("replications"):
        brows.append(("main bottleneck in", ", ".join(
            f"{html.escape(c)} {100 * v:.0f} %" for c, v in b["replications"].items()),
            "% of replications"))
    for line, v in (b.get("by_line") or {}).items():
        brows.append((f"bottleneck of {html.escape(line)}", html.escape(str(v["component"])),
                      "station"))
    for robot, v in (b.get("within") or {}).items():
        brows.append((f"within {html.escape(robot)}", html.escape(str(v["component"])),
                      "part (XY-Table or tool)"))
    for c, _ in sorted(b.get("stations", {}).items(), key=lambda kv: -kv[1]["total"]):
        brows.append((f"{html.escape(c)}: sole / shifting",
                      f"{_value(kpis, ('bottleneck', 'stations', c, 'sole'), 100)} / "
                      f"{_value(kpis, ('bottleneck', 'stations', c, 'shifting'), 100)}",
                      "% of time"))
        brows.append((f"{html.escape(c)}: mean active period",
                      _value(kpis, ("bottleneck", "stations", c, "mean_active_period")), "s"))
    groups.append(("Bottleneck (active periods, Roser et al. 2002)", win, brows))
    urows = [(html.escape(c), _value(kpis, ("utilisation", c), 100), "% of time")
             for c in kpis.get("utilisation", {})]
    urows += [(f"{html.escape(c)} blocked", _value(kpis, ("blocking", c), 100), "% of time")
              for c, v in kpis.get("blocking", {}).items() if v > 0]
    urows += [(f"{html.escape(c)} starved", _value(kpis, ("starving", c), 100), "% of time")
              for c, v in kpis.get("starving", {}).items() if v > 0]
    groups.append(("Utilisation, blocking, starving", win, urows))
    groups.append(("Panels by fate", whole, [
        (html.escape(k), _value(kpis, ("panels", k), nd=0 if not reps else 1), "panels")
        for k in kpis.get("panels", {})]))
    if kpis.get("rejects_by_reason"):
        groups.append(("Rejects and diverts by reason", whole, [
            (html.escape(k), _value(kpis, ("rejects_by_reason", k), nd=0 if not reps else 1),
             "panels") for k in kpis["rejects_by_reason"]]))
    seeds = meta.get("seed")
    run_rows = [("simulated", f"{kpis.get('simulated_seconds', 0) / 3600:.2f}", "h"),
                ("wall time", f"{kpis.get('wall_seconds', 0):.1f}", "s"),
                ("deadline misses of the optimisation stack",
                 _value(kpis, "deadline_misses", nd=0 if not reps else 1), "panels"),
                ("fidelity", html.escape(str(meta.get("fidelity"))), ""),
                ("seed" + ("s" if isinstance(seeds, list) else ""),
                 html.escape(", ".join(map(str, seeds)) if isinstance(seeds, list)
                             else str(seeds)), "")]
    if reps:
        run_rows.insert(0, ("replications", str(reps), "runs"))
    groups.append(("Run", whole, run_rows))
    out = []
    note = ("<p class='meta'>With replications every figure is the mean ± the half-width of "
            "its 95 % Student-t interval [low, high] over the n replications.</p>"
            if reps else "")
    for title, window, rows in groups:
        body = "".join(f"<tr><th>{k}</th><td>{v}</td><td class='unit'>{u}</td></tr>"
                       for k, v, u in rows)
        out.append(f"<table class='kpi'><caption><b>{html.escape(title)}</b> "
                   f"<span class='window'>({html.escape(window)})</span></caption>"
                   f"<thead><tr><th>figure</th><th>value</th><th>unit</th></tr></thead>"
                   f"<tbody>{body}</tbody></table>")
    return note + "".join(out)


# -- the page ------------------------------------------------------------------------------

def _script() -> str:
    """The page's script (``report.js`` beside this module)."""
    from importlib import resources

    return (resources.files("linesim.report") / "report.js").read_text(encoding="utf-8")



_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222;
       padding: 0 1em; }
section { margin: 1.5em 0 2.5em; }
h2 { border-bottom: 1px solid #ddd; padding-bottom: 0.2em; }
table.kpi { border-collapse: collapse; margin: 0.5em 1.5em 1.5em 0; display: inline-table;
            vertical-align: top; min-width: 30em; }
table.kpi caption { text-align: left; padding: 0.3em 0; }
table.kpi th, table.kpi td { border-bottom: 1px solid #e5e5e5; padding: 3px 10px;
                             text-align: left; font-size: 13px; }
table.kpi thead th { background: #f5f5f5; }
td.unit { color: #666; } .ci, .window, .meta { color: #666; font-size: 12px; }
nav a { margin-right: 0.9em; font-size: 14px; }
.controls { margin: 0.4em 0; font-size: 14px; } .controls input[type=range] { width: 55%; }
figure { display: inline-block; margin: 0.4em; } figure img { max-width: 540px;
         border: 1px solid #eee; }
"""


#: A station is called busy but seldom the bottleneck in the report's note when its
#: utilisation after warm-up is at least ``BUSY_NOTE[0]`` and its share of time as sole or
#: shifting bottleneck below ``BUSY_NOTE[1]``.
BUSY_NOTE = (0.8, 0.10)


def bottleneck_note(kpis: Mapping[str, Any]) -> str:
    """HTML: why a station that is busy nearly all the time can have a small bottleneck
    share (the active-period method ranks by the length of the uninterrupted active
    period, not by utilisation), with the figures of those stations and of the main
    bottleneck; empty if no station is busy and seldom the bottleneck."""
    b = kpis.get("bottleneck") or {}
    stations, util = b.get("stations") or {}, kpis.get("utilisation") or {}
    main = b.get("component")
    busy_lo, share_hi = BUSY_NOTE
    seldom = [c for c, v in stations.items() if c != main and c in util
              and util[c] >= busy_lo and v.get("total", 0.0) < share_hi]
    if not seldom:
        return ""

    def row(c: str) -> str:
        v = stations[c]
        mean = v.get("mean_active_period")
        return (f"<tr><td>{html.escape(c)}{' (main bottleneck)' if c == main else ''}</td>"
                f"<td>{_pct(util.get(c, float('nan')))}</td>"
                f"<td>{'–' if mean is None else f'{mean:,.0f} s'}</td>"
                f"<td>{_pct(v.get('total', 0.0))}</td></tr>")

    order = ([main] if main in stations else []) + sorted(seldom, key=lambda c: -util[c])
    return ("<p class='meta'>Busy is not the same as bottleneck. These stations are busy "
            f"at least {busy_lo:.0%} of the time after the warm-up and yet the bottleneck "
            f"less than {share_hi:.0%} of it: the method ranks the stations at each instant "
            "by the length of the uninterrupted active period each is in, so a station "
            "whose busy time is cut into shorter periods (starved or blocked between them) "
            "yields the instant to one whose period is longer; stations of parallel lines "
            "that are all nearly always busy share the time between them. The mean active "
            "period tells them apart.</p><table class='kpi'><tr><th>station</th>"
            "<th>utilisation</th><th>mean active period</th><th>bottleneck (sole + "
            "shifting)</th></tr>" + "".join(row(c) for c in order) + "</table>")


def page(name: str, description: str, meta_line: str, figures: Mapping[str, Any],
         anim: Mapping[str, Any] | None, panels: list[str], kpi_html: str,
         pngs: list[tuple[str, str]], start: float, plotly_js: str,
         explain: Mapping[str, str], notes: Mapping[str, str] | None = None) -> str:
    """The whole HTML page (``notes``: HTML below a section's charts, by section id)."""
    return "".join(page_parts(name, description, meta_line, figures, anim, panels, kpi_html,
                              pngs, start, plotly_js, explain, notes))


def page_parts(name: str, description: str, meta_line: str, figures: Mapping[str, Any],
               anim: Mapping[str, Any] | None, panels: list[str], kpi_html: str,
               pngs: list[tuple[str, str]], start: float, plotly_js: str,
               explain: Mapping[str, str], notes: Mapping[str, str] | None = None
               ) -> Iterator[str]:
    """:func:`page` in the order of the page, a part at a time (the page's file is written
    part by part: the page is some megabytes, plotly.js and the figures' data)."""
    notes = notes or {}

    def sec(sid: str, title: str, body: str) -> str:
        return (f'<section id="{sid}"><h2>{html.escape(title)}</h2>'
                f"<p class='meta'>{explain.get(sid, '')}</p>{body}{notes.get(sid, '')}"
                "</section>")

    def chart(cid: str) -> str:
        return f'<div class="chart" id="chart-{cid}"></div>'

    titles = {"plant": "Plant", "bottleneck": "Bottleneck", "utilisation": "States and "
              "utilisation", "throughput": "Throughput", "wip": "Work in process and buffer",
              "lead-time": "Lead time", "fates": "Panel fates", "gantt": "Gantt chart",
              "animation": "Animation", "kpis": "Key figures"}
    body = [sec("plant", titles["plant"], chart("plant")),
            sec("bottleneck", titles["bottleneck"], chart("bottleneck")
                + chart("bottleneck-timeline")),
            sec("utilisation", titles["utilisation"], chart("utilisation")),
            sec("throughput", titles["throughput"], chart("throughput")),
            sec("wip", titles["wip"], chart("wip")),
            sec("lead-time", titles["lead-time"], chart("lead-time")),
            sec("fates", titles["fates"], chart("fates")),
            sec("gantt", titles["gantt"], chart("gantt")),
            sec("animation", titles["animation"],
                '<div class="controls"><button id="anim-play" type="button">play</button> '
                'speed <select id="anim-speed"><option value="10">10×</option>'
                '<option value="60" selected>60×</option><option value="300">300×</option>'
                '<option value="1800">1800×</option></select> '
                '<input id="anim-time" type="range" min="0" step="1" value="0"> '
                '<span id="anim-label"></span></div>' + chart("animation")),
            sec("kpis", titles["kpis"], f'<div class="chart" id="chart-kpis">{kpi_html}</div>')]
    nav = " ".join(f'<a href="#{s}">{html.escape(titles[s])}</a>' for s in SECTIONS)
    imgs = "".join(f'<figure><img src="{html.escape(src)}" alt="{html.escape(t)}" '
                   f'loading="lazy"><figcaption>{html.escape(t)}</figcaption></figure>'
                   for t, src in pngs)
    yield f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>linesim report: {html.escape(name)}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{_CSS}</style>
<script>"""
    yield plotly_js
    yield f"""</script>
</head><body>
<h1>linesim report: {html.escape(name)}</h1>
<p class="meta">{html.escape(description)}<br>{meta_line}</p>
<nav>{nav}</nav>
{"".join(body)}
<section id="pngs"><h2>Figures for papers (PNG)</h2>{imgs}</section>
<script>const LINESIM = """
    yield to_js({"figures": figures, "animation": anim, "panels": panels, "start": start})
    yield f""";</script>
<script>{_script()}</script>
</body></html>
"""
