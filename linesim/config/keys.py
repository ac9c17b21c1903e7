"""The keys of a config model by dotted path: walking the model, naming what is valid near a
wrong key, and keys that earlier layouts had and where their value lives now.

A path is the YAML path of a value: keys and list indices separated by dots,
``lines.0.robot.t_patch``, ``control.camera.delay``.  These helpers serve the loader's error
messages and :func:`linesim.config.apply_overrides`.
"""

from __future__ import annotations

import difflib
import re
import types
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from linesim.config.ranges import type_and_constraints

Loc = tuple[str | int, ...]

#: A dotted path: keys (identifiers) and list indices separated by dots.
PATH_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$")

#: Keys of earlier layouts (by their section and key) and where the value lives now.
MOVED: dict[tuple[str, str], str] = {
    ("optimizer", "limits"): "limits (the layout's top level: the one home of the axis "
                             "limits, for the programs and the positioning alike)",
    ("optimizer", "y_cnv1"): "lines.N.robot.y_cnv1 (the robot's geometry)",
    ("optimizer", "y_cnv2"): "lines.N.robot.y_cnv2 (the robot's geometry)",
    ("optimizer", "x_lb21"): "lines.N.robot.x_lb21 (the robot's geometry)",
    ("generator", "patch_radius"): "source.generator.radius_unit (the unit of the defect "
                                   "size classes; the patch radius is optimizer.placement."
                                   "radius)",
    ("robot", "fidelity"): "fidelity (the layout's top level)",
    ("robot", "camera_dropout"): "control.camera.dropout",
    ("robot", "camera1_fov"): "control.camera.view_1",
    ("robot", "camera2_fov"): "control.camera.view_2",
    ("placement", "exact_budget"): "optimizer.placement.exact_rounds and exact_starts (the "
                                   "exact method is bounded by work, so every machine "
                                   "computes the same programs; optimizer.placement."
                                   "time_budget caps its clock if wanted)",
}


def format_path(loc: Loc) -> str:
    """``("lines", 0, "robot")`` as ``lines.0.robot`` (the syntax of ``--set``)."""
    return ".".join(str(p) for p in loc) or "<root>"


def split_path(path: str) -> Loc:
    """``"lines.0.robot"`` as ``("lines", 0, "robot")``."""
    return tuple(int(p) if p.isdigit() else p for p in path.split("."))


def strip(ann: Any) -> Any:
    """The type behind ``Annotated[...]`` and ``X | None``."""
    return type_and_constraints(ann)[0]


def _discriminator(ann: Any) -> str | None:
    if get_origin(ann) is Annotated:
        for m in get_args(ann)[1:]:
            if isinstance(m, FieldInfo) and isinstance(m.discriminator, str):
                return m.discriminator
        return _discriminator(get_args(ann)[0])
    return None


def is_model(ann: Any) -> bool:
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def union_members(ann: Any) -> list[type[BaseModel]]:
    """The models of a union of models (a station: robot or turner), else []."""
    s = strip(ann)
    if get_origin(s) in (Union, types.UnionType):
        return [a for a in get_args(s) if is_model(a)]
    return []


def pick_member(ann: Any, data: Any) -> type[BaseModel] | None:
    """The member of a union of models that ``data`` (a mapping) is, by its discriminator."""
    members = union_members(ann)
    if not members:
        return None
    key = _discriminator(ann) or "kind"
    tag = data.get(key) if isinstance(data, dict) else getattr(data, key, None)
    for m in members:
        f = m.model_fields.get(key)
        if f is not None and (tag == f.default or tag in get_args(strip(f.annotation))):
            return m
    return None


def member_tags(ann: Any) -> dict[str, type[BaseModel]]:
    """The members of a discriminated union by their tag."""
    key = _discriminator(ann) or "kind"
    out = {}
    for m in union_members(ann):
        f = m.model_fields.get(key)
        if f is not None:
            out[str(f.default)] = m
    return out


def item_type(ann: Any) -> Any:
    """The element type of a list annotation, the value type of a dict, else None."""
    s = strip(ann)
    origin = get_origin(s)
    if origin is list:
        return get_args(s)[0]
    if origin is dict:
        return get_args(s)[1]
    return None


def kind_of(ann: Any) -> str:
    """``"model"``, ``"union"``, ``"list"``, ``"dict"`` or ``"value"``."""
    s = strip(ann)
    if is_model(s):
        return "model"
    if union_members(ann):
        return "union"
    origin = get_origin(s)
    if origin is list:
        return "list"
    if origin is dict:
        return "dict"
    return "value"


def suggestions(key: str, valid: list[str]) -> list[str]:
    """The valid keys close to ``key`` (difflib), best first."""
    return difflib.get_close_matches(key, valid, n=3, cutoff=0.6)


def unknown_key(parent: Loc, key: str, valid: list[str]) -> str:
    """The message for an unknown ``key`` in the section at ``parent``: where it moved, or
    the close valid keys and all of them."""
    section = str(parent[-1]) if parent else ""
    if parent and isinstance(parent[-1], int) and len(parent) > 1:
        section = str(parent[-2])
    moved = MOVED.get((section, key))
    if moved:
        return f"unknown key; it moved to {moved}"
    close = suggestions(key, valid)
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    where = format_path(parent) if parent else "the top level"
    return f"unknown key{hint} (valid keys of {where}: {', '.join(sorted(valid))})"


def clean_loc(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[Loc, type[BaseModel] | None]:
    """A pydantic error location as the YAML path it is (the tags pydantic puts in for unions
    and validator wrappers removed) and the model of the section that holds its last key."""
    out: list[str | int] = []
    ann: Any = model
    holder: type[BaseModel] | None = model
    parts = list(loc)
    i = 0
    while i < len(parts):
        part = parts[i]
        if isinstance(part, str) and "[" in part:  # 'function-after[...]' and the like
            i += 1
            continue
        k = kind_of(ann)
        if k == "union":
            tags = member_tags(ann)
            if isinstance(part, str) and part in tags:
                ann = tags[part]
                i += 1
                continue
            k = "value"
        if k == "model":
            m = strip(ann)
            holder = m
            f = m.model_fields.get(part) if isinstance(part, str) else None
            out.append(part)
            ann = f.annotation if f is not None else Any
        elif k in ("list", "dict"):
            out.append(part)
            ann = item_type(ann)
        else:
            out.append(part)
            ann = Any
        i += 1
    return tuple(out), holder
