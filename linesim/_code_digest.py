"""A digest of the code a computation depends on: a module's import closure inside linesim,
plus the versions of the packages that closure imports.

The program cache keys each program by this digest of the optimisation stack (with the
panel and the settings), so that any change of the code a program depends on computes it
anew, and a change elsewhere (the plant, the report) keeps the cache.  The closure follows
every ``import`` statement of a module, at any depth (imports inside functions too, since
they run when the function does), except those under ``if TYPE_CHECKING:`` and those of the
excluded packages; ``from package import name`` depends on ``package.name`` when that is a
module, else on ``package``'s ``__init__``.  A parent package's ``__init__`` is not a
dependency of its submodules (importing them runs it, but the computation does not call it).
Third-party packages count by version (and shapely by its GEOS library too), the standard
library by the Python version.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import importlib.metadata
import sys
from collections.abc import Iterable
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
_PACKAGE = _ROOT.name  # "linesim"


def module_file(name: str) -> Path | None:
    """The source file of the linesim module ``name``, or None if there is none."""
    parts = name.split(".")
    if parts[0] != _PACKAGE:
        return None
    base = _ROOT.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _is_type_checking(test: ast.expr) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _import_nodes(tree: ast.Module) -> Iterable[ast.Import | ast.ImportFrom]:
    # imports are statements: walk the statement lists only, not the expressions
    stack: list[ast.stmt] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)  # only the else branch runs
            continue
        for name in ("body", "orelse", "finalbody"):
            stack.extend(getattr(node, name, ()))
        for handler in getattr(node, "handlers", ()):
            stack.extend(handler.body)
        for case in getattr(node, "cases", ()):
            stack.extend(case.body)


def imports_of(name: str, path: Path) -> set[str]:
    """The modules (dotted names) that the module ``name`` at ``path`` imports."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in _import_nodes(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
            continue
        if node.level:  # relative: from the package, ``level - 1`` steps up
            base = package.split(".")
            base = base[:len(base) - (node.level - 1)]
            mod = ".".join(base + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        for alias in node.names:
            sub = f"{mod}.{alias.name}"
            out.add(sub if module_file(sub) is not None else mod)
    return out


def import_closure(roots: Iterable[str], exclude: Iterable[str] = ()
                   ) -> tuple[dict[str, Path], set[str]]:
    """The linesim modules reachable from ``roots`` (name -> file) and the top-level names
    of the other packages they import."""
    exclude = tuple(exclude)
    found: dict[str, Path] = {}
    other: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in found or any(name == e or name.startswith(e + ".") for e in exclude):
            continue
        path = module_file(name)
        if path is None:
            top = name.split(".")[0]
            if top != _PACKAGE:
                other.add(top)
            continue
        found[name] = path
        todo.extend(imports_of(name, path))
    return found, other


def _version(top: str) -> str:
    if top in sys.stdlib_module_names or top == "__future__":
        return "stdlib"
    if top not in sys.modules and top != "shapely":
        # the installed distribution's version without importing the package (a run whose
        # programs all come from the cache would import numba and SciPy, 60 MB and 0.3 s,
        # for their version alone); a package whose distribution has another name is
        # imported for its ``__version__``
        try:
            return importlib.metadata.version(top)
        except importlib.metadata.PackageNotFoundError:
            pass
    try:
        mod = importlib.import_module(top)
    except ImportError:
        return "absent"
    v = str(getattr(mod, "__version__", "?"))
    if top == "shapely":
        v += f"+geos{getattr(mod, 'geos_version_string', '?')}"
    return v


@functools.cache
def code_digest(roots: tuple[str, ...], exclude: tuple[str, ...] = ()) -> str:
    """SHA-256 of the import closure of ``roots`` (paths and bytes of every file), the
    versions of the packages it imports and the Python version."""
    files, other = import_closure(roots, exclude)
    h = hashlib.sha256()
    h.update(f"python {sys.version_info[0]}.{sys.version_info[1]}\n".encode())
    for name in sorted(files):
        h.update(f"{files[name].relative_to(_ROOT).as_posix()}\n".encode())
        h.update(files[name].read_bytes())
    for top in sorted(other):
        h.update(f"{top}=={_version(top)}\n".encode())
    return h.hexdigest()
