import os

import matplotlib

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")

# Hypothesis profiles: "dev" (the whole suite's default), "ci" (more examples), "fast"
# (the fast lane's default, ``-m "not slow"``: a quarter of dev's examples for the property
# tests that do not set their own count) and "reproducible" (dev's counts with the examples
# derived from each test's source, not drawn at random, and no example database: the suite's
# default where the CI variable is set, so that a continuous-integration run tests the same
# examples on every machine and a fresh clone fails exactly where a developer's run of that
# profile fails; the random search of "dev" keeps looking for new failures on developers'
# machines).  Select one with HYPOTHESIS_PROFILE; the seeded-random-case counts follow
# LINESIM_TEST_CASES.
from hypothesis import settings  # noqa: E402

settings.register_profile("dev", max_examples=200, deadline=None)
settings.register_profile("ci", max_examples=1000, deadline=None)
settings.register_profile("fast", max_examples=50, deadline=None)
settings.register_profile("reproducible", max_examples=200, deadline=None, derandomize=True,
                          database=None)
settings.load_profile(os.environ.get(
    "HYPOTHESIS_PROFILE", "reproducible" if os.environ.get("CI") else "dev"))


def fast_lane(markexpr: str) -> bool:
    """Whether a ``-m`` expression deselects the slow tests (the fast lane)."""
    return "not slow" in " ".join(markexpr.split())


def pytest_configure(config):
    if "HYPOTHESIS_PROFILE" not in os.environ and fast_lane(config.option.markexpr or ""):
        settings.load_profile("fast")
