"""Equipment used by one at a time without the events that change nothing: the same history,
to the order of what happens at one instant, as SimPy's own resource gives."""

from __future__ import annotations

import random

import pytest
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from linesim.plant.exclusive import Exclusive, nothing_else_now


def _history(seed: int, users: int, uses: int, exclusive: bool) -> list[tuple]:
    """Processes that wait (whole seconds, so that many things happen at one instant), use
    the unit for a while (> 0) and give it back; what they see, in the order they see it."""
    env = simpy.Environment()
    unit = Exclusive(env) if exclusive else simpy.Resource(env, capacity=1)
    rng = random.Random(seed)
    plans = [[(rng.choice([0, 0, 1, 2]), rng.choice([0.5, 1, 2])) for _ in range(uses)]
             for _ in range(users)]
    seen: list[tuple] = []

    def user(k: int):
        for wait, hold in plans[k]:
            yield env.timeout(wait)  # (a process's own timeout resumes it alone)
            seen.append((env.now, k, "asks"))
            if exclusive:
                req = None
                if not (nothing_else_now(env) and unit.seize()):
                    req = unit.request()
                    yield req
            else:
                req = unit.request()
                yield req
            seen.append((env.now, k, "uses"))
            yield env.timeout(hold)
            seen.append((env.now, k, "done"))
            if exclusive:
                unit.hand_back(req)
            else:
                unit.release(req)

    for k in range(users):
        env.process(user(k))
    env.run()
    return seen


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), users=st.integers(1, 4), uses=st.integers(1, 12))
def test_the_history_is_simpys_resource_history(seed, users, uses):
    assert _history(seed, users, uses, True) == _history(seed, users, uses, False)


def test_a_free_unit_is_seized_and_handed_back_without_events():
    env = simpy.Environment()
    unit = Exclusive(env)
    assert unit.seize() and unit.count == 1
    assert not unit.seize()  # taken
    req = unit.request()  # waits behind the holder
    assert not req.triggered
    unit.hand_back()  # the waiting request gets it through SimPy's release
    env.run()
    assert req.processed and unit.users == [req]
    unit.hand_back(req)
    assert unit.count == 0 and not env._queue  # no one waited: no event
    with pytest.raises(ValueError):
        unit.hand_back(req)  # not held
