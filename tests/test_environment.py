"""The simulation clock: events counted as SimPy processes them; the collector kept quiet."""

from __future__ import annotations

import gc

import pytest
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.plant.environment import GC_THRESHOLDS, Environment, quiet_gc


def test_processed_events_are_counted():
    env = Environment()

    def proc():
        yield env.timeout(1.0)
        yield env.timeout(2.0)

    env.process(proc())
    env.run()
    # the process's start, its two timeouts and its end: four events, each processed once
    assert env.processed == 4 and env.now == 3.0
    env.process(proc())
    env.run(until=4.5)  # the start and the first timeout; the stop itself is not counted
    assert env.processed == 6


def test_quiet_gc_freezes_and_restores():
    before = gc.get_threshold()
    with quiet_gc():
        assert gc.get_threshold() == GC_THRESHOLDS
        assert gc.get_freeze_count() > 0
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0


# -- the inlined event loop and timeout against SimPy's own ------------------------------

def _network(env, plan, history):
    """Processes of ``plan`` (per process: a list of (op, arg)) on ``env``: timeouts on a
    coarse grid (many same-instant ties), waits for shared events that others trigger or
    fail, a process that fails its own event and one whose generator raises. Every step
    goes into ``history`` as (time, process, what)."""
    shared = [env.event() for _ in range(3)]

    def proc(k, ops):
        for op, arg in ops:
            if op == "timeout":
                v = yield env.timeout(arg * 0.25, value=(k, arg))
                history.append((env.now, k, "timeout", v))
            elif op == "wait":
                ev = shared[arg]
                try:
                    v = yield ev
                    history.append((env.now, k, "got", v))
                except ValueError as exc:
                    history.append((env.now, k, "caught", str(exc)))
            elif op == "fire":
                ev = shared[arg]
                if not ev.triggered:
                    ev.succeed((k, arg))
                    history.append((env.now, k, "fired", arg))
                shared[arg] = env.event()
            elif op == "fail":
                ev = shared[arg]
                if not ev.triggered:
                    ev.fail(ValueError(f"failed by {k}"))
                    history.append((env.now, k, "failed", arg))
                shared[arg] = env.event()
            elif op == "child":
                v = yield env.process(child(k, arg))
                history.append((env.now, k, "joined", v))
        return k

    def child(k, arg):
        yield env.timeout(arg * 0.5)
        return (k, "child", env.now)

    procs = [env.process(proc(k, ops)) for k, ops in enumerate(plan)]
    return procs, shared


_OPS = st.one_of(st.tuples(st.just("timeout"), st.integers(0, 6)),
                 st.tuples(st.sampled_from(["wait", "fire", "fail"]), st.integers(0, 2)),
                 st.tuples(st.just("child"), st.integers(0, 3)))


class _CountingSimPy(simpy.Environment):
    """SimPy's environment and loop, counting the steps it completes (the reference)."""

    def __init__(self) -> None:
        super().__init__()
        self.processed = 0

    def step(self) -> None:
        super().step()
        self.processed += 1


def _histories(plan, stops):
    """The history of ``plan`` run in chunks up to each time of ``stops`` and then to the
    end, on SimPy's environment and on linesim's; with the event counts of linesim's."""
    out = []
    for make in (_CountingSimPy, Environment):
        env = make()
        history: list = []
        procs, _ = _network(env, plan, history)
        try:
            for t in sorted(set(stops)):
                if t > env.now:
                    env.run(until=t)
                    history.append(("stopped", env.now, len(env._queue)))
            end = env.all_of(procs)
            env.run(until=end)
            history.append(("end", env.now, sorted(end.value.values())))
        except ValueError as exc:  # a failure nobody waited for crashes both alike
            history.append(("crashed", env.now, type(exc).__name__, str(exc)))
        except RuntimeError:  # a process waits for an event nobody triggers
            history.append(("stuck", env.now, len(env._queue)))
        history.append(("events", env.processed))
        out.append(history)
    return out


@settings(max_examples=100, deadline=None)
@given(plan=st.lists(st.lists(_OPS, max_size=8), min_size=1, max_size=6),
       stops=st.lists(st.integers(1, 12).map(lambda k: k * 0.25), max_size=3))
def test_the_event_loop_and_timeouts_give_simpys_history(plan, stops):
    plain, ours = _histories(plan, stops)
    assert ours == plain


def _stop_scenario(make):
    env = make()
    log: list = []
    stop = env.event()

    def waiter(name, at):
        yield env.timeout(at)
        v = yield stop
        log.append((name, v, env.now))

    def trigger():
        yield env.timeout(2.0)
        stop.succeed("s")
        yield env.timeout(0.0)
        log.append(("trigger after", env.now))

    env.process(trigger())
    env.process(waiter("before", 1.0))
    env.run(until=1.5)
    env.process(waiter("during", 0.3))  # waits from 1.8, after the stop's callback
    env.run(until=stop)
    log.append(("stopped", env.now, env.processed))
    env.run()
    log.append(("end", env.now, env.processed))
    return log


def test_a_stop_event_with_waiters_after_it_resumes_them_as_simpy_does():
    # a process that waits for the stop event after the run began is resumed by the next
    # run (SimPy hands the callbacks after the stop's back to the event, rescheduled urgent)
    ours = _stop_scenario(Environment)
    assert ours == _stop_scenario(_CountingSimPy)
    assert ("during", "s", 2.0) in ours


def test_timeouts_are_simpys_timeouts():
    env = Environment()
    t = env.timeout(1.5, value="v")
    assert isinstance(t, simpy.Timeout) and env.peek() == 1.5
    with pytest.raises(ValueError, match="Negative delay"):
        env.timeout(-1.0)
    env.run()
    assert t.value == "v" and env.now == 1.5
