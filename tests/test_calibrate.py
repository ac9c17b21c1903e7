"""Calibration to measurements (linesim.study.calibrate) and the parameters it fits."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from linesim.api import resolve_layout
from linesim.config import apply_overrides, get_path
from linesim.study.calibrate import (
    CalibrationError,
    Target,
    handover_breakdown,
    read_targets,
    simulate,
    statistic,
)

ROOT = Path(__file__).resolve().parents[1]
PANEL = ROOT / "experiments" / "calibration" / "fig3_9_panel.yaml"


def _kinematic_panel():
    lay, _ = resolve_layout(PANEL)
    return apply_overrides(lay, {"fidelity": "kinematic"})


def test_switching_the_controllers_on_lengthens_each_action_entered_with_them_off():
    """5.1, Position States, entry action 1: controllers that are off are reset and switched
    on before the panel moves.  They are off at feed-in and after every patching action;
    XY-Table 2's stay on from Handover Position 2 into its Position State (Coupled Exit
    holds the panel)."""
    base = _kinematic_panel()
    t_on = 0.37
    a = simulate(base, 1)["positioning"]
    b = simulate(apply_overrides(base, {"robot.t_controller_on": t_on}), 1)["positioning"]
    moves = a["kind"] != "empty"
    steps = a.loc[moves, "kind"].tolist()
    # the first table-2 action after HO2 is entered with XY-Table 2's controllers on
    after_ho2 = steps.index("ho2") + 1
    expected = np.full(len(steps), t_on)
    expected[after_ho2] = 0.0
    got = (b.loc[moves, "duration"] - a.loc[moves, "duration"]).to_numpy()
    assert got == pytest.approx(expected, abs=1e-9)
    assert b.loc[moves, "before_motion"].to_numpy() == pytest.approx(expected, abs=1e-9)
    # the empty lateral moves do not change; nor does the motion itself (same trajectories)
    assert b.loc[~moves, "duration"].tolist() == a.loc[~moves, "duration"].tolist()
    assert b["trajectory"].tolist() == pytest.approx(a["trajectory"].tolist(), abs=1e-12)


def test_handover_breakdown_adds_up_to_the_interval_between_the_handovers():
    t = simulate(_kinematic_panel(), 1)
    b = handover_breakdown(t)
    pos = t["positioning"]
    end = (pos["start"] + pos["duration"]).groupby(pos["kind"]).max()
    assert b["seconds"].sum() == pytest.approx(end["ho2"] - end["ho1"], abs=1e-9)
    assert (b["seconds"] >= -1e-9).all()
    # eight coupled patches of T_p = 2 s; T_z + T_c = 2 s to enter coupled positioning
    assert b.loc[b["part"] == "patching action (T_p)", "seconds"].tolist() == pytest.approx(
        [2.0] * 8)
    assert b.loc[b["part"].str.startswith("XY-Table 2 elevates"), "seconds"].sum() == (
        pytest.approx(2.0))


def _tables():
    pos = pd.DataFrame({
        "panel": ["p"] * 5, "side": ["top"] * 5, "step": [0, 1, 2, 3, 4],
        "kind": ["patch", "ho1", "patch", "ho2", "move_out"],
        "mode": ["table1", "table1", "coupled", "coupled", "table2"],
        "start": [1.0, 3.0, 6.0, 9.0, 12.0], "duration": [1.0, 1.5, 1.2, 0.8, 1.1]})
    ev = pd.DataFrame({"time": [0.0, 0.5, 14.0, 20.0], "event": ["arrive", "feed_in", "leave",
                                                                "leave"],
                       "panel": ["p", "p", "p", "q"]})
    sides = pd.DataFrame({"panel": ["p"], "side": ["top"]})
    return {"positioning": pos, "events": ev, "sides": sides,
            "patches": pd.DataFrame({"start": [2.0, 7.2], "end": [4.0, 9.2]})}


@pytest.mark.parametrize(("target", "stat", "expected"), [
    ("interval[from=ho1;to=ho2]", "mean", 9.8 - 4.5),
    ("interval[from=feed_in;to=leave]", "value", 13.5),
    ("positioning[kind=patch]", "mean(duration)", 1.1),
    ("positioning[kind=patch;mode=coupled]", "value", 1.2),
    ("positioning[mode=coupled;#=1]", "value(start)", 9.0),
    ("positioning", "count", 5.0),
    ("patches", "sum", 4.0),
    ("cycle[event=leave]", "mean", 6.0),
])
def test_statistics_of_a_run(target, stat, expected):
    t = Target(target, stat, 1.0, 0.1, where="t.csv:2")
    assert statistic(t, _tables()) == pytest.approx(expected)


def test_value_needs_exactly_one_row():
    with pytest.raises(CalibrationError, match="t.csv:2: value.*exactly one row, 2 match"):
        statistic(Target("positioning[kind=patch]", "value", 1.0, 0.1, where="t.csv:2"),
                  _tables())


@pytest.mark.parametrize(("line", "message"), [
    ("robots[kind=patch],mean,1,0.1", "expected TABLE"),
    ("positioning[kind],mean,1,0.1", "filter 'kind' is not key=value"),
    ("interval[from=ho1],mean,1,0.1", "interval needs to="),
    ("positioning,average,1,0.1", "statistic 'average'"),
    ("positioning,mean,1,0", "tolerance positive"),
    ("positioning,mean,one,0.1", "must be numbers"),
    ("positioning,mean,1", "3 fields, the header has 4"),
])
def test_bad_targets_name_the_line(tmp_path, line, message):
    p = tmp_path / "targets.csv"
    p.write_text("# a comment\ntarget,statistic,measured,tolerance\n" + line + "\n")
    with pytest.raises(CalibrationError, match=f"targets.csv:3: .*{message}"):
        read_targets(p)


def test_targets_file_header_and_layout_column(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("target,statistic,measured\npositioning,mean,1\n")
    with pytest.raises(CalibrationError, match="header lacks tolerance"):
        read_targets(p)
    p.write_text("target,statistic,measured,tolerance,layout\npositioning,mean,1,0.1,nope.yaml\n")
    with pytest.raises(CalibrationError, match="t.csv:2: layout 'nope.yaml' does not exist"):
        read_targets(p)


def _model_made_targets(truth, tmp_path):
    """Targets measured on the model itself with known parameters (a CSV)."""
    specs = [("interval[from=ho1;to=ho2]", "mean", 1.0),
             ("positioning[kind=patch;mode=coupled]", "mean(duration)", 0.05),
             ("patches", "mean", 0.05)]
    targets = [Target(t, s, 0.0, tol) for t, s, tol in specs]
    from linesim.study.calibrate import evaluate

    values = evaluate({None: truth}, targets, [1])[:, 0]
    p = tmp_path / "model_made.csv"
    rows = [f"{t},{s},{float(v)!r},{tol},model\n"
            for (t, s, tol), v in zip(specs, values, strict=True)]
    p.write_text("target,statistic,measured,tolerance,source\n" + "".join(rows))
    return p


@pytest.mark.slow  # fits: many plant runs (an integration run)
def test_calibrate_recovers_known_parameters_from_model_made_targets(tmp_path):
    """Targets produced by the model with T_p = 3.1 s and a 0.25 s controller switch-on:
    fitted from the design values (2 s, 0 s), the calibration finds both again, with the
    residuals at zero, and the sensitivities are the counts of the actions each acts on."""
    from linesim.study.calibrate import Parameter, calibrate

    base = _kinematic_panel()
    truth = apply_overrides(base, {"robot.t_patch": 3.1, "robot.t_controller_on": 0.25})
    csv_path = _model_made_targets(truth, tmp_path)
    res = calibrate(base, csv_path, [Parameter("robot.t_patch", 1.0, 6.0),
                                     Parameter("robot.t_controller_on", 0.0, 2.0)], seeds=[1])
    assert res.values == pytest.approx([3.1, 0.25], abs=1e-6)
    assert np.abs(res.residuals).max() < 1e-4
    # 8 coupled patches and 9 coupled actions between the handovers (seconds per second)
    assert res.sensitivity[0] == pytest.approx([8.0, 9.0], abs=1e-6)
    assert np.all(np.isfinite(res.std_errors)) and np.all(res.std_errors > 0)


@pytest.mark.slow  # fits: many plant runs (an integration run)
def test_cli_calibrate_writes_a_layout_that_reproduces_the_targets(tmp_path):
    from linesim.cli import main

    base = tmp_path / "panel.yaml"
    base.write_text(PANEL.read_text().replace("fidelity: dynamic", "fidelity: kinematic"))
    truth = apply_overrides(resolve_layout(base)[0], {"robot.t_patch": 2.7})
    csv_path = _model_made_targets(truth, tmp_path)
    out = tmp_path / "calibrated.yaml"
    assert main(["calibrate", str(base), str(csv_path), "--fit", "robot.t_patch=1:5",
                 "--out", str(out), "--quiet"]) == 0
    lay, _ = resolve_layout(out)
    assert lay.robot.t_patch == pytest.approx(2.7, abs=1e-5)
    first, second = out.read_text().splitlines()[:2]
    # the editor's schema line stays first, its relative path the same beside the base file
    assert first == "# yaml-language-server: $schema=../../linesim/layouts/layout.schema.json"
    assert second.startswith("# Calibrated with `linesim calibrate`")
    # written one folder deeper, the schema path follows
    (tmp_path / "deeper").mkdir()
    out3 = tmp_path / "deeper" / "calibrated.yaml"
    assert main(["calibrate", str(base), str(csv_path), "--fit", "robot.t_patch=1:5",
                 "--out", str(out3), "--quiet"]) == 0
    assert out3.read_text().splitlines()[0].endswith("$schema=../../../linesim/layouts/"
                                                      "layout.schema.json")
    # a misspelt path: exit 2, nothing written
    out2 = tmp_path / "never.yaml"
    assert main(["calibrate", str(base), str(csv_path), "--fit", "robot.t_pach=1:5",
                 "--out", str(out2), "--quiet"]) == 2
    assert not out2.exists()
    assert main(["calibrate", str(base), str(csv_path), "--fit", "robot.t_patch=5:1"]) == 2


@pytest.mark.slow  # fits: many plant runs (an integration run)
def test_calibrate_fits_a_control_path_through_the_override_function(tmp_path):
    """A control.* parameter (the settling time after each positioning action, 6.2) is fitted
    by its dotted path, set through linesim.config.apply_overrides as --set would set it."""
    from linesim.study.calibrate import Parameter, calibrate

    base = _kinematic_panel()
    truth = apply_overrides(base, {"control.action.settling_time": 0.8})
    csv_path = _model_made_targets(truth, tmp_path)
    res = calibrate(base, csv_path, [Parameter("control.action.settling_time", 0.1, 1.5)],
                    seeds=[1])
    assert res.values == pytest.approx([0.8], abs=2e-3)
    assert res.layout.control.action.settling_time == pytest.approx(0.8, abs=2e-3)
    # every positioning action between the handovers settles once: XY-Table 2's empty
    # move to Handover Position 1 and the 9 coupled ones
    assert res.sensitivity[0, 0] == pytest.approx(10.0, abs=1e-6)


def test_a_misspelt_parameter_path_names_the_close_keys(tmp_path):
    from linesim.config import OverrideError
    from linesim.study.calibrate import Parameter, calibrate

    base = _kinematic_panel()
    csv_path = _model_made_targets(base, tmp_path)
    with pytest.raises(OverrideError, match="settling_time"):
        calibrate(base, csv_path, [Parameter("control.action.setling_time", 0.1, 1.5)],
                  seeds=[1])



SHIPPED = ROOT / "configs" / "fig6_4.yaml"


@pytest.mark.slow
def test_the_shipped_profile_reproduces_the_measured_timeline():
    """configs/fig6_4.yaml, the prototype as measured: Handover Position 1 -> Handover
    Position 2 within 10 % of Figure 6.4's 53 s (6.3), every action within 1 mm (4.2.2), and
    on Figure 6.8's action (step 3, 0.434 -> 0.634 m) a longer then a shorter trajectory."""
    lay, _ = resolve_layout(SHIPPED)
    assert lay.fidelity == "dynamic"
    t = simulate(lay, lay.seed)
    pos = t["positioning"]
    end = (pos["start"] + pos["duration"]).groupby(pos["kind"]).max()
    assert abs((end["ho2"] - end["ho1"]) - 53.0) <= 5.3
    moves = pos[pos["kind"] != "empty"]
    assert (moves[["error_x", "error_y"]].abs() <= 1e-3).all().all()
    fig6_8 = pos[pos["step"] == 3].iloc[0]
    assert (fig6_8["kind"], fig6_8["mode"]) == ("patch", "coupled")
    assert fig6_8["correction_1"] > 0 > fig6_8["correction_2"]


