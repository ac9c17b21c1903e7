"""Panels and defects: data model, synthetic generator, GeoJSON / JSON Lines I/O (2.1, 2.4)."""

from linesim.panels.model import (
    SIDES,
    Defect,
    DefectKind,
    Panel,
    SideName,
    rectangle_outline,
)

__all__ = ["SIDES", "Defect", "DefectKind", "Panel", "SideName", "rectangle_outline"]
