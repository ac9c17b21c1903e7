import os

import matplotlib

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")

# Hypothesis profiles: "dev" (default, quick) and "ci" (more examples).  Select with
# HYPOTHESIS_PROFILE=ci; the seeded-random-case counts follow LINESIM_TEST_CASES.
from hypothesis import settings  # noqa: E402

settings.register_profile("dev", max_examples=200, deadline=None)
settings.register_profile("ci", max_examples=1000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
