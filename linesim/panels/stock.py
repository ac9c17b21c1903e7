"""The panel stock of a run: a summary of every panel, and each panel regenerable on its own.

A plant run needs little of a panel besides its programs: its dimensions and mass, how many
defects each side has and, for the results store, each defect's id, kind, area and vertex
count.  The geometry (the outline and the defect contours, 2.4) is needed only to compute a
side's program (3.1, 3.2).  A stock therefore hands out :class:`PanelSummary` records; the
full :class:`~linesim.panels.Panel` comes from :meth:`PanelStock.source`, only for the panels
whose programs must be computed.

A synthetic stream (:class:`GeneratedStock`) also keeps the state of the random generator
before each panel, so any panel is regenerated exactly, the same draws and the same
coordinates bit for bit, on its own: by the worker process that computes its programs, as a
:class:`PanelRecipe`.  Summaries, states and fingerprints are kept on disk in a stock index
(one ``.npz`` file per stream), keyed by the stream's seed state, the generator settings and
the generator's code, so that later runs over the same panels (every scenario and
replication of a study shares them) generate nothing: a shift's 2,352 panels cost 3.1 ms
each to generate and a few microseconds each to read back.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import shapely

from linesim.config.panels import PanelGeneratorConfig
from linesim.panels.generate import PanelGenerator
from linesim.panels.model import SIDES, DefectKind, Panel

__all__ = [
    "DefectSummary", "GeneratedStock", "ListStock", "PanelRecipe", "PanelStock",
    "PanelSummary", "panel_fingerprint", "summarize",
]

#: Version of the stock index format; a new one ignores older files.
INDEX_VERSION = 1

_KINDS = list(DefectKind)
_KIND_CODE = {k: i for i, k in enumerate(_KINDS)}
#: Generated panels whose geometry a stock keeps until someone asks for it (the program
#: provider asks right after generating, for those whose programs are not cached).
FRESH_PANELS = 256
#: The sources whose code decides what a stream generates (the key of its index).
_CODE = ("generate.py", "model.py", "stock.py", "../config/panels.py",
         "../config/placement.py")


@dataclass(frozen=True, slots=True)
class DefectSummary:
    """What the plant records of one defect: id, kind, area [m^2] and vertex count."""

    id: str
    kind: DefectKind
    area: float
    vertices: int


@dataclass(frozen=True, slots=True)
class PanelSummary:
    """A panel without its geometry: dimensions [m], mass [kg] and its defects' summaries.

    ``fingerprint`` is :func:`panel_fingerprint` of the full panel (the programs' cache key).
    """

    id: str
    length: float
    width: float
    thickness: float
    mass: float
    top: tuple[DefectSummary, ...]
    bottom: tuple[DefectSummary, ...]
    fingerprint: bytes

    def side(self, name: str) -> tuple[DefectSummary, ...]:
        """The defect summaries of side ``name`` (``"top"`` or ``"bottom"``)."""
        if name == "top":
            return self.top
        if name == "bottom":
            return self.bottom
        raise ValueError(f"panel {self.id}: side must be 'top' or 'bottom', got {name!r}")


def panel_fingerprint(panel: Panel) -> bytes:
    """A digest of everything about a panel that its programs depend on."""
    h = hashlib.sha256()
    h.update(repr((panel.id, panel.length, panel.width, panel.thickness, panel.mass)).encode())
    h.update(np.ascontiguousarray(shapely.get_coordinates(panel.outline), dtype="<f8").tobytes())
    for side in SIDES:
        h.update(side.encode())
        for d in panel.side(side):
            h.update(repr((d.id, d.kind.value)).encode())
            coords = shapely.get_coordinates(d.polygon.exterior)
            h.update(np.ascontiguousarray(coords, dtype="<f8").tobytes())
    return h.digest()


def summarize(panel: Panel, fingerprint: bytes | None = None) -> PanelSummary:
    """The summary of a full panel (its fingerprint computed unless given)."""
    sides = [tuple(DefectSummary(d.id, d.kind, float(d.polygon.area),
                                 len(d.polygon.exterior.coords) - 1)
                   for d in panel.side(s)) for s in SIDES]
    return PanelSummary(panel.id, panel.length, panel.width, panel.thickness, panel.mass,
                        sides[0], sides[1],
                        panel_fingerprint(panel) if fingerprint is None else fingerprint)


@dataclass(frozen=True)
class PanelRecipe:
    """How to regenerate one synthetic panel exactly: the generator settings, the state of
    the random generator before it and its id.  Small and picklable (worker processes get
    recipes, not geometry)."""

    params: PanelGeneratorConfig
    state: dict[str, Any]
    id: str

    def make(self) -> Panel:
        rng = np.random.Generator(getattr(np.random, self.state["bit_generator"])())
        rng.bit_generator.state = self.state
        return PanelGenerator(rng, self.params).panel(self.id)


def materialise(source: Panel | PanelRecipe) -> Panel:
    """The full panel of :meth:`PanelStock.source`'s answer."""
    return source.make() if isinstance(source, PanelRecipe) else source


class PanelStock(Protocol):
    """The panels of a run, in the order they come: summaries, and full panels on demand."""

    def __len__(self) -> int: ...

    def __getitem__(self, i: int) -> PanelSummary: ...

    def source(self, i: int) -> Panel | PanelRecipe:
        """What it takes to have panel ``i`` in full (:func:`materialise`)."""
        ...

    def close(self) -> None: ...


class ListStock(Sequence):
    """A stock of given full panels (read from a file): summaries made as they are asked for."""

    def __init__(self, panels: Sequence[Panel]) -> None:
        self._panels = list(panels)
        self._summaries: dict[int, PanelSummary] = {}

    def __len__(self) -> int:
        return len(self._panels)

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        if i < 0:
            i += len(self)
        s = self._summaries.get(i)
        if s is None:
            s = self._summaries[i] = summarize(self._panels[i])
        return s

    def source(self, i: int) -> Panel:
        return self._panels[i]

    def close(self) -> None:
        pass


@functools.cache
def _code_digest() -> str:
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for rel in _CODE:
        h.update(rel.encode())
        h.update((here / rel).resolve().read_bytes())
    h.update(f"numpy {np.__version__} shapely {shapely.__version__} "
             f"geos {shapely.geos_version_string}".encode())
    return h.hexdigest()


def _state_row(state: dict[str, Any]) -> list[int]:
    """A PCG64 state as six unsigned 64-bit words."""
    s, inc = state["state"]["state"], state["state"]["inc"]
    m = (1 << 64) - 1
    return [s >> 64, s & m, inc >> 64, inc & m, int(state["has_uint32"]),
            int(state["uinteger"])]


def _state_dict(row: np.ndarray, name: str) -> dict[str, Any]:
    w = [int(v) for v in row]
    return {"bit_generator": name, "state": {"state": (w[0] << 64) | w[1],
                                             "inc": (w[2] << 64) | w[3]},
            "has_uint32": w[4], "uinteger": w[5]}


class _Index:
    """The panels of a stock index as its arrays; a panel's summary is made when asked for
    (a week's index: 120,000 panels, some two million defects, would be some 140 MiB of
    summaries held at once, against a few MiB of arrays)."""

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        self.ids, self.dims, self.counts = arrays["panel_id"], arrays["dims"], arrays["counts"]
        self.fps = arrays["fingerprint"]
        self.d_ids, self.d_kind = arrays["defect_id"], arrays["defect_kind"]
        self.d_area, self.d_vert = arrays["defect_area"], arrays["defect_vertices"]
        # the first defect of each (panel, side), the defects stored panel by panel, top first
        self.first = np.concatenate([[0], np.cumsum(self.counts.ravel())]).astype(np.int64)

    def __len__(self) -> int:
        return len(self.ids)

    def summary(self, i: int) -> PanelSummary:
        sides = []
        for j in range(2):
            a, b = int(self.first[2 * i + j]), int(self.first[2 * i + j + 1])
            sides.append(tuple(DefectSummary(str(self.d_ids[q]), _KINDS[int(self.d_kind[q])],
                                             float(self.d_area[q]), int(self.d_vert[q]))
                               for q in range(a, b)))
        L, W, T, M = (float(v) for v in self.dims[i])
        return PanelSummary(str(self.ids[i]), L, W, T, M, sides[0], sides[1],
                            self.fps[i].tobytes())


#: Summaries of indexed panels a stock keeps once made (a run asks for a panel's summary a
#: few times in a row: the program provider, the source).
KEPT_SUMMARIES = 512


class GeneratedStock(Sequence):
    """``n`` synthetic panels of the seeded stream ``rng``: the same panels, in the same order,
    as ``generate_panels(n, rng, params)``, but kept as summaries.

    Panels are generated (and summarised) only as far as someone asks; with an ``index``
    folder the stream's summaries and generator states are read from, and extended into, its
    index file there, so that panels generated once are not generated again.  The indexed
    panels are kept as the index's arrays, their summaries made when asked for.
    """

    def __init__(self, n: int, rng: np.random.Generator,
                 params: PanelGeneratorConfig | None = None, *,
                 index: str | os.PathLike | None = None, start: int = 0) -> None:
        if n < 0:
            raise ValueError(f"number of panels n must be >= 0, got {n}")
        self._n = n
        self._start = start
        self.params = params or PanelGeneratorConfig()
        self._gen = PanelGenerator(rng, self.params)
        self._rng = rng
        self._bitgen = rng.bit_generator.state["bit_generator"]
        # the index keys the stream by its state before the first panel
        first = rng.bit_generator.state
        self._key = hashlib.sha256(json.dumps(
            {"version": INDEX_VERSION, "code": _code_digest(), "start": start,
             "params": self.params.model_dump(mode="json"), "state": first},
            sort_keys=True, default=str).encode()).hexdigest()[:32]
        self._path = None if index is None else Path(index) / f"stock-{self._key}.npz"
        self._pcg = self._bitgen == "PCG64"  # (regenerable one by one)
        #: the generator's state before each panel: the index's rows, then the new ones
        self._index_states = np.array([_state_row(first)] if self._pcg else [],
                                      dtype=np.uint64).reshape(-1, 6)
        self._states: list[list[int]] = []
        self._index: _Index | None = None
        self._built: dict[int, PanelSummary] = {}  # summaries of indexed panels, made
        self._summaries: list[PanelSummary] = []  # of the panels generated beyond the index
        self._fresh: dict[int, Panel] = {}  # generated here, not handed to anyone yet
        self._loaded = 0
        self.generated = 0  # panels generated by this stock (not read from the index)
        if self._path is not None and self._pcg:
            self._load()

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._n))]
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"panel index {i} out of range (0..{self._n - 1})")
        if i < self._loaded:
            s = self._built.get(i)
            if s is None:
                assert self._index is not None
                s = self._built[i] = self._index.summary(i)
                if len(self._built) > KEPT_SUMMARIES:
                    self._built.pop(next(iter(self._built)))
            return s
        while self._loaded + len(self._summaries) <= i:
            self._next()
        return self._summaries[i - self._loaded]

    def source(self, i: int) -> Panel | PanelRecipe:
        """Panel ``i`` in full if it was just generated here, else its recipe."""
        self[i]
        panel = self._fresh.pop(i, None)
        if panel is not None:
            return panel
        return self.recipe(i)

    def recipe(self, i: int) -> PanelRecipe:
        if not self._pcg:
            raise ValueError(f"panels of a {self._bitgen} stream cannot be regenerated one by "
                             "one (PCG64 only)")
        self[i]
        k = len(self._index_states)
        row = self._index_states[i] if i < k else np.asarray(self._states[i - k], np.uint64)
        return PanelRecipe(self.params, _state_dict(row, self._bitgen), self._panel_id(i))

    def _panel_id(self, i: int) -> str:
        return f"P{self._start + i:06d}"

    def _next(self) -> None:
        i = self._loaded + len(self._summaries)
        panel = self._gen.panel(self._panel_id(i))
        self.generated += 1
        self._summaries.append(summarize(panel))
        self._fresh[i] = panel
        if self._pcg:
            self._states.append(_state_row(self._rng.bit_generator.state))
        if len(self._fresh) > FRESH_PANELS:  # geometry nobody asked for: regenerable
            self._fresh.pop(next(iter(self._fresh)))

    # -- the index file -------------------------------------------------------------------
    def _load(self) -> None:
        assert self._path is not None
        try:
            with np.load(self._path, allow_pickle=False) as z:
                if str(z["key"]) != self._key:
                    return
                arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            return  # no index yet, or a damaged one: generate (and rewrite it at close)
        self._index = _Index(arrays)
        self._index_states = arrays["states"]
        self._loaded = m = len(self._index)
        # continue the stream after the last panel of the index
        self._rng.bit_generator.state = _state_dict(self._index_states[m], self._bitgen)

    def close(self) -> None:
        """Write the index if this stock generated panels beyond it."""
        self._fresh.clear()
        if self._path is None or not self._pcg or not self._summaries:
            return
        s = self._summaries
        defects = [d for p in s for side in (p.top, p.bottom) for d in side]
        new = {
            "panel_id": np.array([p.id for p in s]),
            "dims": np.array([(p.length, p.width, p.thickness, p.mass) for p in s],
                             dtype=np.float64).reshape(-1, 4),
            "counts": np.array([(len(p.top), len(p.bottom)) for p in s],
                               dtype=np.int64).reshape(-1, 2),
            "fingerprint": np.frombuffer(b"".join(p.fingerprint for p in s),
                                         dtype=np.uint8).reshape(-1, 32),
            "defect_id": np.array([d.id for d in defects], dtype=str),
            "defect_kind": np.array([_KIND_CODE[d.kind] for d in defects], dtype=np.uint8),
            "defect_area": np.array([d.area for d in defects], dtype=np.float64),
            "defect_vertices": np.array([d.vertices for d in defects], dtype=np.int64),
        }
        ix = self._index
        if ix is not None:  # the indexed panels first, as they are
            old = {"panel_id": ix.ids, "dims": ix.dims, "counts": ix.counts,
                   "fingerprint": ix.fps, "defect_id": ix.d_ids[:int(ix.first[-1])],
                   "defect_kind": ix.d_kind, "defect_area": ix.d_area,
                   "defect_vertices": ix.d_vert}
            new = {k: np.concatenate([old[k], v]) for k, v in new.items()}
        if not len(new["defect_id"]):
            new["defect_id"] = np.array([""])  # (np.savez keeps no empty text array's type)
        states = np.concatenate([self._index_states,
                                 np.array(self._states, dtype=np.uint64).reshape(-1, 6)])
        arrays = {"key": np.array(self._key), **new, "states": states}
        self._path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self._path.with_name(f"{self._path.name}.{os.getpid()}.tmp")
        try:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
            os.replace(tmp, self._path)  # atomic: a reader sees the old index or the new
        finally:
            if tmp.exists():
                tmp.unlink()
        # the index now holds every panel generated here
        self._index = _Index(arrays)
        self._index_states = states
        self._loaded += len(self._summaries)
        self._summaries, self._states, self._built = [], [], {}
