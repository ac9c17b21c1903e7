"""Numba's on-disk kernel cache, keyed by every source a kernel may depend on, not one file.

``@njit(cache=True)`` stores compiled kernels next to their module and reuses them as long as
*that* source file is unchanged.  A kernel that calls a kernel of another module (the control
loop calls the motion planner, the placement calls its own helpers) has the callee compiled
into it, so after an upgrade that changes only the callee's module numba would silently load
the old machine code.  Here every cache locator numba knows is wrapped, for linesim's own
functions only: the source stamp that numba compares with the stored index is extended by a
digest of every ``.py`` file of the subpackages that hold kernels (those that import numba:
``motion``, ``control``, ``optimize``) and of ``config`` (the parameter models and constants
they read), so any change there recompiles every kernel once (about 20 s), and nothing stale
is ever loaded.  A kernel can only call compiled code and read constants, so the rest of the
package (the plant, the record, the report) cannot be inlined into one, and changing it
recompiles nothing.  Functions of other packages keep numba's own behaviour.  Imported by
the kernel subpackages (``motion``, ``control``, ``optimize``) before any kernel module;
importing it does not import numba: the locators go in when numba's caching module is first
imported (a run that compiles nothing never imports numba).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

_ROOT = Path(__file__).resolve().parent


#: Subpackages whose sources a kernel may read besides those that import numba: the
#: parameter models and their constants.
_ALWAYS = ("config",)


def _kernel_sources() -> list[Path]:
    """The ``.py`` files a compiled kernel may depend on: every file of each subpackage
    (and top-level module) that imports numba, and of :data:`_ALWAYS`."""
    files = sorted(_ROOT.rglob("*.py"))
    units = set(_ALWAYS)
    for path in files:
        rel = path.relative_to(_ROOT)
        if rel.name != "_numba_cache.py" and "numba" in path.read_text(encoding="utf-8"):
            units.add(rel.parts[0])
    return [p for p in files if p.relative_to(_ROOT).parts[0] in units]


@functools.cache
def package_stamp() -> str:
    """SHA-256 of the kernels' sources (:func:`_kernel_sources`: paths and bytes)."""
    h = hashlib.sha256()
    for path in _kernel_sources():
        h.update(path.relative_to(_ROOT).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _inside(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(_ROOT)
    except (OSError, ValueError):
        return False


def _stamped(base: type) -> type:
    class Stamped(base):  # type: ignore[misc, valid-type]
        @classmethod
        def from_function(cls, py_func, py_file):
            if not _inside(py_file):
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return (super().get_source_stamp(), package_stamp())

    Stamped.__name__ = Stamped.__qualname__ = f"Linesim{base.__name__}"
    return Stamped


def install() -> bool:
    """Put the wrapped locators in front of numba's own (once); False if this numba has no
    locator list to extend (then its default per-file behaviour stays)."""
    try:
        from numba.core.caching import CacheImpl
    except ImportError:  # pragma: no cover - numba reorganised its caching module
        return False
    classes = getattr(CacheImpl, "_locator_classes", None)
    if not isinstance(classes, list):  # pragma: no cover
        return False
    if any(c.__name__.startswith("Linesim") for c in classes):
        return True
    classes[:0] = [_stamped(c) for c in list(classes)]
    return True


#: Whether the wrapped locators are in place (:func:`install`; False until numba's caching
#: module is imported, see :class:`_InstallOnImport`).
INSTALLED = False

_CACHING = "numba.core.caching"


class _InstallOnImport(importlib.abc.MetaPathFinder):
    """Installs the locators right after numba's caching module is first imported, before
    any ``@njit(cache=True)`` is applied (numba's decorators read the locator list then):
    importing this module does not import numba, so a run that compiles nothing (a warm
    kinematic run) never loads it."""

    def find_spec(self, name: str, path: Any = None, target: Any = None
                  ) -> importlib.machinery.ModuleSpec | None:
        if name != _CACHING:
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run = spec.loader.exec_module

        def exec_module(module: ModuleType) -> None:
            global INSTALLED
            run(module)
            INSTALLED = install()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


if _CACHING in sys.modules:
    INSTALLED = install()
elif not any(isinstance(f, _InstallOnImport) for f in sys.meta_path):
    sys.meta_path.insert(0, _InstallOnImport())
