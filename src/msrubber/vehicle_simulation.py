"""Deprecated alias of :mod:`msrubber.simulation.vehicle` (kept for one release; import from there)."""
from .simulation.vehicle import *  # noqa: F401,F403
from .simulation.vehicle import __all__  # noqa: F401
