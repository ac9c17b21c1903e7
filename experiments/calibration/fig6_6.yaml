# Experiment 1 of thesis 6.4 (Figures 6.6 and 6.7) inside the robot's state machines: "the
# clamping pressure is reduced to half of its nominal value in order to induce high slip";
# "positioning a 3m-panel of 20kg over a distance of 0.9m" by XY-Table 1, "the current panel
# position is used to compute the position deviation, meaning T_dv = 0 s".  The panel is fed
# in to LB13 (x = -0.175 m) and its first patch is at x = 0.725 m, 0.9 m on; Handover Position
# 1 at x_ho = 1.0 m keeps that move for XY-Table 1 alone.  No lateral move (the patch is at
# the feed-in's lateral position y_cnv1 = 0.25 m: y = W - 0.25).  Trajectory updating as
# Algorithm 6 has it (4.2.2, line 6), as in fig3_9_panel.yaml.
kind: robot
description: "Figures 6.6/6.7: 3 m, 20 kg panel, half clamping pressure, T_dv = 0, 0.9 m move"
x_ho: 1.0
seed: 66
fidelity: dynamic
control:
  slip: {clamping_pressure: 0.5}
  camera: {delay: 0.0}
  controller: {update_rule: refresh}
panels:
  - id: fig6_6
    length: 3.0
    width: 0.515
    mass: 20.0
    patches:
      - [0.725, 0.265]
