"""Test-wide settings: every property-based test draws the same examples in every run (hypothesis derandomised,
no example database), so that CI is reproducible; ``HYPOTHESIS_PROFILE=explore`` draws fresh random examples
for a search of one's own (a failure found there belongs in a test as an explicit case)."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))
