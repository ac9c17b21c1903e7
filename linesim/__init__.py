"""linesim: a discrete-event simulator of wood-patching lines for shuttering panels.

The plant is modelled in SimPy (:mod:`linesim.plant`); every panel side runs the real
optimisation stack (:mod:`linesim.optimize`) and every positioning action a fixed-step
sub-simulation of the xy-tables and their control (:mod:`linesim.control`).  The
behaviour follows the thesis "Process Optimization and Control of a Patching Plant for
Shuttering Panels" (Hofmair); section and equation numbers in docstrings refer to it.

Subpackages are imported on demand; ``import linesim`` itself is cheap.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("linesim")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__", "run"]


def __getattr__(name: str):
    # ``linesim.run`` without importing the whole stack at ``import linesim``
    if name == "run":
        from linesim.api import run

        return run
    raise AttributeError(f"module 'linesim' has no attribute {name!r}")
