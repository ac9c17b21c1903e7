"""The per-side optimisation stack: sanity check (3.1.4), patch placement (3.1), path
planning (3.2) and the processing program.

The names are imported from their modules when first used (PEP 562): a run whose programs
all come from the cache needs only :class:`Program` (``linesim.optimize.program``), not the
placement's shapely and SciPy nor the compiled kernels (numba), which are imported with the
first program computed.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from linesim import _numba_cache  # noqa: F401  (kernel cache keyed by the package; first)

if TYPE_CHECKING:
    from linesim.optimize.costs import cost_matrix, pair_costs, path_cost
    from linesim.optimize.paths import METHODS, PathResult, plan_path, register_method
    from linesim.optimize.placement import Placement, place_patches
    from linesim.optimize.program import (
        Move,
        Program,
        build_program,
        panel_to_robot,
        program_from_patches,
        program_from_placements,
    )
    from linesim.optimize.sanity import sanity_check

#: Where each public name lives (imported on first use).
_HOMES = {
    "cost_matrix": "costs", "pair_costs": "costs", "path_cost": "costs",
    "METHODS": "paths", "PathResult": "paths", "plan_path": "paths",
    "register_method": "paths",
    "Placement": "placement", "place_patches": "placement",
    "Move": "program", "Program": "program", "build_program": "program",
    "panel_to_robot": "program", "program_from_patches": "program",
    "program_from_placements": "program",
    "sanity_check": "sanity",
}

__all__ = [
    "METHODS", "Move", "PathResult", "Placement", "Program", "build_program", "cost_matrix",
    "pair_costs", "panel_to_robot", "path_cost", "place_patches", "plan_path",
    "program_from_patches", "program_from_placements", "register_method", "sanity_check",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'linesim.optimize' has no attribute {name!r}")
    value = getattr(import_module(f"linesim.optimize.{home}"), name)
    globals()[name] = value  # once
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOMES})
