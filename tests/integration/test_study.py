"""Study files end to end: validation with the key and line, the run against the commands it combines
(simulate, montecarlo, fit), caching by content and resuming."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from msrubber.identification import shipped_data_path
from msrubber.study import StudyError, load_study, paper_study_text, parse_study, study_template
from tests.fuzz._cli import invoke

CAR = {"type": "quarter", "name": "light-car", "body_mass": 250.0, "wheel_mass": 35.0, "tire_stiffness": 180000.0,
       "device": {"layers": 8, "parallel_stiffness": 2500.0}}


def _study_text(extra_road: str = "", random_seed: int = 3) -> str:
    return f"""
[study]
name = "mine"
seed = 0

[material]
data = "data.csv"
fit = {{ starts = 2, joint = false }}

[vehicle]
file = "car.json"

[control]
strategies = ["passive-on", "passive-off", "skyhook", "hinf", "active"]
gain = [3000.0, 1500.0]

[[roads]]
name = "bump"
kind = "bump"
speed_kmh = 72.0
duration = 1.5

[[roads]]
name = "rough"
kind = "random"
class = "C"
speed_kmh = 50.0
duration = 1.0
seed = {random_seed}
{extra_road}
"""


@pytest.fixture()
def study_dir(tmp_path):
    shutil.copy(shipped_data_path(), tmp_path / "data.csv")
    (tmp_path / "car.json").write_text(json.dumps(CAR))
    (tmp_path / "mine.toml").write_text(_study_text())
    return tmp_path


def _run(study_dir, *args):
    code, out, err = invoke(["study", "run", "mine.toml", "--out", "out", "--json", *args], study_dir)
    assert code == 0, err
    return json.loads(out)


def _stages(study_dir) -> dict:
    return {s["stage"]: s["status"] for s in json.loads((study_dir / "out" / "stages.json").read_text())}


def test_template_and_paper_study_are_valid(tmp_path):
    t = parse_study(study_template(), "template.toml")
    assert [r.kind for r in t.roads] == ["bump", "random"] and t.roads[1].realizations > 1
    p = parse_study(paper_study_text(), "paper.toml")
    assert p.gain == "paper" and p.field_range_T == (0.0, 0.83) and p.roads[1].gq == 64e-6
    code, _, err = invoke(["study", "init", "s.toml"], tmp_path)
    assert code == 0 and (tmp_path / "s.toml").read_text() == study_template()
    code, _, err = invoke(["study", "init", "s.toml", "--from", "paper"], tmp_path)
    assert code == 2 and "exists" in err  # never overwritten silently
    code, _, _ = invoke(["study", "init", "s.toml", "--from", "paper", "--overwrite"], tmp_path)
    assert code == 0 and (tmp_path / "s.toml").read_text() == paper_study_text()
    code, out, _ = invoke(["study", "check", "s.toml"], tmp_path)
    assert code == 0 and "ok" in out


def test_the_issue_example_names_key_and_line():
    text = study_template()
    lines = text.splitlines()
    # the random road's speed, wherever the template has it
    idx = [i for i, ln in enumerate(lines) if ln.startswith("speed_kmh")][1]
    lines[idx] = "speed_kmh = -60"
    with pytest.raises(StudyError) as exc:
        parse_study("\n".join(lines), "study.toml")
    assert str(exc.value).startswith(f"study.toml: roads[1].speed_kmh = -60 (line {idx + 1}): must be > 0")
    assert exc.value.key == "roads[1].speed_kmh" and exc.value.line == idx + 1


BASE = """[study]
name = "x"

[control]
strategies = ["passive-off"]

