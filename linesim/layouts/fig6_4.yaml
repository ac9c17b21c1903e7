# yaml-language-server: $schema=layout.schema.json
# Calibrated with `linesim calibrate` (linesim.study.calibrate): the parameters
# below were fitted to measured targets; everything else is the base layout's.
# base layout: fig3_9_panel.yaml
# command: linesim calibrate experiments/calibration/fig3_9_panel.yaml experiments/calibration/thesis_prototype.csv --fit robot.t_patch=1:8:4.36 --fit robot.t_controller_on=0:1.5:0.4815 --fit control.slip.gain_accel=0.0001:0.01:0.0045 --fit control.slip.gain_brake=0.0001:0.02:0.01 --seeds 1 2 3 4 5 6 7 8 --out linesim/layouts/fig6_4.yaml
# fitted over seeds [1, 2, 3, 4, 5, 6, 7, 8] (std. error):
#   robot.t_patch = 4.36 (0.27439)
#   robot.t_controller_on = 0.4815 (0.1)
#   control.slip.gain_accel = 0.0045055 (0.00083156)
#   control.slip.gain_brake = 0.0099704 (0.00073938)
# targets: measured / simulated, mean over the seeds (residual in tolerances):
#   interval[from=ho1;to=ho2] mean: 53 / 52.97 (-0.02)
#   positioning[kind=patch;mode=coupled;#=1] value(positioned) @ fig6_3.yaml: 1.4 / 1.4 (+0.00)
#   positioning[step=3] value(correction_1): 0.001 / 0.001054 (+0.21)
#   positioning[step=3] value(correction_2): -0.002 / -0.001675 (+0.65)
#   positioning[kind=patch;#=0] value(end_offset) @ fig6_6.yaml: -0.004 / -0.00502 (-1.02)
#   positioning[kind=patch;#=0] value(updates) @ fig6_6.yaml: 6 / 6.125 (+0.25)
#
# The base layout (fig3_9_panel.yaml):
# The 2 m panel of Figure 3.9 on the patching robot with dynamic positioning, at the design
# values of the thesis (Symbols chapter, 2.2.2, 6.2): the layout that `linesim calibrate`
# fits to the measured timeline of Figure 6.4 (experiments/calibration/README.md).
#
# The measured panel is not published.  Its patches are those of linesim's synthetic
# Figure 3.9 panel (`linesim figures fig3_9`: nine defects, twelve patches placed by the real
# placement, LSRH order), with the coordinates the thesis does give put in:
#   - Handover Position 1 at x = 0.375 m copies y = 0.141 m from the patch before it (5.1),
#     so the last table-1 patch has y = 0.141 m;
#   - Figure 6.8 is the coupled move of this panel from x = 0.434 m to x = 0.634 m (6.4);
#   - Handover Position 2 at x = 1.642 m copies y = 0.443 m from the last coupled patch (5.1).
# One patch for XY-Table 1 alone, eight coupled, three for XY-Table 2 alone.
# Trajectory updating as Algorithm 6 has it (4.2.2, line 6): every new camera position of a
# moving panel re-plans, unless it shows the action positioned (6.4, Figure 6.8's third sample).
kind: robot
description: Figure 3.9 panel (12 patches, handovers 0.375 m and 1.642 m), dynamic positioning; calibrated
  with linesim calibrate
x_ho: 0.375
seed: 5
fidelity: dynamic
control:
  controller: {update_rule: refresh}
  slip: {gain_accel: 0.0045055, gain_brake: 0.0099704}
panels:
- id: fig3_9
  length: 2.017
  width: 0.515
  mass: 10.0
  patches:
  - [0.09, 0.141]
  - [0.434, 0.169]
  - [0.634, 0.182]
  - [0.66, 0.236]
  - [1.241, 0.279]
  - [1.522, 0.36]
  - [1.522, 0.386]
  - [1.56, 0.451]
  - [1.605, 0.443]
  - [1.698, 0.074]
  - [1.721, 0.087]
  - [1.746, 0.263]
robot: {t_patch: 4.36, t_controller_on: 0.4815}
