"""Where every panel of the plant is and what happened to it: the ledger of a run.

Every panel is accounted for at all times: the ledger's counts (entered = out + rejected +
rework + in process) are checked against a census of what the stations physically hold
(:meth:`linesim.plant.plant.Plant.check_conservation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from linesim.config import ControlParams, RobotConfig
from linesim.optimize import Program
from linesim.panels.stock import PanelSummary
from linesim.record.probes import Detail

__all__ = ["ConservationError", "Ledger", "PanelCounts", "PanelState", "Patches",
           "ProgramFacts", "predicted_time"]


class ConservationError(AssertionError):
    """Panels were lost or duplicated: the ledger and the stations disagree."""


@dataclass(eq=False)
class PanelState:
    """Where a panel is and what happened to it.

    ``programs``: the parsed program of each side while the panel is in the plant (then only
    its patch count, :class:`Patches`); ``panel`` likewise its summary, then its
    :class:`PanelCounts`; ``facts``: what the results' programs table records of each side's
    program."""

    panel: PanelSummary | PanelCounts
    programs: dict[str, Program | Patches]
    predicted: float
    corrupt: bool = False
    location: str = "inbound"
    scanned: float | None = None
    finished: float | None = None
    fate: str | None = None  # outbound | reject | rework
    reason: Detail | None = None
    line: str | None = None
    facts: dict[str, ProgramFacts] = field(default_factory=dict)

    def done(self) -> None:
        """The plant is done with the panel: keep only the patch count of its programs and
        the defect counts of its summary (a run does not hold every panel's moves and defects
        for its whole horizon)."""
        self.programs = {side: Patches(p.n_patches) for side, p in self.programs.items()}
        self.panel = PanelCounts.of(self.panel)


class PanelCounts(NamedTuple):
    """What the record keeps of a panel the plant is done with (the panels table's columns:
    a week's defect summaries would be some 120 MiB)."""

    id: str
    length: float
    width: float
    thickness: float
    mass: float
    n_top: int
    n_bottom: int

    @classmethod
    def of(cls, panel: PanelSummary | PanelCounts) -> PanelCounts:
        if isinstance(panel, PanelCounts):
            return panel
        return cls(panel.id, panel.length, panel.width, panel.thickness, panel.mass,
                   len(panel.top), len(panel.bottom))


class Patches(NamedTuple):
    """What the record keeps of a finished panel side's program."""

    n_patches: int


class ProgramFacts(NamedTuple):
    """What a run records of a side's program beside its JSON (the programs table)."""

    accepted: bool
    reason: str | None
    n_patches: int
    duration: float
    method: str | None

    @classmethod
    def of(cls, program: Program) -> ProgramFacts:
        return cls(program.accepted, program.reason, program.n_patches, program.duration,
                   program.method)


@dataclass
class Ledger:
    """Counts of panels by fate; ``entered`` counts panels the scanner took."""

    entered: int = 0
    out: int = 0
    rejected: int = 0
    rework: int = 0
    in_process: int = 0

    def balanced(self) -> bool:
        return self.entered == self.out + self.rejected + self.rework + self.in_process


def predicted_time(programs: dict[str, Program], robot: RobotConfig,
                   control: ControlParams) -> float:
    """Predicted robot time [s] of a panel: positioning, patching and the fixed mechanics of
    one pass (feed-in, handovers, move-out: clamps and lifts).

    A positioning action takes its move's time-optimal trajectory time (the program's
    prediction, 3.5, with the axis limits of ``control``) and then the settling time of
    ``control`` (6.2), the same two terms as an action of the kinematic fidelity.
    """
    settle = control.action.settling_time
    total = 0.0
    for prog in programs.values():
        actions = sum(m.kind != "feed_in" for m in prog.moves)
        total += prog.duration + actions * settle + prog.n_patches * robot.t_patch
        total += 4 * robot.t_clamp + 4 * robot.t_lift
    return total