[[roads]]
name = "b"
kind = "bump"
"""

BROKEN = [
    # (change, key in the message, words in the message)
    (BASE.replace('name = "x"', 'name = "x"\nseeed = 1'), "study.seeed", "did you mean 'seed'"),
    (BASE.replace('name = "x"', 'name = "a b"'), "study.name", "letters"),
    (BASE.replace('kind = "bump"', 'kind = "bumpy"'), "roads[0].kind", "did you mean 'bump'"),
    (BASE.replace('kind = "bump"', 'kind = "bump"\nspeed_kmh = -60'), "roads[0].speed_kmh", "must be > 0"),
    (BASE.replace('kind = "bump"', 'kind = "bump"\nspeed_kmh = "fast"'), "roads[0].speed_kmh", "must be a number"),
    (BASE.replace('kind = "bump"', 'kind = "bump"\nduration = nan'), "roads[0].duration", "finite"),
    (BASE.replace('kind = "bump"', 'kind = "random"\nrealizations = 0'), "roads[0].realizations", ">= 1"),
    (BASE.replace('kind = "bump"', 'kind = "random"\nrealizations = 2.5'), "roads[0].realizations", "integer"),
    (BASE.replace('kind = "bump"', 'kind = "random"\nclass = "Z"'), "roads[0].class", "choose one of"),
    (BASE.replace('kind = "bump"', 'kind = "random"\nclass = "C"\ngq = 1e-6'), "roads[0].gq", "not both"),
    (BASE.replace('kind = "bump"', 'kind = "file"'), "roads[0]", "needs file"),
    (BASE.replace('kind = "bump"', 'kind = "file"\nfile = "nope.csv"'), "roads[0].file", "no such file"),
    (BASE.replace('kind = "bump"', 'kind = "file"\nfile = "."'), "roads[0].file", "is a folder"),
    (BASE + '\n[[roads]]\nname = "b"\nkind = "bump"\n', "roads[1].name", "another road"),
    (BASE.replace('["passive-off"]', '["passive-of"]'), "control.strategies", "did you mean 'passive-off'"),
    (BASE.replace('["passive-off"]', '["hinf", "hinf"]'), "control.strategies", "named twice"),
    (BASE.replace('["passive-off"]', '["hinf"]\ngain = "best"'), "control.gain", "choose one of"),
    (BASE.replace('["passive-off"]', '["hinf"]\nfield_range_T = [0.5, 0.2]'), "control.field_range_T", "upper > lower"),
    (BASE.replace('["passive-off"]', '["hinf"]\nfield_range_T = [0.0, 9.0]'), "control.field_range_T", "physical"),
    (BASE.replace('["passive-off"]', '["hinf"]\nhinf = { alpha = -4.0 }'), "control.hinf.alpha", ">= 0"),
    (BASE.replace('["passive-off"]', '["hinf"]\nhinf = { measure = ["speed"] }'), "control.hinf.measure",
     "measured outputs"),
    (BASE + '\n[material]\nparams = "round9"\n', "material.params", "neither a parameter-set name"),
    (BASE + '\n[material]\nparams = "wang2021-round3"\ndata = "d.csv"\n', "material.data", "not both"),
    (BASE + '\n[material.fit]\nstarts = 2\n', "material.fit", "needs material.data"),
    (BASE + '\n[material]\ndata = "d.csv"\nrecords = ["r.csv"]\n', "material.records", "not both"),
    (BASE + '\n[material]\nrecords = []\n', "material.records", "one or more file paths"),
    (BASE + '\n[material]\nrecords = ["nope.csv"]\n', "material.records", "no such file"),
    (BASE + '\n[material]\nvalidate = ["s.toml"]\n', "material.validate", "needs material.records"),
    (BASE + '\n[material]\nrecords = ["s.toml"]\n', "material.records", "missing column time_s"),
    (BASE + '\n[vehicle]\ntype = "bus"\n', "vehicle.type", "choose one of"),
    (BASE + '\n[vehicle]\nseat = [0.5, 0.1]\n', "vehicle.seat", "half or full car"),
    (BASE + '\n[actuator]\ntau_b = -1.0\n', "actuator.tau_b", ">= 0"),
    (BASE + '\n[simulation]\ndt = 0.0\n', "simulation.dt", ">= 1e-07 s"),
    (BASE.replace('[[roads]]\nname = "b"\nkind = "bump"\n', ''), "roads", "at least one"),
    (BASE + '\nspeed_kmh = \n', "", "not valid TOML"),
    (BASE.replace('kind = "bump"', 'kind = "bump"\nheight = 0.04\nheigth = 0.05'), "roads[0].heigth",
     "did you mean 'height'"),
]


@pytest.mark.parametrize("text,key,words", BROKEN, ids=[f"{i}:{b[1] or 'toml'}" for i, b in enumerate(BROKEN)])
def test_study_check_names_the_key_and_line(tmp_path, text, key, words):
    (tmp_path / "s.toml").write_text(text)
    code, out, err = invoke(["study", "check", "s.toml"], tmp_path)
    assert code == 2 and out == "", (out, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("msrubber: error: s.toml: "), err
    assert words in lines[0], lines[0]
    if key:
        assert f" {key} = " in lines[0] or f" {key}" in lines[0], lines[0]
        if key != "roads":  # a missing table has no line
            assert "(line " in lines[0], lines[0]
    code, _, err2 = invoke(["study", "run", "s.toml", "--out", "o"], tmp_path)
    assert code == 2 and err2 == err and not (tmp_path / "o").exists()


def test_study_run_equals_the_commands_it_combines(study_dir):
    res = _run(study_dir)
    out = study_dir / "out"
    for f in ("report.md", "parameters.json", "hinf.json", "results.csv", "study.toml", "stages.json",
              "roads/bump/responses.png", "roads/rough/responses.png"):
        assert (out / f).is_file(), f
    assert (out / "study.toml").read_text() == (study_dir / "mine.toml").read_text()
    assert res["report"] == str(Path("out") / "report.md")
    assert _stages(study_dir) == {"material": "ran", "hinf": "ran", "road:bump": "ran", "road:rough": "ran"}

    # the parameters come from the fit: the same as `msrubber fit` with the same options
    code, fit_out, err = invoke(["fit", "data.csv", "--out", "fit.json", "--starts", "2", "--no-joint", "--json"],
                                study_dir)
    assert code == 0, err
    fitted = json.loads((study_dir / "fit.json").read_text())
    used = json.loads((out / "parameters.json").read_text())
    for k, v in res["parameters"].items():
        assert used[k] == v == fitted[k], k
    # a given gain: its exact norm on the car's plant
    assert res["hinf"]["K"] == [3000.0, 1500.0] and res["hinf"]["gamma"] > 0

    # each bump result equals `msrubber simulate` with the same settings
    for s in ("passive-on", "passive-off", "skyhook", "hinf", "active"):
        code, sim, err = invoke(["simulate", "--vehicle", "car.json", "--params", "out/parameters.json", "--road",
                                 "bump", "--speed-kmh", "72", "--duration", "1.5", "--strategy", s, "--gain",
                                 "3000,1500", "--json"], study_dir)
        assert code == 0, err
        rms = json.loads(sim)["rms"]
        for m, v in res["results"]["bump"][s].items():
            if m in rms:
                assert v["mean"] == pytest.approx(rms[m], rel=1e-12), (s, m)
                assert v["ci95"] is None and v["n"] == 1
    # results.csv holds the same numbers
    rows = [ln.split(",") for ln in (out / "results.csv").read_text().splitlines()]
    assert rows[0] == ["road", "strategy", "metric", "mean", "ci95_low", "ci95_high", "n"]
    csv_val = {(r[0], r[1], r[2]): float(r[3]) for r in rows[1:]}
    assert csv_val[("bump", "hinf", "body_acceleration")] == res["results"]["bump"]["hinf"]["body_acceleration"]["mean"]


def test_changing_one_road_reruns_only_that_road(study_dir):
    first = _run(study_dir)
    (study_dir / "mine.toml").write_text(_study_text(random_seed=4))
    second = _run(study_dir)
    assert _stages(study_dir) == {"material": "cached", "hinf": "cached", "road:bump": "cached", "road:rough": "ran"}
    assert second["results"]["bump"] == first["results"]["bump"]
    assert second["results"]["rough"] != first["results"]["rough"]
    # nothing changed: everything from the cache, the same numbers
    third = _run(study_dir)
    assert set(_stages(study_dir).values()) == {"cached"}
    assert third["results"] == second["results"]
    # --force runs every stage again, to the same numbers
    forced = _run(study_dir, "--force")
    assert set(_stages(study_dir).values()) == {"ran"}
    assert forced["results"] == second["results"]


def test_files_edited_in_place_are_fitted_and_run_again(study_dir):
    """The cache follows the content of the files, not their names: the rheometer data and a road profile
    edited in place (same path) are fitted and run again, with new numbers."""
    t = np.arange(0.0, 0.8, 1e-3)
    prof = study_dir / "prof.csv"
    prof.write_text("time_s,elevation_m\n" + "".join(f"{x:.6f},{0.01 * np.sin(2 * np.pi * 3 * x):.9f}\n" for x in t))
    text = _study_text('\n[[roads]]\nname = "prof"\nkind = "file"\nfile = "prof.csv"\n')
    (study_dir / "mine.toml").write_text(text.replace('"hinf", "active"', '"hinf"'))
    first = _run(study_dir)
    prof.write_text("time_s,elevation_m\n" + "".join(f"{x:.6f},{0.02 * np.sin(2 * np.pi * 3 * x):.9f}\n" for x in t))
    second = _run(study_dir)
    st = _stages(study_dir)
    assert st["road:prof"] == "ran" and st["road:bump"] == "cached" and st["material"] == "cached"
    assert second["results"]["prof"] != first["results"]["prof"]
    lines = (study_dir / "data.csv").read_text().splitlines()
    first_row = next(i for i, ln in enumerate(lines) if ln and ln[0].isdigit())
    cells = lines[first_row].split(",")
    cells[3] = repr(float(cells[3]) * 1.05)  # one modulus 5 % higher
    lines[first_row] = ",".join(cells)
    (study_dir / "data.csv").write_text("\n".join(lines) + "\n")
    third = _run(study_dir)
    assert _stages(study_dir)["material"] == "ran"
    assert third["parameters"] != second["parameters"]


def test_a_changed_design_weight_designs_again(tmp_path):
    """The H-infinity stage's cache key holds its weights: a changed alpha designs again (a new gamma)."""
    text = BASE.replace('["passive-off"]', '["hinf"]\ngain = "design"').replace('kind = "bump"',
                                                                                  'kind = "bump"\nduration = 0.2')
    (tmp_path / "mine.toml").write_text(text)
    first = _run(tmp_path)
    (tmp_path / "mine.toml").write_text(text.replace('gain = "design"', 'gain = "design"\nhinf = { alpha = 6.0 }'))
    second = _run(tmp_path)
    assert _stages(tmp_path)["hinf"] == "ran"
    assert second["hinf"]["gamma"] != first["hinf"]["gamma"]


