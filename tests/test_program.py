"""The processing program (5.1): zones, fixed ends, durations, JSON, Figure 5.3 scenario."""

import itertools
import json
import os
from dataclasses import dataclass

import numpy as np
import pytest
import shapely
from pydantic import ValidationError

from linesim.config import PathConfig, ProgramConfig, RecedingHorizonConfig
from linesim.optimize import Program, build_program, pair_costs, program_from_patches
from linesim.optimize.program import panel_to_robot, robot_to_panel, zone_of
from linesim.panels import Defect, Panel, rectangle_outline

CASES = int(os.environ.get("LINESIM_TEST_CASES", "20"))


@dataclass(frozen=True)
class FakePlacement:
    """Test double with the placement interface (centers, count, covered, feasible, reason)."""

    centers: np.ndarray
    count: int
    covered: bool
    feasible: bool
    reason: str | None


def fake_placer(polygon, outline, *, config):
    """One patch per 2R of the defect's bounding-box length, along its x-axis."""
    radius = config.radius
    x0, y0, x1, y1 = polygon.bounds
    if y1 - y0 > 0.2:
        return FakePlacement(np.empty((0, 2)), 0, False, False, "defect too big to patch")
    k = max(1, int(np.ceil((x1 - x0) / (2 * radius))))
    xs = np.linspace(x0, x1, k + 2)[1:-1]
    c = np.column_stack([xs, np.full(k, (y0 + y1) / 2)])
    return FakePlacement(c, k, True, True, None)


def identity_sanity(defects):
    return list(defects)


def random_panel(rng, length=None, n=None, big=False):
    length = rng.uniform(1.0, 3.0) if length is None else length
    width = 0.5
    n = int(rng.integers(0, 15)) if n is None else n
    defects = []
    for i in range(n):
        x, y = rng.uniform(0.02, length - 0.1), rng.uniform(0.05, 0.45)
        w = rng.choice([0.01, 0.08]) if not big else 0.01
        defects.append(Defect(f"d{i}", shapely.box(x, y - 0.005, x + w, y + 0.005)))
    return Panel(
        "p", length, width, 0.027, 10.0, rectangle_outline(length, width), top=tuple(defects)
    )


def build(panel, config=None, **kw):
    return build_program(panel, "top", config, placer=fake_placer, sanity=identity_sanity, **kw)


def check_program(prog, config, placements):
    m = prog.moves
    assert prog.accepted and prog.reason is None
    assert m[0].kind == "feed_in" and m[0].target == (config.x_fi, config.y_cnv1)
    assert m[-1].kind == "move_out"
    assert m[-1].target == (prog.length + config.x_lb21, config.y_cnv2)
    kinds = [mv.kind for mv in m]
    assert kinds.count("handover1") == 1 and kinds.count("handover2") == 1
    i1, i2 = kinds.index("handover1"), kinds.index("handover2")
    assert 0 < i1 < i2 < len(m) - 1
    assert m[i1].target == (config.x_ho, m[i1 - 1].target[1])  # y copied from previous
    assert m[i2].target == (prog.length - config.x_ho, m[i2 - 1].target[1])
    for k, mv in enumerate(m):
        phase = "table1" if k <= i1 else ("coupled" if k <= i2 else "table2")
        assert mv.tables == phase
        if mv.kind == "patch":
            assert zone_of(mv.target[0], prog.length, config.x_ho) == phase
        if k:
            x_only = mv.kind in ("handover1", "handover2")
            ref = pair_costs(
                [m[k - 1].target], [mv.target], "time", config.limits, y_free=[x_only]
            )[0]
            assert mv.duration == pytest.approx(ref, rel=1e-12)
    got = sorted((mv.defect_id, mv.patch) for mv in m if mv.kind == "patch")
    assert got == sorted((d, k) for d, c in placements.items() for k in range(len(c)))
    for mv in m:
        if mv.kind == "patch":  # target = the table position that puts the patch under the drill
            c = placements[mv.defect_id][mv.patch]
            np.testing.assert_allclose(mv.target, panel_to_robot(c, prog.width), atol=1e-12)
            np.testing.assert_allclose(mv.panel_xy, c, atol=1e-12)


