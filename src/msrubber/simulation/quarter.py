"""Deprecated: the paper's quarter car is the one-corner vehicle of
:class:`~msrubber.simulation.vehicle.VehicleSimulation`, and its result is
:class:`~msrubber.simulation.results.VehicleResult`. :func:`Simulation` and :data:`SimulationResult` are kept
for one release (docs/changelog) and will then be removed.

>>> from msrubber.simulation import Simulation
>>> from msrubber.roads import bump_road
>>> from msrubber.control.strategies import ConstantField
>>> res = Simulation(strategy=ConstantField(0.0), road=bump_road(duration=0.5)).run()
>>> sorted(res.rms)[:3]
['body_acceleration', 'dynamic_tire_load', 'suspension_deflection']
"""

from __future__ import annotations

import dataclasses

from ..control.strategies import ActiveForce, Strategy
from ..inverse.solver import InverseOptions
from ..materials.model import MSRubber
from ..roads import RoadProfile
from ..vehicle import WANG2021_DEVICE, WANG2021_QUARTER_CAR, MSRubberDevice, QuarterCarParameters
from ..vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from ..vehicle.model import quarter_vehicle
from .options import IntegratorOptions
from .results import VehicleResult
from .vehicle import VehicleSimulation

__all__ = ["Simulation", "SimulationResult"]

#: deprecated alias of :class:`~msrubber.simulation.results.VehicleResult` (one release)
SimulationResult = VehicleResult


def Simulation(strategy: Strategy | str, road: RoadProfile | None = None, material: MSRubber | None = None,
               car: QuarterCarParameters = WANG2021_QUARTER_CAR, device: MSRubberDevice = WANG2021_DEVICE,
               inverse_method: str = "robust", inverse_options: InverseOptions | None = None,
               integrator: IntegratorOptions | None = None,
               actuator: FieldActuator = IDEAL_ACTUATOR) -> VehicleSimulation:
    """Deprecated (one release): ``VehicleSimulation(quarter_vehicle(car, device), strategy, road, ...)``.

    ``car`` gives the masses and the tire stiffness [kg, N/m]; under :class:`ActiveForce` its ``c_s``
    [N s/m] is the suspension's damper, as it was in the quarter-car front end that this replaces.
    """
    if isinstance(strategy, ActiveForce):
        device = dataclasses.replace(device, damping=float(car.c_s))
    model = quarter_vehicle(car.m_s, car.m_t, car.k_t, device, source=car.source)
    return VehicleSimulation(model, strategy, road, material=material, inverse_method=inverse_method,
                             inverse_options=inverse_options or InverseOptions(),
                             integrator=integrator or IntegratorOptions(), actuator=actuator)
