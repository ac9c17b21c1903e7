# Path planning method (thesis 3.2: left-to-right, nearest neighbour, Ant Colony, Local
# Search Receding Horizon) versus throughput, on one robot line (the prototype plant), where
# the robot's positioning time is part of the bottleneck's cycle.
name: path_method
description: >-
  Prototype plant (one robot): the patch sequence planned by l2r, nn, aco or lsrh (3.2).
base: prototype
factors:
  grid:
    optimizer.path.method: [l2r, nn, aco, lsrh]
replications: 3
seed: 2026
horizon: 1.0
warmup: 0.25
kpis:
  - throughput.panels_per_hour
  - throughput.patches_per_hour
  - lead_time.mean
  - state_shares.line.robot1.table1.position
baseline: method=l2r
rank_by: throughput.panels_per_hour