@pytest.mark.slow
def test_the_shipped_profile_reproduces_the_trajectory_updating_experiments():
    """6.4 with the profile's control parameters (experiments/calibration/README.md, sections
    4 and 5), over the seeds of the fit: Figure 6.6's six updates in the mean (within 0.5),
    Figure 6.8's corrections within 25 % of +1 mm and -2 mm in the mean, and on the profile's
    own seed the thesis's sequence (longer, then shorter)."""
    lay, _ = resolve_layout(SHIPPED)
    assert lay.control.controller.update_rule == "refresh"
    values = {p: float(get_path(lay, p)) for p in
              ("control.slip.gain_accel", "control.slip.gain_brake")}
    fig6_6 = apply_overrides(resolve_layout(ROOT / "experiments" / "calibration" /
                                            "fig6_6.yaml")[0], values)
    seeds = range(1, 9)
    updates = [simulate(fig6_6, s)["positioning"].query("kind == 'patch'")["updates"].iloc[0]
               for s in seeds]
    assert abs(np.mean(updates) - 6.0) <= 0.5
    rows = [simulate(lay, s)["positioning"].query("step == 3").iloc[0] for s in seeds]
    c1 = np.mean([r["correction_1"] for r in rows])
    c2 = np.mean([r["correction_2"] for r in rows])
    assert abs(c1 - 1e-3) <= 0.25e-3
    assert abs(c2 + 2e-3) <= 0.5e-3


def test_lb13_is_where_figure_6_4_clock_starts_and_does_not_move_with_t_z():
    """The panel interrupts LB13 before XY-Table 1 elevates (5.1): a longer T_z delays the
    first positioning action but not the LB13 instant, which comes after LB11 and T_c."""
    from linesim.study.calibrate import lb13_time

    base = _kinematic_panel()
    slow = apply_overrides(base, {"robot.t_lift": 1.7})
    a, b = simulate(base, 1), simulate(slow, 1)
    ta, tb = lb13_time(a, base.robot.t_lift), lb13_time(b, 1.7)
    assert ta == pytest.approx(tb, abs=1e-9)
    feed_in = a["events"].query("event == 'feed_in'")["time"].min()
    assert ta >= feed_in + base.robot.t_clamp - 1e-9
    first = [t["positioning"]["start"].min() for t in (a, b)]
    assert first[0] == pytest.approx(ta + base.robot.t_lift, abs=1e-9)
    assert first[1] == pytest.approx(tb + 1.7, abs=1e-9)
