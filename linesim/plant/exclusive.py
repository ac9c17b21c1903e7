"""Equipment one panel or one table uses at a time (the patching tool, Conveyor 2's place): a
SimPy resource of one unit, taken and given back without an event where the event would
make no difference.

SimPy's :class:`~simpy.Resource` makes two events per use: the request, processed to resume
the process that waits for it, and the release, processed to hand the unit to the next
request waiting.  :class:`Exclusive` keeps that protocol (requests, their queue, the
release that hands the unit on) and drops the events that change nothing:

* :meth:`Exclusive.seize` takes a free unit nobody waits for at once.  A request would be
  granted as it is made, and its event, when processed, would do nothing but resume the
  process that yields it.  A process that does not wait for a granted request (Conveyor 2's
  move-out) loses nothing; one that would wait may go on at once instead where that event
  would be the very next one processed and resume it alone: nothing else is due at the
  current instant (:func:`nothing_else_now`) and the event that resumed the process now
  resumes no other (its own timeout, as the tool's caller has after a positioning action);
* :meth:`Exclusive.hand_back` frees the unit at once when no request waits: the release's
  event would find nobody to hand it to.  (A request made later is granted as it is made;
  one that queues behind it must wait for the next holder, who holds the unit for some time
  after taking it: the patching tool T_p > 0, Conveyor 2 the move-out, and one table only
  asks for Conveyor 2.)
"""

from __future__ import annotations

import simpy
from simpy.resources.resource import Request

__all__ = ["Exclusive", "nothing_else_now"]


def nothing_else_now(env: simpy.Environment) -> bool:
    """Whether no event is due at the current instant (the next one is later)."""
    return env.peek() > env.now


class _Seized:
    """Who holds a unit taken with :meth:`Exclusive.seize` (in place of its request)."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "<seized>"


_SEIZED = _Seized()


class Exclusive(simpy.Resource):
    """A resource of one unit with event-free taking and giving back (module docstring)."""

    def __init__(self, env: simpy.Environment) -> None:
        super().__init__(env, capacity=1)

    def seize(self) -> bool:
        """Take the unit now if it is free and no request waits for it (True); else nothing
        changes (False: request it)."""
        if self.users or self.queue:
            return False
        self.users.append(_SEIZED)
        return True

    def hand_back(self, holder: Request | None = None) -> None:
        """Give the unit back; ``holder`` is the request that got it (None: seized).  A
        request waiting gets it through SimPy's release (an event, as always)."""
        held = _SEIZED if holder is None else holder
        if self.queue:
            self.release(held)  # type: ignore[arg-type]
        else:
            self.users.remove(held)
