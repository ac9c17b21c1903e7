"""A change notice between components: a SimPy event per change, made only when awaited."""

from __future__ import annotations

from collections.abc import Callable, Generator

import simpy

__all__ = ["Signal"]


class Signal:
    """Something that changes (a table's state, the panels downstream of a table).

    :meth:`wait` gives the event of the next change; :meth:`fire` triggers it.  With nobody
    waiting, a change makes no event at all.  A process that waits for a condition on what
    the signal covers (:meth:`until`) thus wakes only when that can have changed, not at
    every change of the plant.

    A *settled* waiter (``until(condition, settled=True)``) wakes at a *settled* change
    (``fire(settled=True)``) only if its condition holds then: a settled change is one that
    the condition sees as it will be when the change's event would be processed (the state
    it reads does not change before that, but by changes reported by another settled change
    before any other event is scheduled, and nobody starts waiting in between).  Waking it
    anyway would only have it find its condition false and wait again; so a settled change
    that would wake nobody but settled waiters whose conditions do not hold makes no event.
    Any other change wakes every waiter, who checks its condition when it wakes.
    """

    __slots__ = ("_env", "_event", "_settled", "_unsettled")

    def __init__(self, env: simpy.Environment) -> None:
        self._env = env
        self._event: simpy.Event | None = None
        self._settled: list[Callable[[], bool]] = []  # the settled waiters' conditions
        self._unsettled = False  # someone waits for any change

    def wait(self) -> simpy.Event:
        """The event of the next change."""
        self._unsettled = True
        return self._next()

    def _next(self) -> simpy.Event:
        ev = self._event
        if ev is None:
            ev = self._event = self._env.event()
        return ev

    def fire(self, settled: bool = False) -> None:
        """A change: wake whoever waits for it (``settled``: see the class docstring)."""
        ev = self._event
        if ev is None:
            return
        if settled and not self._unsettled and not any(c() for c in self._settled):
            return  # nobody to wake: the settled waiters go on waiting for this event
        self._event = None
        self._settled = []
        self._unsettled = False
        ev.succeed()

    def until(self, condition: Callable[[], bool], settled: bool = False
              ) -> Generator[simpy.Event, None, None]:
        """Wait until ``condition()`` holds, checking it at each change (``settled``: at
        each settled change, only if it holds; see the class docstring)."""
        while not condition():
            if settled:
                self._settled.append(condition)
                yield self._next()
            else:
                yield self.wait()
