# How many patching lines does the envisaged plant need to keep up with its scanner?
# The scanner takes one panel every 5 s (0.2 Hz, thesis 3): 720 panels/h.  The plant keeps
# up when its throughput reaches that rate and the scanner is no longer blocked by a full
# buffer.  Each line is robot (top) - turner - robot (bottom), thesis 2.3.
name: lines_needed
description: >-
  Envisaged plant (thesis 2.3) with 1 to 10 identical lines of robot - turner - robot;
  throughput against the scanner's 720 panels/h, and how often the scanner waits for
  buffer space.
base: envisaged
factors:
  grid:
    lines.0.count: [1, 2, 3, 4, 6, 7, 8, 10]
replications: 3
seed: 2026
horizon: 1.0        # h per run (the plant is in steady state after the warm-up)
warmup: 0.25        # h: the buffer fills and every line has a panel
kpis:
  - throughput.panels_per_hour
  - lead_time.mean
  - blocking.scanner
  - buffer.mean
baseline: count=3   # the thesis's envisaged plant
rank_by: throughput.panels_per_hour
