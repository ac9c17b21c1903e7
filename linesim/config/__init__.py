"""Every parameter of linesim, with its default from the thesis and the source of it.

The pydantic models here are the one place where a default lives.  Each area has its
own module (``motion``, and later ``placement``, ``path``, ``control``, ``plant``...);
this package re-exports the public models.  ``linesim.config`` imports nothing else
from linesim, so every layer may read its defaults from here.
"""

from linesim.config.motion import AxisLimits, RobotLimits

__all__ = ["AxisLimits", "RobotLimits"]
from linesim.config.placement import PlacementConfig  # noqa: E402,F401
from linesim.config.panels import PanelGeneratorConfig  # noqa: E402,F401

__all__ += ["PlacementConfig", "PanelGeneratorConfig"]

from linesim.config.path import (  # noqa: E402
    AntColonyConfig,
    LocalSearchConfig,
    PathConfig,
    ProgramConfig,
    RecedingHorizonConfig,
)

__all__ += [
    "AntColonyConfig",
    "LocalSearchConfig",
    "PathConfig",
    "ProgramConfig",
    "RecedingHorizonConfig",
]
