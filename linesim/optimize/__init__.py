"""The per-side optimisation stack: sanity check (3.1.4), patch placement (3.1), path
planning (3.2) and the processing program."""

from linesim.optimize.placement import Placement, place_patches  # noqa: E402,F401
from linesim.optimize.sanity import sanity_check  # noqa: E402,F401
