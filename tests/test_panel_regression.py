"""Panel-generator regression: the generator draws exactly the panels of a reference version.

A seed is a promise to the user: a study run again with the same seed sees the same panels.
Speed work on :mod:`linesim.panels.generate` must not change a single coordinate.
``tests/data/panel_regression.json`` holds SHA-256 digests of every generated panel (id,
dimensions, mass, outline and every defect's id, kind and vertices, bit for bit) for several
generator configurations and seeds, computed by the code *before* the generator speed-up
(``python tests/test_panel_regression.py --write`` with that version on ``PYTHONPATH``); the
digests are not produced by the code under test.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

from linesim.config import PanelGeneratorConfig
from linesim.panels import generate_panels

DATA = Path(__file__).parent / "data" / "panel_regression.json"

#: name -> (generator overrides, number of panels); each with the seeds SEEDS.
CONFIGS: dict[str, tuple[dict, int]] = {
    "default": ({}, 60),
    "duplicates_stepped_no_margin": (
        {"duplicate_share": 0.5, "edge_margin": 0.0, "stepped_share": 1.0}, 30),
    "big_rough_many_vertices": (
        {"big_share": 0.1, "single_share": 0.6, "vertices": (3, 400), "roughness": 0.55}, 30),
}
SEEDS = (1, 2, 3)


def panel_digest(p) -> str:
    h = hashlib.sha256()
    h.update(repr((p.id, p.length, p.width, p.thickness, p.mass)).encode())
    h.update(np.ascontiguousarray(shapely.get_coordinates(p.outline), "<f8").tobytes())
    for side in ("top", "bottom"):
        for d in p.side(side):
            h.update(repr((side, d.id, d.kind.value)).encode())
            h.update(np.ascontiguousarray(shapely.get_coordinates(d.polygon), "<f8").tobytes())
    return h.hexdigest()[:20]


def digests() -> dict[str, list[str]]:
    out = {}
    for name, (over, n) in CONFIGS.items():
        for seed in SEEDS:
            panels = generate_panels(n, np.random.default_rng(seed), PanelGeneratorConfig(**over))
            out[f"{name}/{seed}"] = [panel_digest(p) for p in panels]
    return out


@pytest.fixture(scope="module")
def reference() -> dict[str, list[str]]:
    return json.loads(DATA.read_text())


@pytest.mark.parametrize("name", list(CONFIGS))
@pytest.mark.parametrize("seed", SEEDS)
def test_generator_draws_the_reference_panels(reference, name, seed):
    over, n = CONFIGS[name]
    panels = generate_panels(n, np.random.default_rng(seed), PanelGeneratorConfig(**over))
    got = [panel_digest(p) for p in panels]
    want = reference[f"{name}/{seed}"]
    bad = [panels[i].id for i, (g, w) in enumerate(zip(got, want, strict=True)) if g != w]
    assert not bad, f"{name}, seed {seed}: panels differ from the reference: {bad[:10]}"


if __name__ == "__main__":  # pragma: no cover - writes the reference with the code on the path
    if "--write" not in sys.argv:
        sys.exit("usage: python tests/test_panel_regression.py --write")
    DATA.write_text(json.dumps(digests(), indent=1) + "\n")
    print(f"wrote {DATA}")