def test_programs_respect_zones_fixed_ends_and_durations():
    rng = np.random.default_rng(0)
    config = ProgramConfig()
    for _ in range(CASES):
        panel = random_panel(rng)
        prog = build(panel, config, rng=np.random.default_rng(1))
        placements = {
            d.id: fake_placer(d.polygon, panel.outline, config=config.placement).centers
            for d in panel.top
        }
        check_program(prog, config, placements)
        assert prog.duration == pytest.approx(sum(mv.duration for mv in prog.moves))


def test_patches_of_one_defect_are_consecutive_within_a_zone():
    rng = np.random.default_rng(1)
    for _ in range(CASES):
        prog = build(random_panel(rng, n=10))
        seq = [(mv.tables, mv.defect_id) for mv in prog.moves if mv.kind == "patch"]
        runs = [k for k, _ in itertools.groupby(seq)]
        assert len(runs) == len(set(runs))


def test_zone_paths_are_optimal_for_few_patches():
    """Each zone is planned between its fixed ends; with few patches it is the optimum."""
    rng = np.random.default_rng(2)
    config = ProgramConfig(path=PathConfig(lsrh=RecedingHorizonConfig(restarts=20)))
    for _ in range(CASES):
        panel = random_panel(rng, length=2.0, n=int(rng.integers(1, 8)), big=True)
        prog = build(panel, config)
        m = prog.moves
        for a, b in (
            ("feed_in", "handover1"),
            ("handover1", "handover2"),
            ("handover2", "move_out"),
        ):
            ia = [mv.kind for mv in m].index(a)
            ib = [mv.kind for mv in m].index(b)
            pts = [mv.target for mv in m[ia + 1 : ib]]
            got = sum(mv.duration for mv in m[ia + 1 : ib + 1])
            best = np.inf
            for perm in itertools.permutations(pts):
                seq = [m[ia].target, *perm]
                end = m[ib].target
                if b in ("handover1", "handover2"):
                    end = (end[0], seq[-1][1])
                seq.append(end)
                best = min(best, pair_costs(seq[:-1], seq[1:], "time").sum())
            assert got == pytest.approx(best, rel=1e-9)


def test_json_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(CASES):
        prog = build(random_panel(rng))
        s = prog.to_json()
        json.loads(s)  # plain JSON
        assert Program.from_json(s) == prog
    rej = build(random_panel(rng, length=0.6))
    assert Program.from_json(rej.to_json()) == rej
    # to_dict is built by hand: the same plain data, in the same order, as dataclasses.asdict
    import dataclasses
    for p in (prog, rej, dataclasses.replace(prog, meta={"a": [1, {"b": 2}]})):
        want = dataclasses.asdict(p)
        want["moves"] = [dataclasses.asdict(m) for m in p.moves]
        got = p.to_dict()
        assert got == want and list(got) == list(want)
        assert [list(m) for m in got["moves"]] == [list(m) for m in want["moves"]]
        assert got["meta"] is not p.meta
    with pytest.raises(ValueError, match="program format must be 1, got 7"):
        Program.from_dict({**prog.to_dict(), "format": 7})


