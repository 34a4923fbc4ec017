"""The one builder (msrubber.scenario): a frozen description of a run and the one function that builds it."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

from msrubber.cli import cli
from msrubber.control.strategies import make_strategy
from msrubber.materials import MSRubber
from msrubber.parameter_sets import get_parameter_set
from msrubber.roads import bump_road
from msrubber.scenario import ControlSetup, Scenario, build, build_simulation
from msrubber.simulation import VehicleSimulation
from msrubber.vehicle.actuator import FieldActuator

MATERIAL = MSRubber(get_parameter_set("wang2021-round3"))


def test_a_scenario_is_frozen():
    sc = Scenario("hinf", MATERIAL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.strategy = "skyhook"
    assert sc.quarter and not Scenario("hinf", MATERIAL, "half").quarter


def test_the_cli_simulates_the_scenario_that_it_describes():
    """``msrubber simulate`` (quarter car, a lag, a given gain) gives the numbers of ``build`` of the same
    scenario, and those of the vehicle front end with the same strategy object."""
    road = bump_road(duration=1.0)
    control = ControlSetup(K=(8000.0, 2500.0), actuator=FieldActuator(tau_B=0.01))
    res = build(Scenario("hinf", MATERIAL, control=control, road=road)).run()
    r = CliRunner().invoke(cli, ["simulate", "--strategy", "hinf", "--gain", "8000,2500", "--tau-b", "0.01",
                                 "--duration", "1.0", "--json"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["rms"] == res.rms
    direct = VehicleSimulation("quarter", make_strategy("hinf", K=(8000.0, 2500.0)), road, material=MATERIAL,
                               actuator=FieldActuator(tau_B=0.01)).run()
    assert np.array_equal(direct.q, res.q)


def test_the_keyword_form_is_the_scenario():
    road = bump_road(duration=0.5)
    a = build_simulation("skyhook", road, material=MATERIAL, vehicle="half", speed=20.0).run()
    b = build(Scenario("skyhook", MATERIAL, "half", speed=20.0, road=road)).run()
    assert np.array_equal(a.q, b.q) and a.strategy == b.strategy == "skyhook"


def test_per_device_strategies_need_a_vehicle_with_several_devices():
    from msrubber.exceptions import InputError

    with pytest.raises(InputError, match="per-device strategies need a half or full car"):
        build(Scenario("hinf", MATERIAL, control=ControlSetup(device_strategies={"rear": "passive-off"})))
