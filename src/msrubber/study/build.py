"""Deprecated alias of :mod:`msrubber.scenario` (kept for one release; import from there)."""
from ..scenario import *  # noqa: F401,F403
from ..scenario import __all__  # noqa: F401
