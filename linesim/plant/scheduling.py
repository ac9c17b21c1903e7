"""Buffer storage and its scheduling of panels to lines (thesis 2.3).

2.3: "the buffer storage provides the possibility for panel scheduling to maximize capacity
utilization of the robots".  A policy decides which waiting panel a line gets; it is a small
class registered by name (``fifo``, ``spt``, ``least_loaded``, ``balance``), so that a new
policy is one class and one line in YAML.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import simpy


@dataclass(eq=False)
class BufferedPanel:
    """A panel waiting in the buffer with its predicted processing time [s]."""

    panel: Any
    predicted: float
    arrived: float
    line: str | None = None  # pre-assignment (least_loaded)


class Policy(Protocol):
    """Chooses panels for lines; ``loads`` are the lines' predicted outstanding work [s]."""

    def assign(self, item: BufferedPanel, loads: dict[str, float]) -> str | None: ...

    def choose(self, line: str, items: Sequence[BufferedPanel],
               loads: dict[str, float]) -> BufferedPanel | None: ...


class Fifo:
    """First in, first out."""

    def assign(self, item, loads):
        return None

    def choose(self, line, items, loads):
        return items[0] if items else None


class ShortestPredictedFirst:
    """Shortest predicted processing time first (ties: oldest)."""

    def assign(self, item, loads):
        return None

    def choose(self, line, items, loads):
        return min(items, key=lambda b: (b.predicted, b.arrived)) if items else None


class LeastLoaded:
    """Each arriving panel is assigned to the line with the least predicted outstanding
    work (its buffered and in-process panels); a line takes its own panels in order."""

    def assign(self, item, loads):
        return min(loads, key=lambda k: (loads[k], k))

    def choose(self, line, items, loads):
        mine = [b for b in items if b.line == line]
        return mine[0] if mine else None


class Balance:
    """Balance predicted work: a line whose predicted load is at or below the mean takes
    the longest waiting panel, one above the mean the shortest (LPT/SPT by load)."""

    def assign(self, item, loads):
        return None

    def choose(self, line, items, loads):
        if not items:
            return None
        mean = sum(loads.values()) / len(loads)
        if loads[line] <= mean:
            return max(items, key=lambda b: (b.predicted, -b.arrived))
        return min(items, key=lambda b: (b.predicted, b.arrived))


POLICIES: dict[str, Callable[[], Policy]] = {
    "fifo": Fifo,
    "spt": ShortestPredictedFirst,
    "least_loaded": LeastLoaded,
    "balance": Balance,
}


def register_policy(name: str, factory: Callable[[], Policy]) -> None:
    """Make a scheduling policy available under ``name`` (e.g. in YAML)."""
    POLICIES[name] = factory


@dataclass
class _Request:
    line: str
    event: simpy.Event
    ready: Callable[[], bool] | None = None  # False: the requester may not take a panel now


@dataclass(eq=False)
class Buffer:
    """Buffer storage with a capacity; panels in transit to it count against it."""

    env: simpy.Environment
    capacity: int
    policy: Policy
    lines: Sequence[str]
    on_level: Callable[[float, int], None] | None = None
    items: list[BufferedPanel] = field(default_factory=list)
    reserved: int = 0
    handed: int = 0  # given to a line, not yet taken over by it (same instant)
    loads: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._requests: list[_Request] = []
        self._space = self.env.event()
        self.loads = {ln: 0.0 for ln in self.lines}

    @property
    def level(self) -> int:
        return len(self.items)

    def has_space(self) -> bool:
        return len(self.items) + self.reserved < self.capacity

    def reserve(self) -> Generator:
        """Wait for a free place and reserve it (the panel is on its way)."""
        while not self.has_space():
            yield self._space
        self.reserved += 1

    def add(self, panel: Any, predicted: float) -> None:
        """The reserved panel arrives in the buffer."""
        self.reserved -= 1
        item = BufferedPanel(panel, predicted, self.env.now)
        item.line = self.policy.assign(item, self.loads)
        if item.line is not None:
            self.loads[item.line] += predicted
        self.items.append(item)
        self._level()
        self._serve()

    def get(self, line: str, ready: Callable[[], bool] | None = None) -> simpy.Event:
        """An event whose value is the :class:`BufferedPanel` the policy gives ``line``.

        While ``ready()`` is False (the requesting station has stopped) the request is not
        served, also when a panel arrives at the very instant the station stops.
        """
        ev = self.env.event()
        self._requests.append(_Request(line, ev, ready))
        self._serve()
        return ev

    def cancel(self, ev: simpy.Event) -> None:
        """Withdraw the pending request ``ev`` of :meth:`get` (nothing if it was served)."""
        self._requests = [r for r in self._requests if r.event is not ev]

    def taken(self) -> None:
        """The line took over the panel it was given."""
        self.handed -= 1

    def done(self, line: str, predicted: float) -> None:
        """A panel of ``line`` left the line: its predicted work is no longer outstanding."""
        self.loads[line] = max(0.0, self.loads[line] - predicted)

    def _serve(self) -> None:
        served = True
        while served and self._requests and self.items:
            served = False
            for req in list(self._requests):
                if req.ready is not None and not req.ready():
                    continue
                item = self.policy.choose(req.line, self.items, self.loads)
                if item is None:
                    continue
                self.items.remove(item)
                if item.line is None:
                    item.line = req.line
                    self.loads[req.line] += item.predicted
                self._requests.remove(req)
                self.handed += 1
                req.event.succeed(item)
                served = True
                self._level()
                ev, self._space = self._space, self.env.event()
                ev.succeed()
                break

    def _level(self) -> None:
        if self.on_level is not None:
            self.on_level(self.env.now, len(self.items))
