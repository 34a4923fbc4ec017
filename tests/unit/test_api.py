"""The public result objects share one interface: ``to_dict()`` (the command's ``--json``) and a text
``summary()`` for the terminal (``summary_text()`` for Monte Carlo, whose ``summary`` is its statistics)."""

import pytest

from msrubber.control.hinf import HinfDesign
from msrubber.experiments.montecarlo import MonteCarloResult, SweepResult
from msrubber.experiments.explore import ExploreResult
from msrubber.experiments.tuning import TuneResult
from msrubber.identification.fit import FitResult
from msrubber.inverse.validation import InverseCheck
from msrubber.simulation import SimulationResult
from msrubber.study.pipeline import StudyResult
from msrubber.simulation.vehicle import VehicleResult


@pytest.mark.parametrize("cls", [SimulationResult, VehicleResult, HinfDesign, FitResult, InverseCheck, SweepResult,
                                 TuneResult, ExploreResult, StudyResult, MonteCarloResult])
def test_result_objects_have_to_dict_and_a_summary(cls):
    assert callable(getattr(cls, "to_dict", None)), cls
    text = getattr(cls, "summary_text" if cls is MonteCarloResult else "summary", None)
    assert callable(text), cls


def test_summary_of_a_run_names_its_numbers():
    from msrubber.control.strategies import make_strategy
    from msrubber.roads import bump_road
    from msrubber.simulation import VehicleSimulation

    r = VehicleSimulation("quarter", make_strategy("passive-off"), bump_road(duration=0.5)).run()
    text = r.summary()
    assert f"{r.rms['body_acceleration']:.5g}" in text and "passive-off on bump" in text
