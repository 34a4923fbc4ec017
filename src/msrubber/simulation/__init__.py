"""Simulation: the one engine (:mod:`.engine`), the law table (:mod:`msrubber.control.laws`), the metrics
(:mod:`.metrics`), the one front end (:class:`VehicleSimulation`, for every vehicle, the paper's quarter car
included) and the one result type (:class:`VehicleResult`). ``Simulation`` and ``SimulationResult`` are
deprecated aliases kept for one release (:mod:`.quarter`).

An example is in :mod:`.vehicle`'s docstring.
"""

from ..control.laws import LAWS, Law, LawConstants, LawSpec, register_law
from .options import IntegratorOptions
from .quarter import Simulation, SimulationResult
from .results import METRICS, TIME_SERIES_COLUMNS, VehicleResult, rms_of
from .vehicle import VehicleSimulation

__all__ = ["IntegratorOptions", "Simulation", "SimulationResult", "TIME_SERIES_COLUMNS", "METRICS", "rms_of",
           "VehicleSimulation", "VehicleResult", "LAWS", "Law", "LawSpec", "LawConstants", "register_law"]