def test_a_random_road_takes_the_study_seed_by_default():
    st = parse_study(BASE.replace('name = "x"', 'name = "x"\nseed = 7').replace('kind = "bump"', 'kind = "random"'),
                     "s.toml")
    assert st.seed == 7 and st.roads[0].seed == 7
    own = parse_study(BASE.replace('name = "x"', 'name = "x"\nseed = 7').replace('kind = "bump"',
                                                                                    'kind = "random"\nseed = 3'), "s.toml")
    assert own.roads[0].seed == 3


def test_an_interrupted_road_resumes_from_its_finished_strategies(study_dir):
    first = _run(study_dir)
    cache = study_dir / "out" / ".cache"
    folder = next(p for p in cache.iterdir() if p.is_dir() and (p / "skyhook.json").is_file()
                  and json.loads((p / "skyhook.json").read_text())["steps"] == 1500)
    kept = (folder / "passive-on.json").stat().st_mtime_ns
    (folder / "skyhook.json").unlink()  # as if the run had stopped before skyhook finished
    again = _run(study_dir)
    assert _stages(study_dir)["road:bump"] == "ran" and _stages(study_dir)["road:rough"] == "cached"
    assert (folder / "passive-on.json").stat().st_mtime_ns == kept  # not run again
    assert again["results"] == first["results"]


