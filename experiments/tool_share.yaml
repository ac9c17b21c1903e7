# Share of throughput lost to the patching tool versus positioning (thesis 6.3: the
# patching tool, T_p = 2 s per patch, dominates the robot's cycle).  One robot line (the
# prototype plant), so the robot is the bottleneck and its cycle time sets the throughput.
# T_p -> 0.01 s removes the tool's time almost entirely; the positioning fidelity (kinematic
# trajectory time, or the dynamic 1 ms control sub-simulation with its settling) changes
# the positioning time.  experiments/README.md explains how the shares are derived.
name: tool_share
description: >-
  Prototype plant (one robot): patching time T_p = 2 s (thesis), 1 s and 0.01 s (a nearly
  instant tool), each with kinematic and dynamic positioning fidelity.
base: prototype
factors:
  grid:
    lines.0.robot.t_patch: [2.0, 1.0, 0.01]
    fidelity: [kinematic, dynamic]
replications: 3
seed: 2026
horizon: 1.0
warmup: 0.25
kpis:
  - throughput.panels_per_hour
  - throughput.patches_per_hour
  - utilisation.line.robot1.tool
  - state_shares.line.robot1.table1.position
  - state_shares.line.robot1.table2.coupled_position
baseline: t_patch=2.0, fidelity=kinematic   # the thesis robot
rank_by: throughput.panels_per_hour
