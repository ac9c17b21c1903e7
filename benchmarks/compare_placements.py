"""Placements and programs of generated panels, bit for bit, against another version's.

Speed work on the placement (3.1) must not move a single patch: this script places every
defect (after the sanity check, 3.1.4) of ``--panels`` seeded generated panels under the
default constraints and two other settings, and builds both sides' processing programs
under the default configuration, generates two streams of a shift's panels (the generator,
2.4), and writes a digest of every result's exact bytes (centres, count, pose, flags,
reason, solid fractions; the program's JSON without its planning wall time; each panel's
fingerprint and the generator's state at the end) to a file (``--write``) or checks them
against one written by another tree (``--check``).  Run the writer with the other version
on ``PYTHONPATH``:

    PYTHONPATH=/tmp/main python /tmp/main/benchmarks/compare_placements.py --write ref.json
    PYTHONPATH=$PWD python benchmarks/compare_placements.py --check ref.json

Exits 1 and names the first differences when anything differs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time

import numpy as np

from linesim.optimize import build_program, place_patches, sanity_check
from linesim.panels import generate_panels
from linesim.panels.stock import panel_fingerprint

#: The constraint settings: the defaults, a stricter solid-wood share with a smaller count
#: limit, and the overlap allowance that takes the general (non-lattice) paths.
SETTINGS: dict[str, dict[str, object]] = {
    "default": {},
    "solid0.2_max5": {"min_solid_fraction": 0.2, "max_patches": 5},
    "overlap0.3_off_panel": {"max_overlap_fraction": 0.3, "centers_on_panel": False},
}


#: Panels of each generated stream whose fingerprints are compared (about a shift's).
GENERATED = 2500


def _digest(p) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(p.centers, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(p.solid_fractions, dtype="<f8").tobytes())
    h.update(repr((p.count, tuple(float(v) for v in p.pose), p.evaluated, p.covered,
                   p.feasible, p.reason, p.stopped_early, p.method, p.lattice_count,
                   p.lower_bound)).encode())
    return h.hexdigest()


def results(n_panels: int, seed: int) -> tuple[dict[str, str], dict[str, float]]:
    panels = generate_panels(n_panels, np.random.default_rng(seed))
    out: dict[str, str] = {}
    secs: dict[str, float] = {}
    for name, upd in SETTINGS.items():
        t0 = time.process_time()
        for p in panels:
            for side in ("top", "bottom"):
                for d in sanity_check(list(p.side(side))):
                    out[f"{name}/{p.id}/{side}/{d.id}"] = _digest(
                        place_patches(d.polygon, p.outline, **upd))
        secs[name] = time.process_time() - t0
    t0 = time.process_time()
    for p in panels:
        for side in ("top", "bottom"):
            data = json.loads(build_program(p, side).to_json())
            data.pop("planning_time")  # the wall time the stack took: not a result
            text = json.dumps(data, sort_keys=True)
            out[f"program/{p.id}/{side}"] = hashlib.sha256(text.encode()).hexdigest()
    secs["programs"] = time.process_time() - t0
    # the generator itself: every panel of a longer stream, and the generator's state after it
    t0 = time.process_time()
    for s in (seed, 5):
        rng = np.random.default_rng(s)
        for p in generate_panels(GENERATED, rng):
            out[f"panel/{s}/{p.id}"] = panel_fingerprint(p).hex()
        out[f"panel/{s}/state"] = hashlib.sha256(repr(rng.bit_generator.state).encode()).hexdigest()
    secs["panels"] = time.process_time() - t0
    return out, secs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--panels", type=int, default=150)
    ap.add_argument("--seed", type=int, default=11)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="FILE")
    g.add_argument("--check", metavar="FILE")
    args = ap.parse_args()
    got, secs = results(args.panels, args.seed)
    n_place = sum(not k.startswith(("program/", "panel/")) for k in got)
    n_prog = sum(k.startswith("program/") for k in got)
    print(f"{n_place} placements, {n_prog} programs of {args.panels} panels, "
          f"{len(got) - n_place - n_prog - 2} generated panels "
          f"(seed {args.seed}); CPU " + ", ".join(f"{k} {v:.1f} s" for k, v in secs.items()))
    if args.write:
        with open(args.write, "w") as f:
            json.dump({"panels": args.panels, "seed": args.seed, "results": got}, f)
        return
    with open(args.check) as f:
        ref = json.load(f)
    if (ref["panels"], ref["seed"]) != (args.panels, args.seed):
        sys.exit(f"{args.check} holds {ref['panels']} panels of seed {ref['seed']}; "
                 f"run with --panels {ref['panels']} --seed {ref['seed']}")
    want = ref["results"]
    bad = sorted(k for k in want.keys() | got.keys() if want.get(k) != got.get(k))
    if bad:
        print(f"DIFFERENT: {len(bad)} of {len(want)}, e.g. " + ", ".join(bad[:8]))
        sys.exit(1)
    print(f"equal: {len(want)} of {len(want)}")


if __name__ == "__main__":
    main()