def test_monte_carlo_road_equals_montecarlo_command(tmp_path):
    """A random road with realisations is the paired Monte Carlo of `msrubber montecarlo`."""
    (tmp_path / "s.toml").write_text("""
[control]
strategies = ["passive-off", "hinf"]
gain = "paper"

[[roads]]
name = "mc"
kind = "random"
gq = 64e-6
speed_kmh = 60.0
duration = 0.5
realizations = 3
seed = 7
""")
    code, out, err = invoke(["study", "run", "s.toml", "--out", "o", "--json", "--workers", "1"], tmp_path)
    assert code == 0, err
    res = json.loads(out)["results"]["mc"]
    code, mc, err = invoke(["montecarlo", "--strategies", "passive-off,hinf", "--realizations", "3", "--seed", "7",
                            "--duration", "0.5", "--workers", "1", "--json"], tmp_path)
    assert code == 0, err
    mc = json.loads(mc)["strategies"]
    for s in ("passive-off", "hinf"):
        for m, v in res[s].items():
            assert v["mean"] == pytest.approx(mc[s][m]["mean"], rel=1e-12)
            assert v["ci95"] == pytest.approx(mc[s][m]["ci95"], rel=1e-12) and v["n"] == 3


def test_field_range_lower_bound_is_passive_off(tmp_path):
    """passive-off holds the device's lowest field: with [0.2, 0.83] T it is a constant 0.2 T."""
    st = parse_study(BASE.replace('["passive-off"]', '["passive-off"]\nfield_range_T = [0.2, 0.83]')
                     .replace('kind = "bump"', 'kind = "bump"\nduration = 0.3'), "s.toml")
    from msrubber.study.pipeline import run_study

    res = run_study(st, tmp_path / "o")
    cols = (tmp_path / "o" / "roads" / "b" / "passive-off.csv").read_text().splitlines()
    i = cols[0].split(",").index("field_T")
    fields = np.array([float(r.split(",")[i]) for r in cols[1:]])
    assert np.all(fields == 0.2)
    assert res.results["b"]["passive-off"]["coil_energy_J"]["mean"] > 0


