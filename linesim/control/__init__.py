"""Positioning as a fixed-step continuous sub-simulation: table dynamics (5.2.1),
cascaded control with master-slave coupling (4.1), trajectory updating (4.2)."""
