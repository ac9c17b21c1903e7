"""Optimisation-stack regression: the code gives the results of a reference version.

Speed work on the placement and the programs (a cold program cache) must not change
what the stack decides.  ``tests/data/optimize_reference.json.gz`` holds the *values* that
the reference version computed (``python tests/test_optimize_reference.py --write`` with that
version on ``PYTHONPATH``; they are not produced by the code under test):

* every :func:`linesim.optimize.build_program` result (accepted, reason and every move: kind,
  tables, defect and patch, target, panel point and duration) on both sides of 150 panels
  ``generate_panels(150, default_rng(11))``, default configuration, and
* every field of every :class:`linesim.optimize.Placement` of the sanity-checked defects of
  ``generate_panels(40, default_rng(5))`` under several placement configurations that take
  the other code paths (thesis method, no solid-wood limit, the general overlap path, centres
  off the panel, a low ``max_patches`` with more candidates and starts, heavy refinement).

Discrete results (acceptance, reasons, move kinds and order, which defect and patch, patch
counts, poses, flags) must be equal; lengths, durations and solid-wood fractions equal within
``TOL`` (1e-9 m, s or area fraction: six orders below the 1 mm positioning accuracy).  One
exception: a program may visit the same patches in another order if every zone takes the
same total time (an exact tie in the move durations broken the other way).  Exact
digests would tie the test to one GEOS build and forbid any exact computation that rounds
differently (a clipping area in compiled code instead of a GEOS overlay, say); the decisions
are what the plant sees.

The reference was written by main at b34e888 + the panel-generator speed-up (75452a9), whose
results were bit-identical to those of the code before the placement speed-up of session 1
(the SHA-256 digests of the earlier version of this test).  Deliberate changes since: the
programs of P000100/top and P000131/top were rewritten when the LSRH horizon became h_o = 30
(their coupled zones are longer than one window of the thesis's h_o = 20; the other programs
and every placement are unchanged), and the reasons of the 21 rejected sides and 88 sides with
an unpatchable defect (of the placements' configurations other than hex) when the rescue before
reject came to the default method (its proofs and named constraint; every decision, count and
centre unchanged).  By default a subset is checked
(the programs of the first ``LINESIM_REGRESSION_PANELS`` = 60 panels, the placements of the
first 12); ``LINESIM_REGRESSION_PANELS=150`` checks everything.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from linesim.config import PlacementConfig
from linesim.optimize import build_program, place_patches, sanity_check
from linesim.panels import generate_panels

DATA = Path(__file__).parent / "data" / "optimize_reference.json.gz"
PROGRAM_PANELS, PROGRAM_SEED = 150, 11
PLACEMENT_PANELS, PLACEMENT_SEED = 40, 5
N = int(os.environ.get("LINESIM_REGRESSION_PANELS", "60"))
TOL = 1e-9

CONFIGS: dict[str, dict] = {
    "default": {},
    "hex": {"method": "hex"},
    "nosolid": {"min_solid_fraction": 0.0},
    "overlap": {"max_overlap_fraction": 0.15},
    "offpanel": {"centers_on_panel": False, "min_solid_fraction": 0.3},
    "few": {"max_patches": 3, "reduce_candidates": 4, "refine_starts": 3},
    "refine": {"max_overlap_fraction": 0.25, "refine_starts": 3, "refine_iterations": 40},
}


def program_record(program) -> dict:
    d = program.to_dict()
    return {"accepted": d["accepted"], "reason": d["reason"],
            "moves": [[m["kind"], m["tables"], m["defect_id"], m["patch"], *m["target"],
                       *m["panel_xy"], m["duration"]] for m in d["moves"]]}


def placement_record(pl) -> dict:
    return {
        "count": pl.count, "pose": [float(x) for x in pl.pose], "evaluated": pl.evaluated,
        "covered": pl.covered, "feasible": pl.feasible, "reason": pl.reason,
        "stopped": pl.stopped_early, "method": pl.method, "lattice_count": pl.lattice_count,
        "centers": np.asarray(pl.centers, float).ravel().tolist(),
        "solid": np.asarray(pl.solid_fractions, float).tolist(),
    }


def side_placements(panel, side: str, cfg: PlacementConfig) -> list[dict]:
    return [placement_record(place_patches(d.polygon, panel.outline, config=cfg))
            for d in sanity_check(list(panel.side(side)))]


def differences(got, want, path: str = "") -> list[str]:
    """Where ``got`` and ``want`` differ: floats beyond TOL, anything else at all."""
    if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        return [] if math.isclose(got, want, rel_tol=0.0, abs_tol=TOL) else [
            f"{path}: {got!r} != {want!r}"]
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{path}: length {len(got)} != {len(want)}"]
        return [e for i, (g, w) in enumerate(zip(got, want, strict=True))
                for e in differences(g, w, f"{path}[{i}]")]
    if isinstance(want, dict) and isinstance(got, dict):
        if got.keys() != want.keys():
            return [f"{path}: keys {sorted(got)} != {sorted(want)}"]
        return [e for k in want for e in differences(got[k], want[k], f"{path}.{k}")]
    return [] if got == want else [f"{path}: {got!r} != {want!r}"]


def program_differences(got: dict, want: dict) -> list[str]:
    """:func:`differences`, except that a program that visits the same patches (same
    targets) in another order is accepted when every zone takes the same total time: the
    planner broke an exact tie in the move durations (time-optimal moves whose slower axis
    is the same, 3.5) the other way, on coordinates that differ in the last bits."""
    diff = differences(got, want)
    if not diff or got["accepted"] != want["accepted"] or got["reason"] != want["reason"]:
        return diff
    def by_patch(p):
        return sorted((m[:4] for m in p["moves"]), key=repr), sorted(
            (m for m in p["moves"]), key=lambda m: repr(m[:4]))
    (gk, gm), (wk, wm) = by_patch(got), by_patch(want)
    if gk != wk or differences([m[4:8] for m in gm], [m[4:8] for m in wm]):
        return diff
    zone = {t: 0.0 for t in ("table1", "coupled", "table2")}
    for sign, p in ((1.0, got), (-1.0, want)):
        for m in p["moves"]:
            zone[m[1]] += sign * m[8]
    return diff if any(abs(v) > TOL for v in zone.values()) else []


def compute() -> dict:
    out: dict[str, dict] = {"programs": {}, "placements": {}}
    for p in generate_panels(PROGRAM_PANELS, np.random.default_rng(PROGRAM_SEED)):
        for s in ("top", "bottom"):
            out["programs"][f"{p.id}/{s}"] = program_record(build_program(p, s))
    panels = generate_panels(PLACEMENT_PANELS, np.random.default_rng(PLACEMENT_SEED))
    for name, over in CONFIGS.items():
        cfg = PlacementConfig(**over)
        for p in panels:
            for s in ("top", "bottom"):
                out["placements"][f"{name}/{p.id}/{s}"] = side_placements(p, s, cfg)
    return out


@pytest.fixture(scope="module")
def reference() -> dict:
    with gzip.open(DATA, "rt") as f:
        return json.load(f)


def test_differences_sees_what_matters():
    want = {"a": [1.0, "x", True], "n": 3}
    assert differences({"a": [1.0 + TOL / 2, "x", True], "n": 3}, want) == []
    assert differences({"a": [1.0 + 10 * TOL, "x", True], "n": 3}, want)
    assert differences({"a": [1.0, "y", True], "n": 3}, want)
    assert differences({"a": [1.0, "x", False], "n": 3}, want)
    assert differences({"a": [1.0, "x"], "n": 3}, want)
    assert differences({"a": [1.0, "x", True], "n": 4}, want)


def test_program_differences_accepts_only_an_equally_fast_reordering():
    mv = lambda d, k, x, t: ["patch", "coupled", d, k, x, 0.1, x, 0.4, t]  # noqa: E731
    want = {"accepted": True, "reason": None,
            "moves": [mv("a", 0, 0.1, 0.2), mv("a", 1, 0.2, 0.3), mv("b", 0, 0.5, 0.4)]}
    swapped = {**want, "moves": [want["moves"][1], want["moves"][0], want["moves"][2]]}
    assert program_differences(swapped, want) == []
    slower = {**want, "moves": [mv("a", 1, 0.2, 0.2), mv("a", 0, 0.1, 0.3 + 1e-6),
                                want["moves"][2]]}
    assert program_differences(slower, want)
    moved = {**want, "moves": [mv("a", 1, 0.2 + 1e-6, 0.3), mv("a", 0, 0.1, 0.2),
                               want["moves"][2]]}
    assert program_differences(moved, want)


def test_programs_match_the_reference(reference):
    panels = generate_panels(PROGRAM_PANELS, np.random.default_rng(PROGRAM_SEED))[:N]
    assert len(reference["programs"]) == 2 * PROGRAM_PANELS
    bad = {}
    for p in panels:
        for s in ("top", "bottom"):
            key = f"{p.id}/{s}"
            diff = program_differences(program_record(build_program(p, s)),
                                       reference["programs"][key])
            if diff:
                bad[key] = diff[:3]
    assert not bad, f"programs differ from the reference on {len(bad)} sides: {bad}"


# the fast lane checks the default, the thesis's lattice and a raised overlap limit; the whole
# suite every configuration
FAST_CONFIGS = ("default", "hex", "overlap")


@pytest.mark.parametrize("name", [
    n if n in FAST_CONFIGS else pytest.param(n, marks=pytest.mark.slow) for n in CONFIGS])
def test_placements_match_the_reference(reference, name):
    cfg = PlacementConfig(**CONFIGS[name])
    n = max(1, min(PLACEMENT_PANELS, N // 5))
    panels = generate_panels(PLACEMENT_PANELS, np.random.default_rng(PLACEMENT_SEED))[:n]
    bad = {}
    for p in panels:
        for s in ("top", "bottom"):
            key = f"{name}/{p.id}/{s}"
            diff = differences(side_placements(p, s, cfg), reference["placements"][key])
            if diff:
                bad[key] = diff[:3]
    assert not bad, f"{name}: placements differ from the reference on {len(bad)} sides: {bad}"


if __name__ == "__main__":  # pragma: no cover - writes the reference with the code on the path
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/test_optimize_reference.py --write")
    with gzip.open(DATA, "wt") as f:
        json.dump(compute(), f, separators=(",", ":"))
    print(f"wrote {DATA}")
