"""The per-side optimisation stack: sanity check (3.1.4), patch placement (3.1), path
planning (3.2) and the processing program."""