def test_json_text_reads_back_as_the_standard_library_reads_it():
    # the text (orjson) is plain JSON: the standard library reads it as the data of to_dict,
    # and the standard library's own text of that data reads back as the same program (every
    # float, every move equal and hashing alike)
    import dataclasses
    rng = np.random.default_rng(5)
    for _ in range(CASES):
        prog = build(random_panel(rng))
        text = prog.to_json()
        assert json.loads(text) == json.loads(json.dumps(prog.to_dict()))
        back = Program.from_json(json.dumps(prog.to_dict()))
        assert back == prog and Program.from_json(text.encode()) == prog
        assert [hash(m) for m in back.moves] == [hash(m) for m in prog.moves]
        assert [repr(m) for m in back.moves] == [repr(m) for m in prog.moves]
    # a move written with its optional fields left out still reads (the defaults)
    d = prog.to_dict()
    d["moves"] = [{k: v for k, v in m.items() if k not in ("defect_id", "patch")}
                  for m in d["moves"]]
    assert all(m.defect_id is None and m.patch is None for m in Program.from_dict(d).moves)
    # NaN and infinity are no JSON: refused, as json.dumps(allow_nan=False) refuses them
    nan_move = dataclasses.replace(prog.moves[1], duration=float("nan"))
    for bad in (dataclasses.replace(prog, moves=(prog.moves[0], nan_move, *prog.moves[2:])),
                dataclasses.replace(prog, meta={"bound": [1.0, float("inf")]}),
                dataclasses.replace(prog, width=float("-inf"))):
        with pytest.raises(ValueError, match="not JSON compliant"):
            bad.to_json()
    # numpy numbers are written as the Python numbers they equal
    np_meta = dataclasses.replace(prog, meta={"n": np.int64(3), "x": np.float64(0.1)})
    assert json.loads(np_meta.to_json())["meta"] == {"n": 3, "x": 0.1}


def test_rejected_programs_say_why():
    rng = np.random.default_rng(4)
    short = build(random_panel(rng, length=0.6))
    assert not short.accepted and short.moves == ()
    assert "L=0.600 m is shorter than 2 x_ho=0.750 m" in short.reason
    panel = random_panel(rng, n=3)
    big = Defect("huge", shapely.box(0.5, 0.1, 0.6, 0.4))
    panel = Panel(
        panel.id,
        panel.length,
        panel.width,
        panel.thickness,
        panel.mass,
        panel.outline,
        top=(*panel.top, big),
    )
    prog = build(panel)
    assert not prog.accepted and prog.reason == "defect 'huge': defect too big to patch"


def test_figure_5_3_scenario_from_explicit_patch_lists():
    # Figure 5.3: panels of 1 m, 3 m, 2.5 m; handover positions at 0.20 and L - 0.20.
    config = ProgramConfig(x_ho=0.2)
    zones = {
        1.0: [],
        3.0: ["table1", "coupled", "coupled", "table2"],
        2.5: ["table1", "coupled", "coupled", "coupled"],
    }
    xs = {1.0: [], 3.0: [0.10, 0.80, 0.50, 2.95], 2.5: [0.15, 1.50, 1.00, 1.80]}
    for length in (1.0, 3.0, 2.5):
        prog = program_from_patches(length, 0.5, [(x, 0.25) for x in xs[length]], config)
        patches = [mv for mv in prog.moves if mv.kind == "patch"]
        assert [mv.target[0] for mv in patches] == xs[length]  # the given order is kept
        assert [mv.tables for mv in patches] == zones[length]
        ho = {mv.kind: mv.target[0] for mv in prog.moves if mv.kind.startswith("handover")}
        assert ho == {"handover1": 0.2, "handover2": pytest.approx(length - 0.2)}
        given = {None: np.array([(x, 0.25) for x in xs[length]])} if xs[length] else {}
        check_program(prog, config, given)
        assert prog.moves[0].kind == "feed_in" and prog.moves[-1].kind == "move_out"
        assert Program.from_json(prog.to_json()) == prog


