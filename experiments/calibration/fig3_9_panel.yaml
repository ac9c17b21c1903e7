# yaml-language-server: $schema=../../linesim/layouts/layout.schema.json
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
description: "Figure 3.9 panel (12 patches, handovers 0.375 m and 1.642 m), dynamic positioning"
x_ho: 0.375
seed: 5
fidelity: dynamic
control:
  controller: {update_rule: refresh}
panels:
  - id: fig3_9
    length: 2.017
    width: 0.515
    mass: 10.0
    patches:
      - [0.090, 0.141]   # XY-Table 1 alone
      - [0.434, 0.169]   # coupled: Figure 6.8 starts here ...
      - [0.634, 0.182]   # ... and ends here
      - [0.660, 0.236]
      - [1.241, 0.279]
      - [1.522, 0.360]
      - [1.522, 0.386]
      - [1.560, 0.451]
      - [1.605, 0.443]   # last coupled patch: y copied to Handover Position 2
      - [1.698, 0.074]   # XY-Table 2 alone
      - [1.721, 0.087]
      - [1.746, 0.263]
