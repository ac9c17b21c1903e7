// The page script of the linesim report: draws the plotly figures of LINESIM.figures
// (typed arrays decoded, WebGL traces as SVG where the browser has no WebGL, panel ids
// for the Gantt hover) and runs the animation of the line.
(function () {
  "use strict";
  function dec(o) {
    if (!o || o.bdata === undefined) return o;
    const bin = atob(o.bdata), u8 = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    const T = {f8: Float64Array, f4: Float32Array, i4: Int32Array, i2: Int16Array,
               u2: Uint16Array, u1: Uint8Array}[o.dtype];
    return new T(u8.buffer);
  }
  const gl = (function () {
    try { const c = document.createElement("canvas");
          return !!(window.WebGLRenderingContext &&
                    (c.getContext("webgl") || c.getContext("experimental-webgl")));
    } catch (e) { return false; }
  })();
  const config = {responsive: true, displaylogo: false, scrollZoom: false};
  function prepare(fig) {
    for (const tr of fig.data) {
      if (!gl && tr.type === "scattergl") tr.type = "scatter";
      if (tr.intervals) {
        // a Gantt trace: segments start-end with a gap after each, the panel on hover
        const iv = tr.intervals, a = dec(iv.start), b = dec(iv.end), p = dec(iv.panel);
        const n = a.length, ids = LINESIM.panels;
        const x = new Float32Array(3 * n), y = new Int16Array(3 * n).fill(iv.row);
        const text = new Array(3 * n);
        for (let i = 0; i < n; i++) {
          x[3 * i] = a[i]; x[3 * i + 1] = b[i]; x[3 * i + 2] = NaN;
          const label = p[i] >= 0 ? "panel " + ids[p[i]] : "no panel";
          text[3 * i] = label; text[3 * i + 1] = label; text[3 * i + 2] = "";
        }
        tr.x = x; tr.y = y; tr.text = text; delete tr.intervals;
      }
    }
    return fig;
  }
  window.linesimDrawn = {};
  for (const [id, fig] of Object.entries(LINESIM.figures)) {
    const el = document.getElementById("chart-" + id);
    Plotly.newPlot(el, prepare(fig).data, fig.layout, config).then(function () {
      window.linesimDrawn[id] = true;
    });
  }
  // the animation: positions of the panels and colours of the stations at time t
  const A = LINESIM.animation;
  if (A) {
    const vp = dec(A.data.vp), vn = dec(A.data.vn), vi = dec(A.data.vi), vo = dec(A.data.vo);
    const sn = dec(A.data.sn), sc = dec(A.data.sc), ss = dec(A.data.ss), se = dec(A.data.se);
    const nodes = A.data.nodes, nNodes = nodes.length;
    // visits grouped by panel (they come sorted by panel, then time)
    const byNode = [];
    for (let k = 0; k < nNodes; k++) byNode.push([]);
    for (let i = 0; i < sn.length; i++) byNode[sn[i]].push(i);
    const order = Array.from(vi.keys()).sort(function (a, b) { return vi[a] - vi[b]; });
    const el = document.getElementById("chart-animation");
    const slider = document.getElementById("anim-time"), label = document.getElementById("anim-label");
    const speedSel = document.getElementById("anim-speed"), btn = document.getElementById("anim-play");
    const begin = A.data.begin || 0;  // a long run's animation draws a window of it
    slider.min = begin;
    slider.max = A.data.end;
    let t = begin, playing = false, last = null;
    function stateAt(k, time) {
      const list = byNode[k];
      let lo = 0, hi = list.length - 1, found = -1;
      while (lo <= hi) {
        const mid = (lo + hi) >> 1;
        if (ss[list[mid]] <= time) { found = mid; lo = mid + 1; } else hi = mid - 1;
      }
      if (found < 0) return -1;
      const i = list[found];
      return se[i] > time ? sc[i] : -1;
    }
    function frame(time) {
      const xs = [], ys = [], txt = [];
      const seen = new Map();
      for (let j = 0; j < order.length; j++) {
        const i = order[j];
        if (vi[i] > time) break;
        const p = vp[i];
        seen.set(p, i);
      }
      for (const [p, i] of seen) {
        let x, y;
        const n = vn[i];
        if (vo[i] >= time) { x = nodes[n][0]; y = nodes[n][1]; }
        else {
          // between this visit and the panel's next one: on the way (or gone)
          const nx = i + 1 < vp.length && vp[i + 1] === p ? i + 1 : -1;
          if (nx < 0) continue;
          const f = (time - vo[i]) / Math.max(vi[nx] - vo[i], 1e-9);
          x = nodes[n][0] + f * (nodes[vn[nx]][0] - nodes[n][0]);
          y = nodes[n][1] + f * (nodes[vn[nx]][1] - nodes[n][1]);
        }
        const jitter = ((p * 7919) % 13 - 6) * 0.018;
        xs.push(x + jitter); ys.push(y + jitter * 0.6); txt.push("panel " + A.data.panels[p]);
      }
      const colors = [];
      for (let k = 0; k < nNodes; k++) {
        const s = stateAt(k, time);
        colors.push(s >= 0 ? A.data.colors[s] : "#eeeeee");
      }
      Plotly.restyle(el, {"marker.color": [colors]}, [1]);
      Plotly.restyle(el, {x: [xs], y: [ys], text: [txt]}, [2]);
      label.textContent = (time / 3600).toFixed(3) + " h (" + Math.round(time) + " s), " + xs.length + " panels in the plant";
    }
    function tick(now) {
      if (!playing) return;
      if (last !== null) {
        t = Math.min(A.data.end, t + (now - last) / 1000 * parseFloat(speedSel.value));
        slider.value = t;
        frame(t);
        if (t >= A.data.end) { playing = false; btn.textContent = "play"; }
      }
      last = now;
      if (playing) requestAnimationFrame(tick);
    }
    btn.addEventListener("click", function () {
      playing = !playing; btn.textContent = playing ? "pause" : "play"; last = null;
      if (t >= A.data.end) t = begin;
      if (playing) requestAnimationFrame(tick);
    });
    slider.addEventListener("input", function () { t = parseFloat(slider.value); frame(t); });
    Plotly.newPlot(el, A.figure.data, A.figure.layout, config).then(function () {
      t = Math.max(begin, Math.min(A.data.end, LINESIM.start)); slider.value = t; frame(t);
      window.linesimDrawn["animation"] = true;
    });
  }
})();
