"""Optimisation-stack regression: the code gives exactly the results of a reference version.

Speed work on the placement (issue #7: a cold program cache) must not change any result.
``tests/data/placement_regression.json`` holds SHA-256 digests of

* every ``Program.to_json()`` (``planning_time`` zeroed: it is a wall-clock measurement) of
  :func:`linesim.optimize.build_program` on both sides of 150 panels
  ``generate_panels(150, default_rng(11))``, default configuration, and
* every field of every :class:`linesim.optimize.Placement` (centres, pose and solid-wood
  fractions bit for bit, count, reason, flags) of the sanity-checked defects of
  ``generate_panels(40, default_rng(5))`` under several placement configurations that take
  the other code paths (thesis method, no solid-wood limit, the general overlap path, centres
  off the panel, a low ``max_patches`` with more candidates and starts),

computed by the code of main *before* the speed-up (``python
tests/test_placement_regression.py --write`` with that version on ``PYTHONPATH``); the digests
are not produced by the code under test.  By default a subset is checked (the programs of
the first ``LINESIM_REGRESSION_PANELS`` = 60 panels, the placements of the first 12);
``LINESIM_REGRESSION_PANELS=150`` checks everything.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from linesim.config import PlacementConfig
from linesim.optimize import build_program, place_patches, sanity_check
from linesim.panels import generate_panels

DATA = Path(__file__).parent / "data" / "placement_regression.json"
PROGRAM_PANELS, PROGRAM_SEED = 150, 11
PLACEMENT_PANELS, PLACEMENT_SEED = 40, 5
N = int(os.environ.get("LINESIM_REGRESSION_PANELS", "60"))

CONFIGS: dict[str, dict] = {
    "default": {},
    "hex": {"method": "hex"},
    "nosolid": {"min_solid_fraction": 0.0},
    "overlap": {"max_overlap_fraction": 0.15},
    "offpanel": {"centers_on_panel": False, "min_solid_fraction": 0.3},
    "few": {"max_patches": 3, "reduce_candidates": 4, "refine_starts": 3},
    "refine": {"max_overlap_fraction": 0.25, "refine_starts": 3, "refine_iterations": 40},
}


def program_digest(program) -> str:
    d = program.to_dict()
    d["planning_time"] = 0.0
    return hashlib.sha256(json.dumps(d, allow_nan=False).encode()).hexdigest()[:20]


def placement_record(pl) -> dict:
    return {
        "centers": np.asarray(pl.centers, float).tobytes().hex(),
        "count": pl.count, "pose": [float(x).hex() for x in pl.pose],
        "evaluated": pl.evaluated, "covered": pl.covered, "feasible": pl.feasible,
        "reason": pl.reason, "stopped": pl.stopped_early, "method": pl.method,
        "lattice_count": pl.lattice_count,
        "solid": np.asarray(pl.solid_fractions, float).tobytes().hex(),
    }


def side_placements_digest(panel, side: str, cfg: PlacementConfig) -> str:
    recs = [placement_record(place_patches(d.polygon, panel.outline, config=cfg))
            for d in sanity_check(list(panel.side(side)))]
    return hashlib.sha256(json.dumps(recs, sort_keys=True).encode()).hexdigest()[:20]


def compute(n_programs: int, n_placements: int) -> dict:
    out: dict[str, dict[str, str]] = {"programs": {}, "placements": {}}
    for p in generate_panels(PROGRAM_PANELS, np.random.default_rng(PROGRAM_SEED))[:n_programs]:
        for s in ("top", "bottom"):
            out["programs"][f"{p.id}/{s}"] = program_digest(build_program(p, s))
    panels = generate_panels(PLACEMENT_PANELS, np.random.default_rng(PLACEMENT_SEED))
    for name, over in CONFIGS.items():
        cfg = PlacementConfig(**over)
        for p in panels[:n_placements]:
            for s in ("top", "bottom"):
                out["placements"][f"{name}/{p.id}/{s}"] = side_placements_digest(p, s, cfg)
    return out


@pytest.fixture(scope="module")
def reference() -> dict:
    return json.loads(DATA.read_text())


def test_programs_identical_to_reference(reference):
    panels = generate_panels(PROGRAM_PANELS, np.random.default_rng(PROGRAM_SEED))[:N]
    assert len(reference["programs"]) == 2 * PROGRAM_PANELS
    bad = [f"{p.id}/{s}" for p in panels for s in ("top", "bottom")
           if program_digest(build_program(p, s)) != reference["programs"][f"{p.id}/{s}"]]
    assert not bad, f"programs differ from the reference for {len(bad)} sides: {bad[:10]}"


@pytest.mark.parametrize("name", list(CONFIGS))
def test_placements_identical_to_reference(reference, name):
    cfg = PlacementConfig(**CONFIGS[name])
    n = max(1, min(PLACEMENT_PANELS, N // 5))
    panels = generate_panels(PLACEMENT_PANELS, np.random.default_rng(PLACEMENT_SEED))[:n]
    bad = [f"{p.id}/{s}" for p in panels for s in ("top", "bottom")
           if side_placements_digest(p, s, cfg) != reference["placements"][f"{name}/{p.id}/{s}"]]
    assert not bad, f"{name}: placements differ from the reference on {len(bad)} sides: {bad}"


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/test_placement_regression.py --write")
    DATA.write_text(json.dumps(compute(PROGRAM_PANELS, PLACEMENT_PANELS), indent=0) + "\n")
    print(f"wrote {DATA}")
