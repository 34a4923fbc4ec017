"""Test-rig records: the importer on real measured files (tests/data/mr-damper-utfsm, with their
provenance), the format's round trip, and every hostile record refused with one line naming the value."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from msrubber import DataError
from msrubber.identification.records import import_utfsm, read_record_csv

RAW = Path(__file__).resolve().parents[1] / "data" / "mr-damper-utfsm"


def test_the_measured_records_import_in_si_units():
    """2 mm at 5 Hz at 0 A and 1 A (PROVENANCE.md: it reaches only +-1.62 mm): displacement in metres, the
    force in newtons, the current from the file name, 449-451 samples at 0.005 s; the yield force grows
    with the current."""
    r0, r1 = import_utfsm(RAW / "2mm5Hz0A.txt"), import_utfsm(RAW / "2mm5Hz1A.txt")
    for r in (r0, r1):
        assert r.dt == pytest.approx(0.005, rel=1e-6) and 440 < r.time_s.size < 460
        assert r.time_s[0] == 0.0 and np.max(np.abs(r.motion)) == pytest.approx(1.62e-3, rel=0.01)
        assert r.motion_kind == "displacement_m" and r.load_kind == "force_N" and r.excitation_kind == "current_A"
        assert r.switches == 0
    assert np.all(r0.excitation == 0.0) and np.all(r1.excitation == 1.0)
    assert 180 < np.max(np.abs(r0.load)) < 260 and 1300 < np.max(np.abs(r1.load)) < 1450
    # the first raw line, by hand: 0 s, x mm, force N
    first = (RAW / "2mm5Hz0A.txt").read_text().split("\n")[0].split()
    assert r0.motion[0] == pytest.approx(float(first[1]) * 1e-3, rel=1e-12) and r0.load[0] == float(first[3])
    assert import_utfsm(RAW / "2mm5Hz0A.txt", current_A=0.3).excitation[0] == 0.3


def test_round_trip_through_the_records_format(tmp_path):
    r = import_utfsm(RAW / "2mm5Hz1A.txt")
    r.to_csv(tmp_path / "r.csv")
    back = read_record_csv(tmp_path / "r.csv")
    for a, b in ((r.time_s, back.time_s), (r.motion, back.motion), (r.load, back.load), (r.excitation, back.excitation)):
        np.testing.assert_array_equal(a, b)


GOOD = ["time_s,displacement_m,force_N,current_A"] + [f"{k * 0.001!r},{0.01 * np.sin(k / 5):.6g},"
                                                     f"{100 * np.cos(k / 5):.6g},{0.5 if k < 20 else 1.0}"
                                                     for k in range(40)]


def _text(lines):
    return "\n".join(lines) + "\n"


def _swap(i, j):
    lines = list(GOOD)
    lines[i], lines[j] = lines[j], lines[i]
    return lines


@pytest.mark.parametrize("lines, needle", [
    (_swap(5, 6), "time_s must increase strictly; data row 6 has 0.004 after 0.005"),
    ([GOOD[0]] + [ln.split(",")[0] + ",nan," + ",".join(ln.split(",")[2:]) if k == 3 else ln
                  for k, ln in enumerate(GOOD[1:])], "column displacement_m: 'nan' is not finite"),
    ([GOOD[0]] + [ln.rsplit(",", 1)[0] + ",high" if k == 7 else ln for k, ln in enumerate(GOOD[1:])],
     "column current_A: 'high' is not a number"),
    ([GOOD[0]] + [f"{k * 0.001!r},{10 * np.sin(k / 5) + 1:.6g},1.0,0" for k in range(40)],
     "column displacement_m reaches"),
    (GOOD[:2], "1 samples; a record needs at least 16"),
    ([GOOD[0]] + [f"{k * 0.001!r},{0.01 * np.sin(k / 5):.6g},{1e-4 * np.cos(k / 5):.6g},0" for k in range(40)],
     "kilonewtons given as newtons"),
    (["time_s,displacement_m,strain,force_N,current_A"] + [ln + ",0" for ln in GOOD[1:]], "exactly one of the columns"),
    (["time_s,displacement_m,current_A"] + GOOD[1:], "exactly one of the columns force_N or stress_Pa"),
    ([GOOD[0]] + [f"{(k * 0.001 if k < 20 else k * 0.0012)!r},{0.01 * np.sin(k / 5):.6g},1,0" for k in range(40)],
     "is not uniform"),
    ([GOOD[0]] + [f"{k * 0.001!r},{0.01 * np.sin(k / 5):.6g},1,-0.5" for k in range(40)], "it must be >= 0"),
    ([GOOD[0]] + [f"{k * 0.001!r},{0.01 * np.sin(k / 5):.6g},1,500" for k in range(40)], "milliamperes given as amperes"),
])
def test_hostile_records_are_refused_with_the_value(tmp_path, lines, needle):
    from tests.fuzz._cli import invoke

    (tmp_path / "r.csv").write_text(_text(lines))
    with pytest.raises(DataError) as exc:
        read_record_csv(tmp_path / "r.csv")
    assert needle in str(exc.value), str(exc.value)
    code, out, err = invoke(["records", "check", "r.csv"], tmp_path)
    assert code == 2 and len(err.splitlines()) == 1 and needle in err
    code, out, err = invoke(["fit-records", "r.csv", "--units", "force", "--out", "p.json"], tmp_path)
    assert code == 2 and len(err.splitlines()) == 1 and needle in err
    assert not (tmp_path / "p.json").exists()


def test_a_record_beyond_the_work_limit_is_refused(tmp_path, monkeypatch):
    import msrubber.identification.records as rec

    monkeypatch.setattr(rec, "MAX_RECORD_STEPS", 30)
    (tmp_path / "r.csv").write_text(_text(GOOD))
    with pytest.raises(DataError, match="more than the limit of 30"):
        read_record_csv(tmp_path / "r.csv")


def test_a_good_record_switches_its_current(tmp_path):
    (tmp_path / "r.csv").write_text("# a comment\n" + _text(GOOD))
    r = read_record_csv(tmp_path / "r.csv")
    assert r.switches == 1 and r.to_dict()["levels"] == [0.5, 1.0]


def test_records_import_writes_all_or_nothing(tmp_path):
    from tests.fuzz._cli import invoke

    code, out, err = invoke(["records", "import", str(RAW / "2mm5Hz0A.txt"), str(RAW / "2mm5Hz1A.txt"), "--out-dir",
                             "recs", "--json"], tmp_path)
    assert code == 0, err
    d = json.loads(out)["records"]
    assert [Path(x["file"]).name for x in d] == ["2mm5Hz0A.csv", "2mm5Hz1A.csv"] and d[1]["levels"] == [1.0]
    assert read_record_csv(tmp_path / "recs" / "2mm5Hz1A.csv").load[0] == import_utfsm(RAW / "2mm5Hz1A.txt").load[0]
    (tmp_path / "bad.txt").write_text("0 1 2\n")
    code, out, err = invoke(["records", "import", str(RAW / "2mm5Hz0A.txt"), "bad.txt", "--current-a", "0.5",
                             "--out-dir", "other"], tmp_path)
    assert code == 2 and "bad.txt, line 1: 3 columns" in err and not (tmp_path / "other").exists()
    code, out, err = invoke(["records", "import", "noname.txt", "--out-dir", "x"], tmp_path)
    assert code == 2 and "noname.txt" in err
