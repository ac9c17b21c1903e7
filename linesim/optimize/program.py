"""The per-side processing program: the moves the robot executes (thesis 5.1, 2.4, 3.2).

Interpretation of 5.1 (positions in robot coordinates, 2.4)
-----------------------------------------------------------
Every position of the program is a *table position* ``(x_r, y_r)``: ``x_r`` is the
longitudinal belt position, ``y_r`` the lateral position of the fixed belt's sidewall, both
relative to the drill centre (2.4).  By (2.4) a panel point ``(x, y)`` lies under the drill
when ``x_r = x`` and ``y_r = W - y``; so a patch at panel coordinates ``(x, y)`` has the
target ``(x, W - y)``.  The positions of 5.1 are read the same way:

* Feed-In ``x_fi = [0, y_cnv1]``: XY-Table 1 aligned with Conveyor 1 (``y_r = y_cnv1``);
  the longitudinal position is irrelevant (5.1) and taken as ``x_fi`` (default 0).
* Handover Position 1 ``[x_ho, y_{i-1}]``: ``x_r = x_ho``, i.e. the first ``x_ho`` metres
  of the panel have passed the drill and lie over XY-Table 2 ("sufficient overlap");
  ``y_r`` is copied from the previous entry, so reaching it is a pure x-move.
* Handover Position 2 ``[L - x_ho, y_{i-1}]``: the rear end is still ``x_ho`` before the
  drill, over XY-Table 1; again only x moves.
* Move-Out ``[L + x_lb21, y_cnv2]``: the rear end is ``x_lb21`` past the drill, so Light
  Barrier 21 is free and XY-Table 2 can be lowered; laterally aligned with Conveyor 2.

Zones: a patch at ``x_r < x_ho`` is processed by XY-Table 1 alone, one at
``x_ho <= x_r <= L - x_ho`` by both tables coupled, one at ``x_r > L - x_ho`` by XY-Table 2
alone (Figure 5.3: x_ho1 = 0.20, x_ho2 = 2.80 for the 3 m Panel 2).  A move is carried
out by the table(s) of the phase it belongs to: XY-Table 1 up to and including the move to
Handover Position 1, both tables up to Handover Position 2, XY-Table 2 from there to the
Move-Out Position.  Each zone is planned as its own path problem between its fixed end
nodes (feed-in, HO1, HO2, move-out; HO1 and HO2 are y-free ends), so the path respects
the zones.  The predicted duration of a move is (3.5) with the robot's axis limits (the
coupled tables use the same limits, master-slave 4.1).  Table 2's own move to Handover
Position 1 (Coupled Enter State) depends on where the previous panel left it and is the
plant's business, not part of this program.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import orjson
from numpy.typing import ArrayLike

from linesim.config import ProgramConfig
from linesim.config.control import PanelMode

__all__ = [
    "MoveKind",
    "Move",
    "Program",
    "Tables",
    "build_program",
    "panel_to_robot",
    "program_from_patches",
    "program_from_placements",
    "robot_to_panel",
    "warm_up",
    "zone_of",
]

MoveKind = Literal["feed_in", "patch", "handover1", "handover2", "move_out"]
Tables = PanelMode
_ZONES: tuple[Tables, ...] = ("table1", "coupled", "table2")
PROGRAM_FORMAT = 1


def panel_to_robot(xy: ArrayLike, width: float) -> np.ndarray:
    """Table position that puts panel point(s) ``xy`` [m] under the drill (2.4, (2.4)).

    From (2.4) with the point at the drill, ``0 = -x + x_r`` and ``0 = -(W - y) + y_r``.
    """
    a = np.asarray(xy, dtype=np.float64)
    return np.stack([a[..., 0], width - a[..., 1]], axis=-1)


def robot_to_panel(xy: ArrayLike, width: float) -> np.ndarray:
    """Inverse of :func:`panel_to_robot`: the panel point under the drill [m]."""
    a = np.asarray(xy, dtype=np.float64)
    return np.stack([a[..., 0], width - a[..., 1]], axis=-1)


def zone_of(x_r: float, length: float, x_ho: float) -> Tables:
    """Which table(s) process a patch at belt position ``x_r`` [m] (5.1)."""
    if x_r < x_ho:
        return "table1"
    if x_r <= length - x_ho:
        return "coupled"
    return "table2"


@dataclass(frozen=True)
class Move:
    """One move: go to ``target`` (robot coordinates [m]) with ``tables`` in ``duration`` [s].

    ``panel_xy`` is the panel point under the drill at the target (2.4).  ``defect_id`` and
    ``patch`` identify a patch move: the defect and the patch's index within it (or, for
    :func:`program_from_patches`, the index in the given list).
    """

    kind: MoveKind
    tables: Tables
    target: tuple[float, float]
    panel_xy: tuple[float, float]
    duration: float
    defect_id: str | None = None
    patch: int | None = None


@dataclass(frozen=True)
class Program:
    """The processing program of one panel side: a plain, JSON-serialisable structure.

    ``accepted`` is False for a panel that cannot be patched within the constraints; then
    ``reason`` says why and ``moves`` is empty.
    """

    panel_id: str
    side: str
    length: float
    width: float
    accepted: bool
    reason: str | None = None
    moves: tuple[Move, ...] = ()
    method: str | None = None
    planning_time: float = 0.0
    format: int = PROGRAM_FORMAT
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Predicted positioning time [s]: the sum of the move durations."""
        return float(sum(m.duration for m in self.moves))

    @property
    def n_patches(self) -> int:
        return sum(m.kind == "patch" for m in self.moves)

    def to_dict(self, *, copy_meta: bool = True) -> dict[str, Any]:
        """The fields as plain data, in field order (what ``dataclasses.asdict`` gives, with
        the moves as a list; built by hand, since ``asdict`` costs more than the JSON).
        ``copy_meta=False`` shares ``meta`` instead of a deep copy (for a caller that only
        reads the data)."""
        return {
            "panel_id": self.panel_id, "side": self.side, "length": self.length,
            "width": self.width, "accepted": self.accepted, "reason": self.reason,
            "moves": [
                {"kind": m.kind, "tables": m.tables, "target": tuple(m.target),
                 "panel_xy": tuple(m.panel_xy), "duration": m.duration,
                 "defect_id": m.defect_id, "patch": m.patch}
                for m in self.moves
            ],
            "method": self.method, "planning_time": self.planning_time, "format": self.format,
            "meta": copy.deepcopy(self.meta) if copy_meta else self.meta,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Program:
        d = dict(d)
        if d.get("format") != PROGRAM_FORMAT:
            raise ValueError(f"program format must be {PROGRAM_FORMAT}, got {d.get('format')!r}")
        moves = tuple(_move(m) for m in d.pop("moves"))
        return cls(**d, moves=moves)

    def to_json(self) -> str:
        """The program as JSON text (:meth:`to_dict`'s data; UTF-8, no spaces).  A program
        read back from it equals this one, every float the same (shortest round-trip
        decimal form).  Raises ``ValueError`` for a value JSON cannot hold (NaN, inf)."""
        self._check_finite()
        # (orjson: some 8 times faster than json.dumps here; every worker-computed program
        # is serialised once and parsed once per run that uses it)
        d = self.to_dict(copy_meta=False)
        try:
            return orjson.dumps(d, default=_plain_number).decode()
        except (orjson.JSONEncodeError, TypeError) as exc:
            raise ValueError(f"program of panel {self.panel_id} side {self.side}: {exc}") from None

    @classmethod
    def from_json(cls, s: str | bytes) -> Program:
        return cls.from_dict(orjson.loads(s))

    def _check_finite(self) -> None:
        values = [self.length, self.width, self.planning_time]
        for m in self.moves:
            values += (*m.target, *m.panel_xy, m.duration)
        if not all(map(math.isfinite, values)):
            raise ValueError(f"program of panel {self.panel_id} side {self.side}: out of range "
                             "float values (NaN or infinite) are not JSON compliant")
        _check_finite_data(self.meta, self)


_MOVE_FIELDS = ("kind", "tables", "target", "panel_xy", "duration", "defect_id", "patch")


def _move(m: dict[str, Any]) -> Move:
    """The :class:`Move` of one entry of :meth:`Program.to_dict`'s ``moves``."""
    if tuple(m) == _MOVE_FIELDS:
        # as to_dict writes it: the fields set directly (a frozen dataclass's __init__ sets
        # each through object.__setattr__, half the time of parsing a program); the same
        # object as Move(**m) with tuples
        move = object.__new__(Move)
        move.__dict__.update(m, target=tuple(m["target"]), panel_xy=tuple(m["panel_xy"]))
        return move
    return Move(**{**m, "target": tuple(m["target"]), "panel_xy": tuple(m["panel_xy"])})


def _plain_number(value: Any) -> Any:
    """orjson's fallback: a numpy scalar as the Python number it equals."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"type {type(value).__name__} is not JSON serializable")


def _check_finite_data(data: Any, program: Program) -> None:
    """No NaN or infinity in a program's ``meta`` (nested dicts and lists)."""
    if isinstance(data, float):
        if not math.isfinite(data):
            raise ValueError(f"program of panel {program.panel_id} side {program.side}: out of "
                             "range float values (NaN or infinite) are not JSON compliant")
    elif isinstance(data, dict):
        for v in data.values():
            _check_finite_data(v, program)
    elif isinstance(data, (list, tuple)):
        for v in data:
            _check_finite_data(v, program)


def _rejected(panel_id, side, length, width, reason, config) -> Program:
    return Program(
        panel_id, side, float(length), float(width), False, reason, method=config.path.method
    )


def _check_panel(length: float, width: float, config: ProgramConfig) -> str | None:
    if not (np.isfinite(length) and length > 0 and np.isfinite(width) and width > 0):
        return f"panel length and width must be positive, got L={length!r} m, W={width!r} m"
    if length < 2.0 * config.x_ho:
        return (
            f"panel length L={length:.3f} m is shorter than 2 x_ho={2 * config.x_ho:.3f} m, "
            "so Handover Position 2 would precede Handover Position 1 (5.1)"
        )
    return None


class _Assembler:
    """Collects the moves, then predicts their durations (3.5) in one vectorised call.

    The cost kernels are element-wise, so one ``pair_costs`` call over all consecutive pairs
    gives bit for bit the durations of one call per move.
    """

    def __init__(self, width: float, config: ProgramConfig):
        self.width, self.config = width, config
        self._rows: list[tuple] = []

    @property
    def last(self) -> tuple[float, float]:
        return self._rows[-1][2]

    def add(self, kind, tables, target, *, x_only=False, defect_id=None, patch=None):
        target = (float(target[0]), float(target[1]))
        self._rows.append((kind, tables, target, bool(x_only), defect_id, patch))

    def moves(self) -> list[Move]:
        rows = self._rows
        if not rows:
            return []
        targets = np.array([r[2] for r in rows], dtype=np.float64)
        dur = [0.0]  # the feed-in position is where the program starts
        if len(rows) > 1:
            from linesim.optimize.costs import pair_costs  # (numba: a program being built)

            free = [r[3] for r in rows[1:]]
            d = pair_costs(targets[:-1], targets[1:], "time", self.config.limits, y_free=free)
            dur += [float(x) for x in d]
        pxy = robot_to_panel(targets, self.width)
        return [
            Move(kind, tables, target, (float(p[0]), float(p[1])), t, did, patch)
            for (kind, tables, target, _, did, patch), p, t in zip(rows, pxy, dur, strict=True)
        ]


def _assemble(panel_id, side, length, width, zones, config, method, t0, meta) -> Program:
    """zones: three lists of (robot_xy, defect_id, patch) in processing order."""
    c = config
    asm = _Assembler(width, c)
    asm.add("feed_in", "table1", (c.x_fi, c.y_cnv1))
    for tables, patches in zip(_ZONES, zones, strict=True):
        for xy, did, k in patches:
            asm.add("patch", tables, xy, defect_id=did, patch=k)
        if tables == "table1":
            asm.add("handover1", "table1", (c.x_ho, asm.last[1]), x_only=True)
        elif tables == "coupled":
            asm.add("handover2", "coupled", (length - c.x_ho, asm.last[1]), x_only=True)
        else:
            asm.add("move_out", "table2", (length + c.x_lb21, c.y_cnv2))
    return Program(
        panel_id,
        side,
        float(length),
        float(width),
        True,
        None,
        tuple(asm.moves()),
        method,
        time.perf_counter() - t0,
        meta=meta,
    )


def program_from_patches(
    length: float,
    width: float,
    patches: Sequence[tuple[float, float]],
    config: ProgramConfig | None = None,
    *,
    panel_id: str = "",
    side: str = "top",
    defect_ids: Sequence[str | None] | None = None,
) -> Program:
    """A program for patches [m, panel coordinates] processed in the given order.

    Bypasses placement and planning (the Figure 5.3 scenario).  The order is kept, so it
    must visit the zones in sequence (table 1, coupled, table 2); otherwise ValueError.
    """
    t0 = time.perf_counter()
    config = ProgramConfig() if config is None else config
    reason = _check_panel(length, width, config)
    if reason is not None:
        raise ValueError(f"panel {panel_id!r}: {reason}")
    pts = np.asarray(patches, dtype=np.float64).reshape(-1, 2)
    ids = list(defect_ids) if defect_ids is not None else [None] * len(pts)
    if len(ids) != len(pts):
        raise ValueError(f"defect_ids must have one entry per patch ({len(pts)}), got {len(ids)}")
    outside = np.flatnonzero(
        (pts[:, 0] < 0) | (pts[:, 0] > length) | (pts[:, 1] < 0) | (pts[:, 1] > width)
    )
    if outside.size:
        i = int(outside[0])
        raise ValueError(
            f"panel {panel_id!r}: patch {i} at ({pts[i, 0]:.3f}, {pts[i, 1]:.3f}) m "
            f"lies outside the panel [0, {length}] x [0, {width}] m"
        )
    robot = panel_to_robot(pts, width)
    zones: list[list] = [[], [], []]
    last = 0
    for i, (xy, did) in enumerate(zip(robot, ids, strict=True)):
        z = _ZONES.index(zone_of(xy[0], length, config.x_ho))
        if z < last:
            raise ValueError(
                f"panel {panel_id!r}: patch {i} at x={pts[i, 0]:.3f} m belongs to zone "
                f"{_ZONES[z]!r}, after a patch of zone {_ZONES[last]!r}; the given order must "
                f"visit the zones table1 (x < {config.x_ho}), coupled, table2 "
                f"(x > {length - config.x_ho:.3f}) in sequence"
            )
        last = z
        zones[z].append((xy, did, i))
    return _assemble(panel_id, side, length, width, zones, config, "given", t0, {})


def _plan_zone(start_xy, end_xy, end_y_free, patches, clusters, config, rng, budget):
    """Order one zone's patches between its fixed end nodes (3.6 with fixed ends)."""
    if not patches:
        return []
    xy = np.vstack([start_xy, [p[0] for p in patches], end_xy])
    n = len(xy)
    labels = np.concatenate([[-1], clusters, [-2]])
    free = np.zeros(n, dtype=bool)
    free[-1] = end_y_free
    from linesim.optimize.paths import plan_path  # (numba: a program being built)

    res = plan_path(
        xy,
        config.path.method,
        config.path.cost,
        limits=config.limits,
        config=config.path,
        clusters=labels,
        start=0,
        end=n - 1,
        y_free=free,
        rng=rng,
        time_budget=budget,
        _cost=False,
    )
    return [patches[i - 1] for i in res.order[1:-1]]


def build_program(
    panel: Any,
    side: str,
    config: ProgramConfig | None = None,
    *,
    rng: np.random.Generator | None = None,
    placer: Callable[..., Any] | None = None,
    sanity: Callable[..., Any] | None = None,
) -> Program:
    """The processing program of one side of ``panel`` (a :class:`linesim.panels.Panel`).

    Steps: sanity check (3.1.4), patch placement per defect (3.1), clustering and path
    planning per zone (3.2), then the moves of 5.1.  ``placer`` and ``sanity`` default to
    :func:`linesim.optimize.place_patches` and :func:`linesim.optimize.sanity_check`
    (``placer(polygon, outline, config=config.placement)`` returns an object with
    ``centers`` ((k, 2) array [m]), ``feasible`` and ``reason``; tests inject doubles).
    A defect that cannot be patched rejects the side, with the defect and the placement's
    reason in ``Program.reason``.
    """
    t0 = time.perf_counter()
    config = ProgramConfig() if config is None else config
    rng = np.random.default_rng(config.path.seed) if rng is None else rng
    if placer is None or sanity is None:
        from linesim import optimize as _opt

        placer = _opt.place_patches if placer is None else placer
        sanity = _opt.sanity_check if sanity is None else sanity
    defects = panel.side(side)
    L, W = float(panel.length), float(panel.width)
    reason = _check_panel(L, W, config)
    if reason is not None:
        return _rejected(panel.id, side, L, W, reason, config)
    defects = list(sanity(list(defects)))
    groups = []
    for d in defects:
        pl = placer(d.polygon, panel.outline, config=config.placement)
        if not pl.feasible:
            why = pl.reason or "no feasible patch placement"
            return _rejected(panel.id, side, L, W, f"defect {d.id!r}: {why}", config)
        groups.append((d.id, pl.centers))
    return program_from_placements(
        L, W, groups, config, panel_id=panel.id, side=side, rng=rng, _t0=t0
    )


def program_from_placements(
    length: float,
    width: float,
    groups: Sequence[tuple[str, ArrayLike]],
    config: ProgramConfig | None = None,
    *,
    panel_id: str = "",
    side: str = "top",
    rng: np.random.Generator | None = None,
    _t0: float | None = None,
) -> Program:
    """Plan the program for the patches of each defect, ``groups = [(defect_id, centers)]``.

    ``centers`` are the defect's patch positions ((k, 2) [m], panel coordinates).  The
    patches of one defect form one cluster (3.2.2) within each zone; each zone is planned
    between its fixed end nodes (see the module docstring).  This is :func:`build_program`
    after the sanity check and placement.
    """
    t0 = time.perf_counter() if _t0 is None else _t0
    config = ProgramConfig() if config is None else config
    rng = np.random.default_rng(config.path.seed) if rng is None else rng
    L, W = float(length), float(width)
    reason = _check_panel(L, W, config)
    if reason is not None:
        return _rejected(panel_id, side, L, W, reason, config)
    zones: list[list] = [[], [], []]
    zone_labels: list[list[int]] = [[], [], []]
    n_patches = 0
    for di, (did, centers) in enumerate(groups):
        centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
        for k, xy in enumerate(panel_to_robot(centers, W)):
            z = _ZONES.index(zone_of(xy[0], L, config.x_ho))
            zones[z].append((xy, did, k))
            zone_labels[z].append(di)  # 3.2.2: one cluster per defect (within a zone)
            n_patches += 1

    budget = config.path.time_budget
    deadline = None if budget is None else t0 + budget
    c = config
    ordered: list[list] = []
    start = np.array([c.x_fi, c.y_cnv1])
    ends = [
        (np.array([c.x_ho, 0.0]), True),
        (np.array([L - c.x_ho, 0.0]), True),
        (np.array([L + c.x_lb21, c.y_cnv2]), False),
    ]
    for z in range(3):
        left = None
        if deadline is not None:
            left = max(deadline - time.perf_counter(), 1e-6) / (3 - z)
        seq = _plan_zone(
            start, ends[z][0], ends[z][1], zones[z], np.array(zone_labels[z]), c, rng, left
        )
        ordered.append(seq)
        prev_y = seq[-1][0][1] if seq else start[1]
        start = np.array([ends[z][0][0], prev_y if ends[z][1] else ends[z][0][1]])
    meta = {"defects": len(groups), "patches": n_patches, "cost": c.path.cost}
    return _assemble(panel_id, side, L, W, ordered, c, c.path.method, t0, meta)


def warm_up(config: ProgramConfig | None = None) -> None:
    """Compile (or load from numba's cache) every kernel the stack runs under ``config``.

    A fixed panel of both defect classes (one-circle defects along the panel, so that the
    zones' path problems are large enough for the path method's kernels, and an elongated
    defect that needs the lattice search, the redundancy drop and the refinement) through
    :func:`build_program`.  The plant calls it before it forks its worker processes, which
    then inherit the compiled code instead of each compiling or loading it again.
    """
    from shapely.geometry import Polygon

    from linesim.panels.model import Defect, Panel, rectangle_outline

    a = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    ring = np.c_[np.cos(a), np.sin(a)]
    defects = [Defect(f"warm-{i}", Polygon(ring * 0.008 + [0.1 + 0.15 * i, 0.1 + 0.03 * (i % 9)]))
               for i in range(13)]
    big = ring * [0.03, 0.016] @ np.array([[0.96, 0.28], [-0.28, 0.96]]) + [1.0, 0.35]
    defects.append(Defect("warm-big", Polygon(big)))
    panel = Panel("warm-up", 2.015, 0.515, 0.021, 10.0, rectangle_outline(2.015, 0.515),
                  tuple(defects), ())
    build_program(panel, "top", config)  # (under strict constraints it may be rejected
    # early; then the kernels it did not reach compile on their first use, as without it)
    # the rescue before reject (a defect the lattice cannot patch) runs the exact method's
    # candidate reduction, which the warm-up panel, patched by the lattice, does not reach
    from linesim.optimize.exact import maximal_candidates

    maximal_candidates(np.array([[0.0, 0.0], [0.01, 0.0]]), np.zeros((3, 2)), 0.015)