def test_explicit_list_must_visit_zones_in_sequence():
    with pytest.raises(
        ValueError,
        match=r"patch 1 at x=0.100 m belongs to zone 'table1', after "
        r"a patch of zone 'coupled'",
    ):
        program_from_patches(3.0, 0.5, [(1.0, 0.2), (0.1, 0.2)])
    with pytest.raises(ValueError, match="shorter than 2 x_ho"):
        program_from_patches(0.5, 0.5, [])
    with pytest.raises(
        ValueError,
        match=r"patch 0 at \(3.100, 0.200\) m lies outside the panel "
        r"\[0, 3.0\] x \[0, 0.5\] m",
    ):
        program_from_patches(3.0, 0.5, [(3.1, 0.2)])


def test_coordinate_transform_is_equation_2_4():
    rng = np.random.default_rng(5)
    W = 0.5
    p = rng.uniform(0, 2, (CASES, 2))
    r = panel_to_robot(p, W)
    # (2.4): rho_p = [-x + x_r, -(W - y) + y_r] is the drill centre (0, 0) at the target
    np.testing.assert_allclose(-p[:, 0] + r[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(-(W - p[:, 1]) + r[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(robot_to_panel(r, W), p, atol=1e-15)


def test_program_config_defaults_and_checks():
    c = ProgramConfig()
    assert (c.x_ho, c.y_cnv1, c.y_cnv2, c.x_lb21) == (0.375, 0.25, 0.25, 0.175)
    assert c.limits.x.as_tuple() == (1.0, 7.898, 394.9)
    assert c.limits.y.as_tuple() == (0.5, 2.896, 144.8)
    with pytest.raises(ValidationError, match="x_ho"):
        ProgramConfig(x_ho=0.0)
    with pytest.raises(ValidationError, match="x_lb21"):
        ProgramConfig(x_lb21=-0.1)


def test_build_program_with_the_real_sanity_check_and_placement():
    from linesim.optimize import place_patches, sanity_check

    rng = np.random.default_rng(6)
    config = ProgramConfig()
    for _ in range(max(CASES // 4, 3)):
        length = float(rng.choice([1.015, 2.015, 3.015]))
        defects = tuple(
            Defect(
                f"d{i}",
                shapely.Point(rng.uniform(0.05, length - 0.05), rng.uniform(0.05, 0.45)).buffer(
                    0.006, 8
                ),
            )
            for i in range(int(rng.integers(1, 12)))
        )
        panel = Panel("p", length, 0.5, 0.024, 10.0, rectangle_outline(length, 0.5), top=defects)
        prog = build_program(panel, "top", config)
        kept = sanity_check(list(defects))
        placements = {
            d.id: place_patches(d.polygon, panel.outline, config=config.placement).centers
            for d in kept
        }
        check_program(prog, config, placements)


_WARM_UP_CHECK = """
import sys
import numpy as np
from numba.core.registry import CPUDispatcher
from linesim.optimize import build_program
from linesim.optimize.program import warm_up
from linesim.panels import generate_panels

def signatures():
    return {f"{m}.{k}": len(v.signatures) for m, mod in list(sys.modules.items())
            if m.startswith("linesim") for k, v in vars(mod).items()
            if isinstance(v, CPUDispatcher)}

panels = generate_panels(12, np.random.default_rng(8))
warm_up()
before = signatures()
assert before["linesim.optimize._placement_kernels.count_rotation"] >= 1, before
for p in panels:
    for s in ("top", "bottom"):
        build_program(p, s)
new = {k: v for k, v in signatures().items() if v != before.get(k, 0)}
assert not new, f"compiled after warm_up: {new}"
"""


@pytest.mark.slow
def test_warm_up_leaves_nothing_to_compile():
    """In a fresh interpreter (nothing compiled or loaded yet), after warm_up the stack on
    generated panels needs no new compiled signatures: the plant's worker processes inherit
    the compiled code from the parent instead of compiling it again."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _WARM_UP_CHECK], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]


def test_kernel_cache_is_keyed_by_every_kernel_source(monkeypatch):
    """Every linesim kernel's numba cache stamp includes a digest of every source a kernel
    may depend on (the subpackages that hold kernels, and config), so a change of a callee
    in another module recompiles its callers instead of loading stale machine code, while a
    change of the plant does not; functions of other packages keep numba's own locators."""
    from numba.core.caching import CacheImpl

    from linesim import _numba_cache as nc
    from linesim.control import _kernel as control_kernel
    from linesim.motion import kernel as motion_kernel
    from linesim.optimize import _placement_kernels as placement_kernels

    assert nc.INSTALLED
    for fn in (placement_kernels.count_rotation, control_kernel.run_action,
               motion_kernel.plan_kernel):
        loc = fn._cache._impl._locator
        assert type(loc).__name__.startswith("Linesim"), type(loc)
        own, package = loc.get_source_stamp()
        assert package == nc.package_stamp() and len(package) == 64
    sources = {p.relative_to(nc._ROOT).as_posix() for p in nc._kernel_sources()}
    assert {"motion/kernel.py", "control/_kernel.py", "control/_trajectory.py",
            "optimize/_placement_kernels.py", "optimize/paths/_kernels.py",
            "config/control.py"} <= sources
    assert not {p for p in sources if p.startswith(("plant/", "record/", "report/"))}
    outside = [c for c in CacheImpl._locator_classes if c.__name__.startswith("Linesim")]
    assert all(c.from_function(len, __file__) is None for c in outside)
    # a different package digest is a different stamp: numba's index then does not match
    loc = placement_kernels.count_rotation._cache._impl._locator
    before = loc.get_source_stamp()
    monkeypatch.setattr(nc, "package_stamp", lambda: "0" * 64)
    assert loc.get_source_stamp() != before


def test_the_provider_looks_ahead_no_further_than_the_horizon_reaches():
    """A plant's scanner takes at most one panel per scan cycle (2.3): near the horizon the
    provider schedules (and has generated) only the panels the run can still ask for, not
    ``lookahead`` more."""
    from linesim.panels.stock import GeneratedStock
    from linesim.plant.programs import ProgramProvider

    bounded_panels = GeneratedStock(40, np.random.default_rng(4))
    free_panels = GeneratedStock(40, np.random.default_rng(4))
    clock = {"now": 0.0}
    bounded = ProgramProvider(bounded_panels, ["top"], ProgramConfig(), workers=1, chunk=1,
                              lookahead=20)
    free = ProgramProvider(free_panels, ["top"], ProgramConfig(), workers=1, chunk=1,
                           lookahead=20)
    bounded.reach_until(lambda: clock["now"], 1000.0, 10.0)
    clock["now"] = 972.5  # 2 more panels at most (982.5, 992.5), and one of margin
    bounded.get("P000000")
    free.get("P000000")
    assert bounded_panels.generated == 1 + 3
    assert free_panels.generated == 1 + 20
    clock["now"] = 0.0  # far from the horizon: the look-ahead as configured
    bounded.get("P000001")
    assert bounded_panels.generated == 2 + 20
    with pytest.raises(ValueError, match="scan cycle"):
        free.reach_until(lambda: 0.0, 100.0, 0.0)


def test_the_provider_looks_ahead_as_far_as_the_pace_so_far_reaches_with_a_margin():
    """After 61 panels in 6,000 s, 4,000 s before the horizon: the pace so far reaches
    61 / 6000 * 4000 = 40.7 more panels; with the 25 % margin and 8 panels of slack,
    ceil(50.8) + 8 = 59 (the scan cycle alone would allow 401)."""
    from linesim.panels.stock import GeneratedStock
    from linesim.plant.programs import ProgramProvider

    panels = GeneratedStock(150, np.random.default_rng(5))
    prov = ProgramProvider(panels, ["top"], ProgramConfig(), workers=1, chunk=1,
                           lookahead=100)
    prov.reach_until(lambda: 6000.0, 10000.0, 10.0)
    prov.get("P000060")
    assert panels.generated == 61 + 59
