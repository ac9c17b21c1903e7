"""Every parameter of linesim, with its default from the thesis and the source of it.

The pydantic models here are the one place where a default lives.  Each area has its
own module (``motion``, and later ``placement``, ``path``, ``control``, ``plant``...);
this package re-exports the public models.  ``linesim.config`` imports nothing else
from linesim, so every layer may read its defaults from here.
"""

from linesim.config.motion import AxisLimits, RobotLimits

__all__ = ["AxisLimits", "RobotLimits"]

# motion: the thesis examples of 3.3 (Figures 3.10, 3.11, A.1)
from linesim.config.motion import GeneratorComparison, SevenPhaseExample  # noqa: E402

__all__ += ["GeneratorComparison", "SevenPhaseExample"]
