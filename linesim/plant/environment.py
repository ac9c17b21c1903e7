"""The simulation clock of a plant run: SimPy's environment, with the run's statistics.

:class:`Environment` is :class:`simpy.Environment` counting the events it processes (the
``events`` of a run's KPIs, beside its wall time), with SimPy's event loop and timeout
without a Python call of their own per event (some 2 x 10^5 events a shift).
:func:`quiet_gc` keeps Python's cyclic garbage collector out of the event loop: the plant,
its components and the record built so far are frozen (never scanned again), and
collections of the young objects are rare.  A run allocates some ten objects per event and
almost none of them in cycles (an event's callbacks are dropped when it is processed), so
the young collections still free what few cycles there are while the old heap, which only
grows, is not traversed again and again.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from heapq import heappop, heappush
from typing import Any

import simpy
from simpy.core import BoundClass, EmptySchedule, StopSimulation
from simpy.events import NORMAL, URGENT, Timeout

__all__ = ["Environment", "GC_THRESHOLDS", "quiet_gc"]

#: Collector thresholds during a run (generation 0 allocations, then collections of the
#: younger generation before an older one is collected); Python's defaults are (700, 10, 10).
GC_THRESHOLDS = (100_000, 50, 1_000)


class _Timeout(Timeout):
    """SimPy's :class:`~simpy.events.Timeout` with its scheduling inlined (the same heap
    entry: due ``now + delay``, normal priority, the next event id)."""

    def __init__(self, env: Environment, delay: float, value: Any = None) -> None:
        if delay < 0:
            raise ValueError(f"Negative delay {delay}")
        self.env = env
        self.callbacks = []
        self._value = value
        self._delay = delay
        self._ok = True
        heappush(env._queue, (env._now + delay, NORMAL, next(env._eid), self))


class Environment(simpy.Environment):
    """A SimPy environment that counts the events it has processed (:attr:`processed`).

    :meth:`run` is SimPy's, its loop counting the steps it completes: the step that stops
    the run (its ``until``) is not counted.  The loop does SimPy's step in place (no call
    per event) and :meth:`timeout` schedules in place; both make the same heap entries in
    the same order as SimPy's, so a run's events and their order are SimPy's (a test runs
    random process networks on both and compares their histories)."""

    # (bound to the instance when it is made, as SimPy's)
    timeout = BoundClass(_Timeout)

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
        # SimPy's step (simpy.core.Environment.step), inlined: the same heap, the same
        # callbacks in the same order, the same handling of a failed event and of the
        # callback that stops the run
        queue = self._queue
        n = 0
        try:
            while True:
                try:
                    self._now, _, _, event = heappop(queue)
                except IndexError:
                    raise EmptySchedule from None
                callbacks, event.callbacks = event.callbacks, None
                try:
                    for callback in callbacks:
                        callback(event)
                except StopSimulation:
                    event.callbacks = callbacks[callbacks.index(callback) + 1:]
                    self.schedule(event, URGENT - 1)
                    raise
                if not event._ok and not hasattr(event, "_defused"):
                    exc = type(event._value)(*event._value.args)
                    exc.__cause__ = event._value
                    raise exc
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
