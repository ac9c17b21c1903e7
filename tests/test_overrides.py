"""The one override function (linesim.config.apply_overrides) and its callers' errors."""

from __future__ import annotations

import pytest

from linesim.api import resolve_layout
from linesim.cli import main
from linesim.config import (
    ConfigError,
    ControlParams,
    OverrideError,
    apply_overrides,
    check_path,
    get_path,
    parse_assignment,
    parse_assignments,
)
from linesim.config.plant import PlantLayout


@pytest.fixture(scope="module")
def envisaged() -> PlantLayout:
    return resolve_layout("envisaged")[0]


def test_values_sections_and_overlays(envisaged):
    lay = apply_overrides(envisaged, {
        "control.action.settling_time": 1.25,
        "lines.0.robot.t_patch": 1.5,
        "lines.0.control.camera.delay": 0.3,         # creates the line's overlay
        "lines.0.stations.2.robot.t_clamp": 0.5,     # and the station's
        "source.generator.kind_weights.rot": 0.1,    # a key of a mapping
        "buffer": {"capacity": 12},                   # a whole section
    })
    assert lay.control.action.settling_time == 1.25
    assert lay.lines[0].robot.t_patch == 1.5
    ctl = lay.line_control(lay.lines[0])
    # the overlay changes what it names; the rest is the plant's (settling included)
    assert ctl.camera.delay == 0.3 and ctl.action.settling_time == 1.25
    assert ctl.camera.sample_time == envisaged.control.camera.sample_time
    st = lay.lines[0].stations[2]
    robot = lay.lines[0].station_robot(st)
    assert robot.t_clamp == 0.5 and robot.t_patch == 1.5  # over the line's robot
    assert lay.source.generator.kind_weights["rot"] == 0.1
    # a whole section replaces the section: the keys it leaves out take their defaults
    assert lay.buffer.capacity == 12 and lay.buffer.policy == "fifo"
    assert envisaged.buffer.policy == "balance"
    # the layout given is not changed
    assert envisaged.control.action.settling_time == 0.5
    assert get_path(lay, "lines.0.control.camera.delay") == 0.3
    assert get_path(lay, "control.camera.view_1") == [-0.35, -0.175]
    # one entry of a list of values
    lay = apply_overrides(lay, {"control.camera.view_1.0": -0.4,
                                "source.generator.lengths.4": 3.5})
    assert lay.control.camera.view_1 == (-0.4, -0.175)
    assert lay.source.generator.lengths[-1] == 3.5 and get_path(lay, "control.camera.view_1.0") \
        == -0.4


def test_paths_apply_in_order_and_no_updates_is_the_same_layout(envisaged):
    assert apply_overrides(envisaged, {}) is envisaged
    lay = apply_overrides(envisaged, {"buffer": {"capacity": 5}, "buffer.policy": "spt"})
    assert (lay.buffer.capacity, lay.buffer.policy) == (5, "spt")


def test_equal_to_editing_the_yaml(envisaged):
    """The override and the same key written into the YAML give one layout."""
    from linesim.config import parse_model

    text = resolve_layout("prototype")[1]
    edited = open(text).read() + "control:\n  camera:\n    delay: 0.25\n"
    a = parse_model(edited, PlantLayout)
    b = apply_overrides(resolve_layout("prototype")[0], {"control.camera.delay": 0.25})
    assert a == b and a.model_dump() == b.model_dump()


@pytest.mark.parametrize(("updates", "at", "pattern", "close"), [
    ({"control.action.setling_time": 1.5}, "control.action.setling_time",
     r"^control\.action\.setling_time: unknown key; did you mean settling_time\? \(valid keys "
     r"of control\.action: max_duration, rest_velocity, settling_time, substeps, tolerance\) "
     r"\(value: 1\.5\)$", ["settling_time"]),
    ({"lines.0.robt.t_patch": 1}, "lines.0.robt.t_patch", r"did you mean robot\?", ["robot"]),
    ({"contrl.camera.delay": 1}, "contrl.camera.delay", r"did you mean control\?", ["control"]),
    ({"control.camera": {"dely": 0.2}}, "control.camera.dely",
     r"^control\.camera\.dely: unknown key; did you mean delay\?", ["delay"]),
    ({"lines.3.count": 2}, "lines.3.count",
     r"index 3 is out of range: lines has 1 entry \(0 to 0\)", []),
    ({"scanner.cycle.x": 2}, "scanner.cycle.x",
     r"scanner\.cycle is a value \(5\.0\), not a section with 'x'; set it whole", []),
    ({"control.camera.view_1.2": 0.1}, "control.camera.view_1.2",
     r"index 2 is out of range: control\.camera\.view_1 has 2 entries", []),
    ({"control.camera.view_1.0": 0.1}, "control.camera.view_1",
     r"camera view_1 must be an interval lo < hi, got \(0\.1, -0\.175\)", []),
    ({"control.action.settling_time": -1}, "control.action.settling_time",
     r"Input should be greater than or equal to 0 \(got -1\); allowed \[0, 60\] s$", []),
    ({"fidelity": "exact"}, "fidelity", r"Input should be 'kinematic' or 'dynamic'", []),
    ({"control.camera.sample_time": 0.01}, "control.camera.delay",
     r"camera delay \(0\.1 s\) must be at most 7 sample times \(0\.07 s\) \(after setting "
     r"control\.camera\.sample_time=0\.01\)", []),
    ({"lines.0.robot.y_cnv1": 0.3, "lines.0.stations.0.robot.y_cnv1": 0.25},
     "lines.0.stations.0.robot.y_cnv1", r"y_cnv1 = 0\.25 differs from lines\.0\.robot\.y_cnv1",
     []),
    ({"optimizer.limits": {}}, "optimizer.limits", r"unknown key; it moved to limits", []),
    ({"optimizer.placement.exact_budget": 0.5}, "optimizer.placement.exact_budget",
     r"unknown key; it moved to optimizer\.placement\.exact_rounds and exact_starts",
     ["time_budget", "exact_rounds"]),
    ({"lines.0.stations.1.side": "top"}, "lines.0.stations.1.side",
     r"valid keys of lines\.0\.stations\.1: faults, kind, t_turn", []),
    ({"lines..count": 1}, "lines..count", r"not a dotted path", []),
])
def test_errors_name_the_path_the_value_and_what_is_valid(envisaged, updates, at, pattern,
                                                          close):
    with pytest.raises(OverrideError, match=pattern) as exc:
        apply_overrides(envisaged, updates)
    err = exc.value
    assert isinstance(err, ConfigError)
    assert err.at == at and str(err).startswith(f"{at}: ")
    assert err.suggestions == close


