"""The fast lane (``-m "not slow"``) runs the property tests with the "fast" hypothesis profile."""

from __future__ import annotations

import os

import pytest
from conftest import fast_lane
from hypothesis import settings


@pytest.mark.parametrize(("markexpr", "fast"), [
    ("not slow", True), ("not  slow", True), ("not slow and not figures", True),
    ("", False), ("slow", False), ("figures", False),
])
def test_fast_lane_is_the_expression_that_deselects_slow(markexpr, fast):
    assert fast_lane(markexpr) is fast


def test_the_profile_follows_the_lane(request):
    if "HYPOTHESIS_PROFILE" in os.environ:
        want = settings.get_profile(os.environ["HYPOTHESIS_PROFILE"]).max_examples
    elif fast_lane(request.config.option.markexpr or ""):
        want = 50
    else:
        want = 200
    assert settings.default.max_examples == want
