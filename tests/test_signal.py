"""Change notices between components: a waiter wakes when its condition can have changed; a
settled waiter only when it holds, and the history stays that of a waiter who checks at every
change."""

from __future__ import annotations

import math
import random

import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.plant.signal import Signal


def _history(seed: int, settled: bool) -> tuple[list[tuple], int]:
    """An owner steps a counter up at whole seconds (much happens at one instant), reporting
    each step as a settled change; a waiter waits for the counter to reach its targets, as
    a settled waiter or checking at every change.  Beside them, at the half seconds (never
    at an instant of the owner's reports, as a settled change asks), a second waiter that
    checks at every change and a process that fires plainly.  What everybody does, in
    order, and the events processed."""
    rng = random.Random(seed)
    env = simpy.Environment()
    sig = Signal(env)
    seen: list[tuple] = []
    state = {"count": 0}

    def owner():
        for _ in range(rng.randint(1, 30)):
            yield env.timeout(rng.choice([0, 1, 1, 2]))
            for _ in range(rng.choice([1, 1, 2])):  # one or two steps, each reported
                state["count"] += 1
                sig.fire(settled=True)
            seen.append((env.now, "owner", state["count"]))

    def other():
        yield env.timeout(0.5)
        for _ in range(rng.randint(0, 20)):
            yield env.timeout(rng.choice([0, 1, 3]))
            seen.append((env.now, "other"))
            sig.fire()

    def waiter(name: str, offset: float, settled_waiter: bool):
        for target in sorted(rng.sample(range(1, 40), rng.randint(1, 6))):
            # to the next whole (settled waiter) or half (checking waiter) second, or one on
            yield env.timeout(math.floor(env.now) + offset - env.now + rng.choice([0, 1]))
            yield from sig.until(lambda t=target: state["count"] >= t, settled=settled_waiter)
            seen.append((env.now, name, target, state["count"]))

    env.process(owner())
    env.process(other())
    env.process(waiter("settled", 0.0, settled))
    env.process(waiter("checking", 0.5, False))
    steps = 0
    while env.peek() < float("inf"):
        env.step()
        steps += 1
    return seen, steps


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_settled_waiter_sees_what_a_waiter_checking_every_change_sees(seed):
    settled, n_settled = _history(seed, True)
    checking, n_checking = _history(seed, False)
    assert settled == checking
    assert n_settled <= n_checking  # the same history with no more events


def test_a_settled_change_wakes_a_settled_waiter_only_when_its_condition_holds():
    env = simpy.Environment()
    sig = Signal(env)
    box = {"n": 0, "woken": 0}

    def waiter():
        yield from sig.until(lambda: box["n"] >= 2, settled=True)
        box["woken"] = env.now

    env.process(waiter())
    env.run()  # waiting
    box["n"] = 1
    sig.fire(settled=True)
    assert env.peek() == float("inf")  # no event: the condition does not hold
    sig.fire()  # a plain change wakes it; it finds n = 1 and waits again
    env.run()
    assert box["woken"] == 0
    box["n"] = 2
    sig.fire(settled=True)
    env.run()
    assert box["woken"] == env.now == 0
