"""Panel and defect data model (thesis 2.1, 2.4).

Coordinates are panel coordinates in metres (2.4): origin at the bottom-left corner of the
smallest rectangle around the panel, x along the panel, y across it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Literal

import shapely
from shapely.geometry import Polygon

SideName = Literal["top", "bottom"]
SIDES: tuple[SideName, SideName] = ("top", "bottom")


class DefectKind(str, Enum):
    """The defect kinds that the scanner reports (2.1)."""

    LOOSE_DEAD_KNOT = "loose_dead_knot"
    LACK_OF_MATERIAL = "lack_of_material"
    RESIN_GALL = "resin_gall"
    BLUE_STAIN = "blue_stain"
    EMBEDDED_BARK = "embedded_bark"
    ROT = "rot"


@dataclass(frozen=True)
class Defect:
    """One detected defect: a single-contour polygon [m] in panel coordinates."""

    id: str
    polygon: Polygon
    kind: DefectKind = DefectKind.LOOSE_DEAD_KNOT


def rectangle_outline(length: float, width: float) -> Polygon:
    """The ideal panel outline: a ``length`` x ``width`` rectangle at the origin."""
    return shapely.box(0.0, 0.0, length, width)


@dataclass(frozen=True)
class Panel:
    """A shuttering panel: dimensions [m], mass [kg], outline and the defects of both sides."""

    id: str
    length: float
    width: float
    thickness: float
    mass: float
    outline: Polygon
    top: tuple[Defect, ...] = field(default_factory=tuple)
    bottom: tuple[Defect, ...] = field(default_factory=tuple)

    def side(self, name: SideName) -> tuple[Defect, ...]:
        """The defects of side ``name`` (``"top"`` or ``"bottom"``)."""
        if name == "top":
            return self.top
        if name == "bottom":
            return self.bottom
        raise ValueError(f"panel {self.id}: side must be 'top' or 'bottom', got {name!r}")
