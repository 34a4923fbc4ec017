"""The law table (msrubber.control.laws): one definition of every strategy, read by every front end.

A law registered in the table runs through ``simulate`` and ``montecarlo`` on the quarter and the half
car without any other change (the architecture guide's worked example); its results follow from its
definition, checked against the built-in laws it is made of.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from msrubber.cli import cli
from msrubber.control.laws import LAWS, Law, LawSpec, law, register_law, unregister_law
from msrubber.control.strategies import ALL_STRATEGIES, make_strategy
from msrubber.exceptions import ParameterError
from msrubber.roads import bump_road
from msrubber.simulation import VehicleSimulation


@pytest.fixture
def mid_field():
    """A passive mount at the middle of the field range, and a continuous skyhook at half the damping."""
    specs = [LawSpec("mid-field", Law.CONSTANT_FIELD, "the field held at the middle of its range",
                     field=lambda c: 0.5 * (c.B_lower + c.B_upper)),
             LawSpec("half-skyhook", Law.SEMI_ACTIVE_FORCE, "continuous skyhook at half of c_sky",
                     measure=("body-velocity",), gain=lambda c: (0.5 * c.c_sky,), constants=("c_sky",))]
    for spec in specs:
        register_law(spec)
    yield specs
    for spec in specs:
        unregister_law(spec.name)


def _run(*args):
    r = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    assert r.exit_code == 0, r.output
    return r.output


def test_a_registered_law_runs_through_simulate_and_montecarlo(mid_field, tmp_path):
    assert "mid-field" in ALL_STRATEGIES
    out = tmp_path / "series.csv"
    d = json.loads(_run("simulate", "--strategy", "mid-field", "--duration", "1.0", "--out", str(out), "--json"))
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert {float(r["field_T"]) for r in rows} == {0.415}  # (0 + 0.83) / 2, held from the start
    # the quarter car with that law equals a constant field of 0.415 T given as a strategy object
    ref = VehicleSimulation("quarter", make_strategy("passive-on", passive_field=0.415), bump_road(duration=1.0)).run()
    assert d["rms"]["body_acceleration"] == pytest.approx(ref.rms["body_acceleration"], rel=1e-12)
    for vehicle in ("quarter", "half"):
        mc = json.loads(_run("montecarlo", "--vehicle", vehicle, "--strategies", "mid-field,half-skyhook,passive-off",
                             "--realizations", "2", "--duration", "0.5", "--workers", "1", "--json", "--quiet"))
        assert {"mid-field", "half-skyhook"} <= set(json.dumps(mc).split('"'))


def test_a_registered_desired_force_law_is_its_gain(mid_field):
    """half-skyhook is skyhook-continuous at c_sky / 2, on the quarter car and on every corner of the half car."""
    road = bump_road(duration=1.0)
    a = VehicleSimulation("half", "half-skyhook", road, c_sky=3000.0).run()
    b = VehicleSimulation("half", "skyhook-continuous", road, c_sky=1500.0).run()
    np.testing.assert_array_equal(a.field_T, b.field_T)
    q = VehicleSimulation("quarter", make_strategy("half-skyhook", c_sky=3000.0), road).run()
    r = VehicleSimulation("quarter", make_strategy("skyhook-continuous", c_sky=1500.0), road).run()
    np.testing.assert_array_equal(q.field_T, r.field_T)
    assert np.ptp(q.field_T) > 0.1  # the law does switch the field


def test_a_registered_law_on_the_hinf_gain_gets_the_gain_option():
    """A law marked ``hinf_gain`` reads ``--gain`` like hinf does (no front end names hinf or active): the
    H-infinity force at half the gain is hinf with the halved gain given as numbers."""
    register_law(LawSpec("half-hinf", Law.SEMI_ACTIVE_FORCE, "hinf at half its gain",
                         measure=("tire-deflection", "body-velocity"),
                         gain=lambda c: tuple(0.5 * np.asarray(c.gain, dtype=float)), hinf_gain=True))
    try:
        a = json.loads(_run("simulate", "--strategy", "half-hinf", "--gain", "4000,3000", "--duration", "1.0",
                            "--json"))
        b = json.loads(_run("simulate", "--strategy", "hinf", "--gain", "2000,1500", "--duration", "1.0", "--json"))
        assert a["K"] == [4000.0, 3000.0]
        assert a["rms"] == b["rms"]
    finally:
        unregister_law("half-hinf")


def test_the_table_refuses_what_it_cannot_run():
    with pytest.raises(ParameterError, match="exists"):
        register_law(LawSpec("hinf", Law.CONSTANT_FIELD, "x", field=lambda c: 0.0))
    with pytest.raises(ParameterError, match="unknown measured output"):
        LawSpec("bad", Law.SEMI_ACTIVE_FORCE, "x", measure=("body-speed",), gain=lambda c: (1.0,))
    with pytest.raises(ParameterError, match="needs field"):
        LawSpec("bad", Law.CONSTANT_FIELD, "x")
    with pytest.raises(ParameterError, match="needs measure and gain"):
        LawSpec("bad", Law.SEMI_ACTIVE_FORCE, "x")
    with pytest.raises(ParameterError, match="lower-case"):
        LawSpec("Bad Name", Law.CONSTANT_FIELD, "x", field=lambda c: 0.0)
    with pytest.raises(ParameterError, match="built-in"):
        unregister_law("skyhook")
    with pytest.raises(ParameterError, match="unknown strategy 'nope'"):
        law("nope")
    register_law(LawSpec("nan-field", Law.CONSTANT_FIELD, "x", field=lambda c: float("nan")))
    try:
        with pytest.raises(ParameterError, match="not finite"):
            VehicleSimulation("quarter", "nan-field", bump_road(duration=0.1)).run()
    finally:
        unregister_law("nan-field")
    assert "nan-field" not in ALL_STRATEGIES


def test_the_built_in_laws_are_the_papers_five_and_four_more():
    assert list(LAWS)[:5] == ["passive-on", "passive-off", "skyhook", "hinf", "active"]
    assert [k for k, v in LAWS.items() if v.paper] == list(LAWS)[:5]
    assert {k for k, v in LAWS.items() if v.whole_vehicle} == {"active", "lqr"}
    assert LAWS["groundhook"].corner_gain(type("C", (), {"c_ground": 1500.0})()).tolist() == [-1500.0]
