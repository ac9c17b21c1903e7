# Buffer storage capacity and scheduling policy (thesis 2.3: "the buffer storage provides
# the possibility for panel scheduling to maximize capacity utilization of the robots")
# versus throughput and lead time, on the envisaged plant of three lines.
name: buffer_policy
description: >-
  Envisaged plant (3 lines): buffer capacity 5 / 20 / 40 panels crossed with the scheduling
  policies fifo, spt (shortest predicted processing time first), least_loaded and balance.
base: envisaged
factors:
  grid:
    buffer.capacity: [5, 20, 40]
    buffer.policy: [fifo, spt, least_loaded, balance]
replications: 3
seed: 2026
horizon: 1.0
warmup: 0.25
kpis:
  - throughput.panels_per_hour
  - lead_time.mean
  - lead_time.p90
  - buffer.mean
baseline: capacity=40, policy=balance   # the shipped envisaged layout
rank_by: throughput.panels_per_hour
