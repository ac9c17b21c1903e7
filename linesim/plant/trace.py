"""Continuous signals reconstructed from a run's event log (for figures and checks).

The DES records each panel motion as a segment with its profile; this module samples the
panel positions from those segments and derives what sensors saw: the light barriers of
both tables and the position-tracking cameras' intervals (5.2.2).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from linesim.config import RobotConfig, RobotLimits
from linesim.config.control import CameraParams
from linesim.plant.kinematics import conveyor_position

#: A panel edge within this distance [m] of a barrier or a field-of-view edge counts as
#: reaching it (rounding of the recorded end positions; far below the 0.1 mm resolution
#: of the interferometer, Symbols chapter).
SENSOR_TOLERANCE = 1e-6


def _p2p_distance(t: NDArray, d: float, v: float, a: float, j: float) -> NDArray:
    """Distance covered at ``t`` by the rest-to-rest move over ``d`` (3.36 - 3.38)."""
    if d == 0.0:
        return np.zeros_like(t)
    from linesim.motion import p2p_trajectory  # (compiled code: imported when first used)

    return p2p_trajectory(0.0, d, v, a, j).sample(t)[0]


def panel_positions(motion: pd.DataFrame, panel: str, t: NDArray, *,
                    cfg: RobotConfig | None = None,
                    limits: RobotLimits | None = None, station: str | None = None) -> NDArray:
    """Front-end x [m] of ``panel`` at the times ``t`` in the coordinates of ``station``
    (every station's rows if None); NaN before it arrives."""
    cfg = cfg or RobotConfig()
    limits = limits or RobotLimits()
    t = np.asarray(t, dtype=float)
    sel = motion["panel"] == panel
    if station is not None:
        sel &= motion["station"] == station
    segs = motion[sel].sort_values("start", kind="stable")
    x = np.full_like(t, np.nan)
    for row in segs.itertuples(index=False):
        d = row.x1 - row.x0
        after = t >= row.start
        tau = t[after] - row.start
        if row.profile == "conveyor":
            s = conveyor_position(tau, d, cfg.conveyor_velocity, cfg.conveyor_rise_time)
        elif row.profile == "p2p":
            s = _p2p_distance(tau, d, *limits.x.as_tuple())
        else:
            s = np.full_like(tau, d)
        x[after] = row.x0 + s
    return x


def sensor_signals(frames: dict[str, pd.DataFrame], *, cfg: RobotConfig | None = None,
                   limits: RobotLimits | None = None,
                   camera: CameraParams | None = None, dt: float = 1e-3,
                   robot: str = "robot") -> dict[str, pd.DataFrame]:
    """Light barriers and camera tracking, derived from the motion record at step ``dt``.

    Returns ``{"light_barriers": time, barrier, value}`` as step signals (value 1 while a
    panel interrupts the barrier) and ``{"cameras": camera, panel, start, end}``, where a
    camera tracks a panel while the panel is partly in its field of view (5.2.2).
    """
    cfg = cfg or RobotConfig()
    camera = camera or CameraParams()
    motion = frames["motion"]
    motion = motion[motion["station"] == robot]
    if motion.empty:
        empty_lb = pd.DataFrame(columns=["time", "barrier", "value"])
        return {"light_barriers": empty_lb,
                "cameras": pd.DataFrame(columns=["camera", "panel", "start", "end"])}
    t_end = float(motion["end"].max())
    t = np.arange(0.0, t_end + dt, dt)
    lengths = _panel_lengths(frames, robot)
    fronts = {p: panel_positions(motion, p, t, cfg=cfg, limits=limits) for p in lengths}
    barriers = {"lb11": cfg.x_lb11, "lb12": cfg.x_lb12, "lb13": cfg.x_lb13,
                "lb21": cfg.x_lb21, "lb22": cfg.x_lb22, "lb23": cfg.x_lb23}
    rows = []
    for name, xb in barriers.items():
        on = np.zeros_like(t, dtype=bool)
        for p, x in fronts.items():
            on |= (x >= xb - SENSOR_TOLERANCE) & (x - lengths[p] <= xb + SENSOR_TOLERANCE)
        rows.extend(_edges(t, on, f"{robot}.{name}"))
    lb = pd.DataFrame(rows, columns=["time", "barrier", "value"])
    cams = []
    for cam, (lo, hi) in (("camera1", camera.view_1), ("camera2", camera.view_2)):
        for p, x in fronts.items():
            seen = (x >= lo - SENSOR_TOLERANCE) & (x - lengths[p] <= hi + SENSOR_TOLERANCE)
            for start, end in _intervals(t, seen):
                cams.append((cam, p, start, end))
    return {"light_barriers": lb,
            "cameras": pd.DataFrame(cams, columns=["camera", "panel", "start", "end"])}


def _panel_lengths(frames: dict[str, pd.DataFrame], robot: str) -> dict[str, float]:
    panels = frames.get("sides")
    if panels is None or panels.empty:
        raise KeyError("sensor_signals needs a 'sides' table with the panel lengths")
    panels = panels[panels["station"] == robot]
    return dict(zip(panels["panel"], panels["length"], strict=True))


def _edges(t: NDArray, on: NDArray, name: str) -> list[tuple[float, str, float]]:
    rows = [(float(t[0]), name, float(on[0]))]
    change = np.flatnonzero(np.diff(on.astype(np.int8))) + 1
    rows.extend((float(t[i]), name, float(on[i])) for i in change)
    return rows


def _intervals(t: NDArray, on: NDArray) -> list[tuple[float, float]]:
    padded = np.concatenate([[False], on, [False]]).astype(np.int8)
    d = np.diff(padded)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return [(float(t[s]), float(t[e])) for s, e in zip(starts, ends, strict=True)]
