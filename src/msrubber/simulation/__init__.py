"""Simulation: the one engine (:mod:`.engine`), the law table (:mod:`msrubber.control.laws`), the metrics (:mod:`.metrics`)
and the front ends (:class:`Simulation` for the paper's quarter car with a strategy object,
:class:`VehicleSimulation` for any vehicle with named laws). Both build the engine's arguments through
:func:`~msrubber.simulation.vehicle.engine_arguments`.

An example is in :mod:`.quarter`'s docstring.
"""

from ..control.laws import LAWS, Law, LawConstants, LawSpec, register_law
from .options import IntegratorOptions
from .quarter import METRICS, TIME_SERIES_COLUMNS, Simulation, SimulationResult, rms_of
from .vehicle import VehicleResult, VehicleSimulation

__all__ = ["IntegratorOptions", "Simulation", "SimulationResult", "TIME_SERIES_COLUMNS", "METRICS", "rms_of",
           "VehicleSimulation", "VehicleResult", "LAWS", "Law", "LawSpec", "LawConstants", "register_law"]