def test_check_path_knows_unset_sections(envisaged):
    check_path(envisaged, "lines.0.stations.0.robot.t_patch")  # an unset overlay
    check_path(envisaged, "lines.0.control.slip.max_slip")
    with pytest.raises(OverrideError, match="did you mean max_slip"):
        check_path(envisaged, "lines.0.control.slip.max_slp")


def test_any_config_model():
    prm = apply_overrides(ControlParams(), {"camera.dropout": 0.5, "limits.x.v_max": 0.5})
    assert prm.camera.dropout == 0.5 and prm.limits.x.v_max == 0.5
    with pytest.raises(OverrideError, match="did you mean camera"):
        apply_overrides(ControlParams(), {"camra.dropout": 0.5})


@pytest.mark.parametrize(("text", "value"), [
    ("control.camera.delay=0.2", 0.2),
    ("control.action.tolerance=1e-3", 0.001),  # exponent notation is a number (YAML 1.2)
    ("fidelity=dynamic", "dynamic"),
    ("control.camera.view_1=[-0.3, -0.2]", [-0.3, -0.2]),
    ("lines.0.control={camera: {delay: 0.3}}", {"camera": {"delay": 0.3}}),
    ("source.path=panels=1.jsonl", "panels=1.jsonl"),  # the first = separates
])
def test_parse_assignment(text, value):
    assert parse_assignment(text)[1] == value


def test_parse_assignment_errors():
    with pytest.raises(OverrideError, match="expected PATH=VALUE"):
        parse_assignment("control.camera.delay")
    with pytest.raises(OverrideError, match="not valid YAML"):
        parse_assignment("control.camera.view_1=[1, 2")
    assert parse_assignments(["seed=1", "seed=2"]) == {"seed": 2}


@pytest.mark.parametrize("command", [
    ["run", "prototype", "--hours", "0.1"],
    ["show", "prototype"],
])
def test_cli_bad_set_exits_2_and_writes_nothing(command, tmp_path, capsys):
    out = tmp_path / "out"
    args = [*command, "--set", "control.action.setling_time=1"]
    if command[0] == "run":
        args += ["--out", str(out), "--quiet"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert ("control.action.setling_time: unknown key; did you mean settling_time?" in err)
    assert not out.exists()


def test_cli_sweep_bad_set_exits_2_and_writes_nothing(tmp_path, capsys):
    study = tmp_path / "s.yaml"
    study.write_text("base: prototype\nfactors: {grid: {buffer.capacity: [5, 10]}}\n"
                     "replications: 1\nhorizon: 0.1\nwarmup: 0.02\n"
                     "kpis: [throughput.panels_per_hour]\n")
    out = tmp_path / "study"
    assert main(["sweep", str(study), "--out", str(out), "--serial", "--quiet",
                 "--set", "control.camera.dely=0.2"]) == 2
    err = capsys.readouterr().err
    assert "sweep: --set: factor 'control.camera.dely' is not a layout parameter" in err
    assert "did you mean delay?" in err
    assert not out.exists()


def test_cli_show_prints_every_default(capsys):
    assert main(["show", "prototype", "--set", "control.camera.delay=0.2"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# yaml-language-server: $schema=")
    from linesim.config import parse_model

    lay = parse_model(text, PlantLayout)
    assert lay.control.camera.delay == 0.2
    for key in ("settling_time:", "position_gain_x:", "radius_unit:", "watchdog_timeout:"):
        assert key in text


def test_show_makes_a_relative_panel_file_absolute(tmp_path):
    """The shown layout runs from anywhere: its panel file is named by its absolute path."""
    import numpy as np

    from linesim.api import show
    from linesim.config import parse_model
    from linesim.panels import generate_panels, write_jsonl

    folder = tmp_path / "plant"
    folder.mkdir()
    write_jsonl(generate_panels(2, np.random.default_rng(1)), folder / "panels.jsonl")
    (folder / "layout.yaml").write_text("source: {kind: file, path: panels.jsonl}\n")
    lay = parse_model(show(folder / "layout.yaml"), PlantLayout)
    assert lay.source.path == str((folder / "panels.jsonl").resolve())
