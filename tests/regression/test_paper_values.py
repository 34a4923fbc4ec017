"""The cited parameter sets against the paper's numbers as transcribed in ``tests/data/
wang2021_reference_values.json`` (a copy of the project's shared transcription of Wang et al. 2021, kept
here so that the tests and the mutation check's copy of them do not read outside the checkout). Exact
equality: the parameter sets are the paper's printed digits."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from msrubber.parameter_sets import get_parameter_set, wang2021
from msrubber.vehicle import WANG2021_QUARTER_CAR
from msrubber.vehicle.device import EQ30_MODULUS, WANG2021_DEVICE

REF = json.loads((Path(__file__).resolve().parents[1] / "data" / "wang2021_reference_values.json").read_text())


def test_round_parameter_sets_are_the_papers_digits():
    r1 = get_parameter_set("wang2021-round1").to_dict()
    for k, v in REF["round1_fractional_zero_field"].items():
        assert r1[k] == v, k
    r2 = get_parameter_set("wang2021-round2").to_dict()
    r3 = get_parameter_set("wang2021-round3").to_dict()
    for k, v in REF["round2_maxwell_zero_field"].items():
        if k != "relative_error_percent":
            assert r2[k] == v and r3[k] == v, k
    for k, v in REF["round3_magnetic"].items():
        if k != "relative_error_percent":
            assert r3[k] == v, k
    assert wang2021.RELATIVE_ERROR_PERCENT == {"round2": REF["round2_maxwell_zero_field"]["relative_error_percent"],
                                               "round3": REF["round3_magnetic"]["relative_error_percent"]}


def test_car_device_design_and_roads_are_the_papers():
    q = REF["quarter_car"]
    car = WANG2021_QUARTER_CAR
    assert (car.m_s, car.m_t, car.k_t) == (q["m_s"], q["m_t"], q["k_t"])
    dev, d = WANG2021_DEVICE, REF["ms_rubber_suspension"]
    assert (dev.layers, dev.layer_thickness, dev.layer_area, dev.parallel_stiffness) == (
        d["layers"], d["layer_thickness_m"], d["layer_area_m2"], d["parallel_linear_spring_N_per_m"])
    assert EQ30_MODULUS == d["shear_modulus_for_initial_stiffness_Pa"]
    # Eq. (30): the rubber's linear stiffness plus the parallel spring is the paper's initial stiffness
    assert dev.linear_stiffness(EQ30_MODULUS) + dev.parallel_stiffness == pytest.approx(d["initial_stiffness_N_per_m"])
    assert wang2021.FIELD_RANGE_T == (d["B_off_T"], d["B_on_T"])
    h = REF["hinf"]
    assert (wang2021.HINF_ALPHA, wang2021.HINF_BETA, wang2021.HINF_GAMMA) == (h["alpha"], h["beta"], h["gamma"])
    assert list(wang2021.HINF_K) == h["K"]
    b, r = REF["bump"], REF["random_road"]
    assert (wang2021.BUMP["height"], wang2021.BUMP["length"], wang2021.BUMP["speed_kmh"] / 3.6) == (
        b["H_m"], b["L_m"], b["v_m_per_s"])
    assert (wang2021.RANDOM_ROAD["gq"], wang2021.RANDOM_ROAD["speed_kmh"], wang2021.RANDOM_ROAD["duration"]) == (
        r["Gq_n0_m3"], r["v_km_per_h"], r["duration_s"])
    assert wang2021.TIME_STEP == 1.0 / r["sampling_Hz"]