def test_two_file_roads_keep_their_names(tmp_path):
    """Each file road is run, reported and written under its own name (a loop over the road's file keys
    once renamed every file road "right_file", and refused a second one as a duplicate name)."""
    from msrubber.study.pipeline import run_study

    t = np.arange(0.0, 0.5, 1e-3)
    (tmp_path / "cobbles.csv").write_text("time_s,elevation_m\n" + "".join(
        f"{x:.6f},{0.01 * np.sin(2 * np.pi * 12 * x):.9f}\n" for x in t))
    (tmp_path / "ramp.csv").write_text("time_s,elevation_m\n" + "".join(f"{x:.6f},{0.02 * x:.9f}\n" for x in t))
    text = BASE.replace('name = "b"\nkind = "bump"\n', 'name = "cobbles"\nkind = "file"\nfile = "cobbles.csv"\n'
                        '\n[[roads]]\nname = "ramp"\nkind = "file"\nfile = "ramp.csv"\n')
    (tmp_path / "s.toml").write_text(text)
    st = load_study(tmp_path / "s.toml")
    assert [r.name for r in st.roads] == ["cobbles", "ramp"]
    res = run_study(st, tmp_path / "o")
    assert set(res.results) == {"cobbles", "ramp"}
    for name in ("cobbles", "ramp"):
        assert (tmp_path / "o" / "roads" / name / "passive-off.csv").is_file()
    a = res.results["cobbles"]["passive-off"]["body_acceleration"]["mean"]
    b = res.results["ramp"]["passive-off"]["body_acceleration"]["mean"]
    assert a > 10 * b > 0  # the 12 Hz cobbles shake the body, the slow ramp barely does
    rows = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert {r.split(",")[0] for r in rows[1:]} == {"cobbles", "ramp"}


