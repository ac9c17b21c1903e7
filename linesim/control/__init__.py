"""Positioning as a fixed-step continuous sub-simulation: table dynamics (5.2.1),
cascaded control with master-slave coupling (4.1), trajectory updating (4.2)."""

from linesim.control.friction import belt_friction_torque
from linesim.control.positioning import TRACE_COLUMNS, PositioningResult, simulate_positioning

__all__ = ["TRACE_COLUMNS", "PositioningResult", "belt_friction_torque", "simulate_positioning"]
