"""Typed records of what the model's probes report (the ``detail`` of the events table, the
``reason`` of the panels table), declared beside the store schema (:data:`SCHEMA`).

The model hands the event log one of these records with the numbers of what happened; it
formats no text.  The record becomes the column's text only when the tables are made
(:meth:`linesim.record.EventLog.frames`, the chunks streamed to the results store), with
``str(record)``.  A record is small (slots, no dict) and frozen, so that a run holds its
events as cheaply as the strings it used to hold.

:data:`EVENTS` names the record of each event kind the model writes (the events table's
``event`` column); events not listed carry no detail.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "BREAK_OVER", "CORRUPT_SCAN", "EVENTS", "FINGERPRINTING_FAILED", "REPAIRED",
    "BreakSkipped", "BreakStart", "Breakdown", "DeadlineMiss", "Detail", "FaultIgnored",
    "FeedInHeld", "IdentificationFailed", "Interrupted", "PositioningNotConfirmed",
    "PositioningUnconfirmed", "Rejected", "TakenFromBuffer", "Text", "WaitForProgram",
    "WaitedForPanelAhead", "as_text",
]


class Detail:
    """A typed probe record; ``str()`` gives the text stored in the results."""

    __slots__ = ()


def as_text(value: object) -> str | None:
    """The column text of a detail or reason (a record, a string, None or NaN as it is)."""
    if value is None or value.__class__ is str or value.__class__ is float:
        return value  # type: ignore[return-value]
    return str(value)


@dataclass(frozen=True, slots=True)
class Text(Detail):
    """A fixed statement (no numbers): ``breakdown repaired``, ``shift break over``, a fate's
    reason such as ``corrupt scanner data``."""

    text: str

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True, slots=True)
class FeedInHeld(Detail):
    """``interlock`` at feed-in: Conveyor 1 held ``held`` [s] for the panel ahead on
    XY-Table 2 (:meth:`linesim.plant.robot.table1.XYTable1._hold_feed_in`)."""

    held: float

    def __str__(self) -> str:
        return f"feed-in held {self.held:.3f} s for the panel ahead"


@dataclass(frozen=True, slots=True)
class WaitedForPanelAhead(Detail):
    """``interlock`` before a positioning action: ``waited`` [s] for the panel ahead to keep
    the minimum gap (:meth:`linesim.plant.robot.positioning.Positioning.gap_clear`)."""

    waited: float

    def __str__(self) -> str:
        return f"waited {self.waited:.3f} s for the panel ahead"


@dataclass(frozen=True, slots=True)
class FaultIgnored(Detail):
    """``fault_ignored``: a configured fault that cannot act at the run's fidelity."""

    fault: str
    because: str

    def __str__(self) -> str:
        return f"{self.fault} has no effect: {self.because}"


@dataclass(frozen=True, slots=True)
class PositioningUnconfirmed(Detail):
    """``positioning_unconfirmed``: attempt ``attempt`` of ``attempts`` of step ``step``
    (its ``kind``) on ``side`` ended outside the 1 mm band with the errors [m]."""

    side: str
    step: int
    kind: str
    attempt: int
    attempts: int
    error_x: float
    error_y: float

    def __str__(self) -> str:
        return (f"side {self.side} step {self.step} ({self.kind}) attempt "
                f"{self.attempt}/{self.attempts}: error x={self.error_x * 1e3:.2f} mm, "
                f"y={self.error_y * 1e3:.2f} mm")


@dataclass(frozen=True, slots=True)
class PositioningNotConfirmed(Detail):
    """``divert`` (and the panel's reason for rework): step ``step`` on ``side`` was not
    confirmed within ``tolerance`` [m] (``control.action.tolerance``) in ``attempts``
    attempts."""

    side: str
    step: int
    kind: str
    attempts: int
    tolerance: float = 1e-3

    def __str__(self) -> str:
        return (f"positioning not confirmed within {self.tolerance * 1e3:g} mm: side "
                f"{self.side} step {self.step} ({self.kind}) after {self.attempts} attempts")