def test_a_failing_run_leaves_no_report(study_dir):
    (study_dir / "bad.csv").write_text("time_s,elevation_m\n0,0\n0.1,nan\n")
    (study_dir / "mine.toml").write_text(_study_text('\n[[roads]]\nname = "f"\nkind = "file"\nfile = "bad.csv"\n'))
    code, out, err = invoke(["study", "check", "mine.toml"], study_dir)  # found before anything runs
    assert code == 2 and err.startswith('msrubber: error: mine.toml: roads[2].file = "bad.csv" (line ') and \
        "'nan' is not finite" in err, err
    assert invoke(["study", "run", "mine.toml", "--out", "out", "-q"], study_dir)[2] == err
    assert not (study_dir / "out").exists()
    # a failure while running (a gain that does not stabilise the car) leaves no report, and the finished
    # stages in the cache
    (study_dir / "mine.toml").write_text(_study_text().replace("[3000.0, 1500.0]", "[-1e6, -1e6]"))
    code, out, err = invoke(["study", "run", "mine.toml", "--out", "out", "-q"], study_dir)
    assert code == 2 and len(err.splitlines()) == 1 and "does not stabilise" in err, err
    assert not (study_dir / "out" / "report.md").exists()
    assert any(p.name.startswith("material-") for p in (study_dir / "out" / ".cache").iterdir())


def test_load_study_relative_paths(study_dir, tmp_path_factory):
    st = load_study(study_dir / "mine.toml")
    assert st.material_data == str(study_dir / "data.csv") and st.vehicle == str(study_dir / "car.json")
    assert st.fit["starts"] == 2 and st.fit["joint"] is False and st.fit["n_maxwell"] == 3


def test_tuned_constants_in_a_study(tmp_path):
    """control.constants: a single road equals the API with those constants, a Monte Carlo road equals
    the tuning's evaluation of them on the same roads, and constants that do not fit are refused."""
    from msrubber import MSRubber, get_parameter_set
    from msrubber.control.strategies import make_strategy
    from msrubber.experiments.tuning import EvaluationSetup, evaluate
    from msrubber.roads import bump_road
    from msrubber.simulation import VehicleSimulation
    from msrubber.study.pipeline import run_study

    text = """
[control]
strategies = ["passive-off", "skyhook-continuous", "lqr"]
constants = { skyhook-continuous = { c_sky = 650.0 }, lqr = { rho = 3.0 } }

[[roads]]
name = "b"
kind = "bump"
duration = 0.8

[[roads]]
name = "mc"
kind = "random"
duration = 0.5
realizations = 3
seed = 4
"""
    st = parse_study(text, "s.toml")
    assert st.constants == {"skyhook-continuous": {"c_sky": 650.0}, "lqr": {"rho": 3.0}}
    res = run_study(st, tmp_path / "o")
    api = VehicleSimulation("quarter", make_strategy("skyhook-continuous", c_sky=650.0), bump_road(duration=0.8),
                     material=MSRubber(get_parameter_set("wang2021-round3"))).run().rms
    for m, v in res.results["b"]["skyhook-continuous"].items():
        if m in api:
            assert v["mean"] == pytest.approx(api[m], rel=1e-12)
    default = VehicleSimulation("quarter", make_strategy("skyhook-continuous"), bump_road(duration=0.8)).run().rms
    assert res.results["b"]["skyhook-continuous"]["body_acceleration"]["mean"] != default["body_acceleration"]
    ev = EvaluationSetup(realizations=3, duration=0.5, seed=4)
    for s, values in (("skyhook-continuous", {"c_sky": 650.0}), ("lqr", {"rho": 3.0})):
        r = evaluate(ev, s, [values])[0]
        assert res.results["mc"][s]["body_acceleration"]["mean"] == pytest.approx(np.mean(r["body_acceleration"]),
                                                                                 rel=1e-12)
    assert "tuned constants c_sky = 650" in (tmp_path / "o" / "report.md").read_text()
    for bad, words in (('{ skyhook = { field_on_T = 0.6 } }', "not among the strategies"),
                       ('{ lqr = { c_sky = 1.0 } }', "no constant 'c_sky'"),
                       ('{ skyhook-continuous = { c_sky = -5.0 } }', "must be a number in [0, 20000]"),
                       ('{ skyhook-continuous = 3 }', "must map names to numbers")):
        with pytest.raises(StudyError, match="control.constants") as exc:
            parse_study(text.replace('{ skyhook-continuous = { c_sky = 650.0 }, lqr = { rho = 3.0 } }', bad), "s.toml")
        assert words in str(exc.value) and "(line 4)" in str(exc.value), str(exc.value)
    with pytest.raises(StudyError, match="control.hinf's alpha"):
        parse_study(text.replace('["passive-off", "skyhook-continuous", "lqr"]', '["hinf"]').replace(
            '{ skyhook-continuous = { c_sky = 650.0 }, lqr = { rho = 3.0 } }', '{ hinf = { alpha = 2.0 } }'), "s.toml")


