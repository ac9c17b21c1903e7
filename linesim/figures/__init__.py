"""Thesis reproductions: every figure that linesim regenerates.

Each submodule of this package (one per thesis chapter or layer: ``motion``,
``placement``, ``paths``, ``control``, ``robot``...) registers its figures with the
:func:`figure` decorator.  A figure function takes the output folder and returns the
paths it wrote.  ``linesim figures`` and the scripts in ``experiments/thesis/`` call
:func:`generate`.  Submodules are discovered automatically, so adding a figure never
means editing this file.
"""

from __future__ import annotations

import importlib
import pkgutil
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Figure", "figure", "available", "generate"]


@dataclass(frozen=True)
class Figure:
    name: str
    title: str
    func: Callable[[Path], list[Path]]


_REGISTRY: dict[str, Figure] = {}


def figure(name: str, title: str) -> Callable[[Callable[[Path], list[Path]]], Callable]:
    """Register ``func(out_dir) -> [paths]`` as the figure ``name``."""

    def deco(func: Callable[[Path], list[Path]]) -> Callable[[Path], list[Path]]:
        if name in _REGISTRY and _REGISTRY[name].func is not func:
            raise ValueError(f"figure {name!r} registered twice")
        _REGISTRY[name] = Figure(name, title, func)
        return func

    return deco


def _discover() -> None:
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")


def available() -> dict[str, Figure]:
    """All registered figures, by name, sorted."""
    _discover()
    return dict(sorted(_REGISTRY.items()))


def generate(
    out: Path, names: Iterable[str] | None = None, *, progress: bool = False
) -> list[Path]:
    """Generate the named figures (all by default) into ``out``; return the paths written."""
    figs = available()
    chosen = list(figs) if names is None else list(names)
    unknown = [n for n in chosen if n not in figs]
    if unknown:
        raise KeyError(f"unknown figure(s) {unknown}; known: {sorted(figs)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for i, name in enumerate(chosen, 1):
        t0 = time.perf_counter()
        paths = figs[name].func(out)
        written.extend(paths)
        if progress:
            print(f"[{i}/{len(chosen)}] {name}: {time.perf_counter() - t0:.1f} s", flush=True)
    return written
