"""The simulation clock of a plant run: SimPy's environment, with the run's statistics.

:class:`Environment` is :class:`simpy.Environment` counting the events it processes (the
``events`` of a run's KPIs, beside its wall time).  :func:`quiet_gc` keeps Python's cyclic
garbage collector out of the event loop: the plant, its components and the record built so
far are frozen (never scanned again), and collections of the young objects are rare.  A
run allocates some ten objects per event and almost none of them in cycles (an event's
callbacks are dropped when it is processed), so the young collections still free what few
cycles there are while the old heap, which only grows, is not traversed again and again.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import simpy
from simpy.core import EmptySchedule, StopSimulation
from simpy.events import URGENT

__all__ = ["Environment", "GC_THRESHOLDS", "quiet_gc"]

#: Collector thresholds during a run (generation 0 allocations, then collections of the
#: younger generation before an older one is collected); Python's defaults are (700, 10, 10).
GC_THRESHOLDS = (100_000, 50, 1_000)


class Environment(simpy.Environment):
    """A SimPy environment that counts the events it has processed (:attr:`processed`).

    :meth:`run` is SimPy's, its loop counting the steps it completes: the step that stops
    the run (its ``until``) is not counted, and no step pays for a method of its own."""

    def __init__(self, initial_time: float = 0) -> None:
        super().__init__(initial_time)
        self.processed = 0

    def run(self, until: float | simpy.Event | None = None) -> Any:
        if until is not None:
            if not isinstance(until, simpy.Event):
                # a time: an event just before the timeouts due then (as SimPy does)
                at = until if isinstance(until, int) else float(until)
                if at <= self.now:
                    raise ValueError(f"until ({at}) must be greater than the current "
                                     "simulation time")
                until = simpy.Event(self)
                until._ok = True
                until._value = None
                self.schedule(until, URGENT, at - self.now)
            elif until.callbacks is None:  # processed already
                return until.value
            until.callbacks.append(StopSimulation.callback)
        step = self.step
        n = 0
        try:
            while True:
                step()
                n += 1
        except StopSimulation as exc:
            return exc.args[0]  # the value of ``until``
        except EmptySchedule:
            if until is not None:
                assert not until.triggered
                raise RuntimeError(f'No scheduled events left but "until" event was not '
                                   f"triggered: {until}") from None
        finally:
            self.processed += n
        return None


@contextmanager
def quiet_gc() -> Iterator[None]:
    """Collect once, freeze what exists and raise the thresholds; restore them after."""
    thresholds = gc.get_threshold()
    gc.collect()
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)
    try:
        yield
    finally:
        gc.set_threshold(*thresholds)
        gc.unfreeze()