def test_a_study_fits_its_material_to_rig_records(tmp_path):
    """[material] records: the MS-rubber model fitted to rig records (written here from MSRubber.simulate,
    the paper's round-3 material in the paper's device, coil currents at the actuator's 0.25 T/A), then
    the rest of the chain on the identified material."""
    from msrubber import MSRubber, get_parameter_set
    from msrubber.identification.records import RigRecord
    from msrubber.vehicle import WANG2021_DEVICE as dev

    truth = get_parameter_set("wang2021-round3")
    dt = 1e-3
    files = []
    for amp, f, current in ((0.004, 2.0, 0.0), (0.004, 2.0, 2.0), (0.002, 10.0, 3.0), (0.008, 1.0, 1.0)):
        t = np.arange(int(3 / f / dt) + 1) * dt
        x = amp * np.sin(2 * np.pi * f * t)
        stress, _ = MSRubber(truth).simulate(x[1:] * dev.strain_per_deflection, 0.25 * current, dt)
        name = f"r{amp}-{f}-{current}.csv"
        RigRecord(t, x, np.concatenate([[0.0], stress]) * dev.force_per_stress, np.full(t.size, current),
                  source=name).to_csv(tmp_path / name)
        files.append(name)
    (tmp_path / "s.toml").write_text(f"""
[study]
name = "rig"
[material]
records = {json.dumps(files[:3])}
validate = {json.dumps(files[3:])}
fit = {{ n_maxwell = 3, starts = 2 }}
[control]
strategies = ["passive-on"]
[[roads]]
name = "bump"
kind = "bump"
duration = 0.5
""")
    code, out, err = invoke(["study", "run", "s.toml", "--out", "out", "--json"], tmp_path)
    assert code == 0, err
    d = json.loads(out)
    for key in ("mu_e0", "tau_fmax0", "delta1"):
        assert d["parameters"][key] == pytest.approx(getattr(truth, key), rel=0.05), key
    assert "Fitted to 3 rig records" in (tmp_path / "out" / "report.md").read_text()
    assert "relative RMS force error" in (tmp_path / "out" / "fit.md").read_text()
    code, out, err = invoke(["study", "run", "s.toml", "--out", "out", "--json"], tmp_path)
    assert code == 0 and json.loads(out)["stages"][0]["status"] == "cached"
    # a record with a wrong unit is refused on the key that names it, before any work
    text = (tmp_path / files[0]).read_text()
    (tmp_path / files[0]).write_text(text.replace(",0.0\n", ",500.0\n"))
    code, out, err = invoke(["study", "check", "s.toml"], tmp_path)
    assert code == 2 and "material.records" in err and "milliamperes given as amperes" in err, err