@dataclass(frozen=True, slots=True)
class Rejected(Detail):
    """``reject`` (and the panel's reason): the program of ``side`` was not accepted."""

    side: str
    reason: str | None

    def __str__(self) -> str:
        return f"side {self.side}: {self.reason}"


@dataclass(frozen=True, slots=True)
class DeadlineMiss(Detail):
    """``deadline_miss``: the programs were ready ``late`` [s] after the scan, beyond the
    repository's ``budget`` [s]."""

    late: float
    budget: float

    def __str__(self) -> str:
        return f"programs ready after {self.late:.3f} s > {self.budget} s"


@dataclass(frozen=True, slots=True)
class WaitForProgram(Detail):
    """``wait_for_program``: the program of ``side`` is ready at ``ready`` [s]."""

    side: str
    ready: float

    def __str__(self) -> str:
        return f"side {self.side} ready at {self.ready:.3f} s"


@dataclass(frozen=True, slots=True)
class Breakdown(Detail):
    """``breakdown``: failed at ``failed_at`` [s], stopped ``stopped_after`` [s] later at
    the next safe point, repaired in ``repair`` [s]."""

    failed_at: float
    stopped_after: float
    repair: float

    def __str__(self) -> str:
        return (f"failed at t={self.failed_at:.1f} s, stopped after "
                f"{self.stopped_after:.1f} s, repair {self.repair:.1f} s")


@dataclass(frozen=True, slots=True)
class BreakStart(Detail):
    """``break_start``: the break from ``start`` [s] into the shift for ``length`` [s]."""

    start: float
    length: float

    def __str__(self) -> str:
        return f"shift break ({self.start / 3600:.2f} h + {self.length / 3600:.2f} h)"


@dataclass(frozen=True, slots=True)
class BreakSkipped(Detail):
    """``break_skipped``: the action in progress outlasted the break."""

    start: float
    length: float

    def __str__(self) -> str:
        return (f"break {self.start / 3600:.2f} h + {self.length / 3600:.2f} h: the "
                "action in progress outlasted it")


@dataclass(frozen=True, slots=True)
class TakenFromBuffer(Detail):
    """``taken_from_buffer``: the panel waited ``waited`` [s] in the buffer."""

    waited: float

    def __str__(self) -> str:
        return f"after {self.waited:.1f} s in the buffer"


@dataclass(frozen=True, slots=True)
class IdentificationFailed(Detail):
    """``identification_failed``: attempt ``attempt`` (from 1) of the fingerprinter."""

    attempt: int

    def __str__(self) -> str:
        return f"attempt {self.attempt}"


@dataclass(frozen=True, slots=True)
class Interrupted(Detail):
    """``interrupted``: the run was stopped (Ctrl-C) with the plant's check failing."""

    error: BaseException

    def __str__(self) -> str:
        return str(self.error)


#: The fixed statements the model reports.
REPAIRED = Text("breakdown repaired")
BREAK_OVER = Text("shift break over")
CORRUPT_SCAN = Text("corrupt scanner data")
FINGERPRINTING_FAILED = Text("fingerprinting failed")

#: The record of each event kind with a detail (the events table's ``event`` column).
EVENTS: dict[str, tuple[type[Detail], ...]] = {
    "interlock": (FeedInHeld, WaitedForPanelAhead),
    "fault_ignored": (FaultIgnored,),
    "positioning_unconfirmed": (PositioningUnconfirmed,),
    "divert": (PositioningNotConfirmed,),
    "deadline_miss": (DeadlineMiss,),
    "wait_for_program": (WaitForProgram,),
    "breakdown": (Breakdown,),
    "repaired": (Text,),
    "break_start": (BreakStart,),
    "break_skipped": (BreakSkipped,),
    "break_end": (Text,),
    "taken_from_buffer": (TakenFromBuffer,),
    "identification_failed": (IdentificationFailed,),
    "interrupted": (Interrupted,),
    # a panel's fate (the plant's events), with its reason
    "reject": (Rejected, Text),
    "rework": (PositioningNotConfirmed, Text),
}
