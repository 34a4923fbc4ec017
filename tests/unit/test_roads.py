"""ISO 8608 classification of measured profiles, against roads of known class and spectra built here."""

from __future__ import annotations

import json

import numpy as np
import pytest

from msrubber import DataError, InputError
from msrubber.roads import ISO8608_CLASSES, iso8608_class, iso8608_gq, random_road
from msrubber.roads.classify import classify_profile


def _profile(gd_n0, w, length=2000.0, dx=0.02, seed=0, n_band=(0.011, 2.83)):
    """A profile with one-sided PSD Gd(n0) (n / 0.1)^-w over ``n_band`` [cycles/m], by random phases (written
    here, independent of msrubber.roads.random_road)."""
    rng = np.random.default_rng(seed)
    N = int(round(length / dx))
    n = np.fft.rfftfreq(N, dx)
    band = (n >= n_band[0]) & (n <= n_band[1])
    amp = np.zeros(n.size)
    amp[band] = np.sqrt(2.0 * gd_n0 * (n[band] / 0.1) ** (-w) / (N * dx))
    z = np.fft.irfft(0.5 * N * amp * np.exp(2j * np.pi * rng.random(n.size)), N)
    return dx * np.arange(N), z


@pytest.mark.parametrize("cls", list("ABCDEFGH"))
def test_random_roads_of_every_class_are_classified(cls):
    """The project's random roads (Eq. 49, the class's geometric mean) over 2 km: the class, Gd(n0) within
    8 % and the waviness within 0.05 of 2, on two seeds."""
    for seed in (0, 1):
        r = random_road(gq_n0=iso8608_gq(cls), speed=20.0, duration=100.0, dt=1e-3, seed=seed)
        cl = classify_profile(20.0 * r.time_s, r.elevation_m)
        assert cl.road_class == cls
        assert cl.gd_n0_m3 == pytest.approx(iso8608_gq(cls), rel=0.08)
        assert cl.waviness == pytest.approx(2.0, abs=0.05)
        assert cl.band_cycles_per_m[1] == 2.83 and cl.band_cycles_per_m[0] < 0.015


@pytest.mark.parametrize("w", [1.5, 2.5, 3.0])
def test_the_free_fit_recovers_another_waviness(w):
    x, z = _profile(256e-6, w, seed=int(10 * w))
    cl = classify_profile(x, z)
    assert cl.waviness == pytest.approx(w, abs=0.08)
    assert cl.gd_n0_free_m3 == pytest.approx(256e-6, rel=0.15)


def test_the_grade_is_removed_and_irregular_sampling_is_resampled():
    x, z = _profile(1024e-6, 2.0, seed=4)
    flat = classify_profile(x, z)
    graded = classify_profile(x, z + 0.05 * x)  # a 5 % climb
    assert graded.gd_n0_m3 == pytest.approx(flat.gd_n0_m3, rel=1e-6) and graded.road_class == flat.road_class == "D"
    biased = classify_profile(x, z + 0.05 * x, detrend="none")
    assert biased.gd_n0_m3 > 1.2 * flat.gd_n0_m3  # the grade's leakage, without the detrending
    rng = np.random.default_rng(1)
    keep = np.sort(rng.choice(x.size, size=x.size // 2, replace=False))  # every other point, at random
    jittered = classify_profile(x[keep], z[keep])
    assert jittered.gd_n0_m3 == pytest.approx(flat.gd_n0_m3, rel=0.1)


def test_class_boundaries():
    """Each class from twice the previous one's geometric mean: A below 32e-6 m^3, H from 131072e-6."""
    assert iso8608_class(1e-9) == "A" and iso8608_class(31.99e-6) == "A" and iso8608_class(32e-6) == "B"
    assert iso8608_class(127.9e-6) == "B" and iso8608_class(128e-6) == "C"
    assert iso8608_class(131072e-6) == "H" and iso8608_class(1.0) == "H"
    for c, g in ISO8608_CLASSES.items():
        assert iso8608_class(g) == c


@pytest.mark.parametrize("x, z, needle", [
    (np.arange(100.0), np.zeros(100), "at least 256"),
    (np.arange(1000.0) * 0.01, np.zeros(1000), "covers none of ISO 8608's band"),
    (np.arange(1000.0), np.r_[np.zeros(999), np.nan], "not finite"),
    (np.r_[np.arange(999.0), 5.0], np.zeros(1000), "increase strictly"),
])
def test_profiles_that_cannot_be_classified(x, z, needle):
    with pytest.raises(DataError, match=needle):
        classify_profile(x, z)
    with pytest.raises(InputError, match="detrend"):
        classify_profile(np.arange(1000.0), np.zeros(1000), detrend="quadratic")


def test_road_classify_command(tmp_path):
    from tests.fuzz._cli import invoke

    x, z = _profile(4096e-6, 2.0, length=800.0, seed=7)
    (tmp_path / "d.csv").write_text("distance_m,elevation_m\n" + "".join(f"{a!r},{b + 0.03 * a!r}\n"
                                                                        for a, b in zip(x.tolist(), z.tolist())))
    (tmp_path / "t.csv").write_text("time_s,elevation_m\n" + "".join(f"{a / 20.0!r},{b!r}\n"
                                                                     for a, b in zip(x.tolist(), z.tolist())))
    code, out, err = invoke(["road", "--classify", "d.csv", "--json", "--plot", "psd.png", "--out", "psd.csv"], tmp_path)
    assert code == 0, err
    d = json.loads(out)
    assert {"gd_n0_m3", "waviness", "gd_n0_free_m3", "class", "band_cycles_per_m"} <= set(d)
    assert d["class"] == "E" and d["gd_n0_m3"] == pytest.approx(4096e-6, rel=0.1)
    assert (tmp_path / "psd.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "psd.csv").read_text().splitlines()[0] == "frequency_cycles_per_m,psd_m3"
    # a profile against time needs the speed, and then gives the same numbers
    code, out, err = invoke(["road", "--classify", "t.csv", "--json"], tmp_path)
    assert code == 2 and "needs --speed-kmh" in err
    code, out, err = invoke(["road", "--classify", "t.csv", "--speed-kmh", "72", "--json"], tmp_path)
    assert code == 0 and json.loads(out)["gd_n0_m3"] == pytest.approx(d["gd_n0_m3"], rel=1e-6)
    for args, needle in ((["--classify", "d.csv", "--seed", "3"], "--seed describes a profile to write"),
                         (["--kind", "bump", "--json", "--out", "r.csv"], "--json belongs to --classify"),
                         (["--kind", "bump"], "give --kind and --out"),
                         (["--classify", "nope.csv"], "nope.csv")):
        code, out, err = invoke(["road", *args], tmp_path)
        assert code == 2 and needle in err, (args, err)


def test_simulate_detrends_a_road_file(tmp_path):
    """``simulate --road FILE --detrend`` on a profile with a 4 % grade runs as on the same profile without
    it (the least-squares line of the random part itself is tiny), and without --detrend it does not."""
    from tests.fuzz._cli import invoke

    x, z = _profile(256e-6, 2.0, length=300.0, seed=9)
    for name, zz in (("graded.csv", z + 0.04 * x), ("flat.csv", z - np.polyval(np.polyfit(x, z, 1), x))):
        (tmp_path / name).write_text("distance_m,elevation_m\n" + "".join(f"{a!r},{b!r}\n"
                                                                          for a, b in zip(x.tolist(), zz.tolist())))
    args = ["simulate", "--strategy", "passive-off", "--speed-kmh", "72", "--duration", "3", "--json"]
    runs = {}
    for name, extra in (("graded.csv", ["--detrend"]), ("flat.csv", []), ("graded.csv", [])):
        code, out, err = invoke([*args, "--road", name, *extra], tmp_path)
        assert code == 0, err
        runs[(name, bool(extra))] = json.loads(out)["rms"]["suspension_deflection"]
    assert runs[("graded.csv", True)] == pytest.approx(runs[("flat.csv", False)], rel=1e-9)
    assert runs[("graded.csv", False)] > 1.2 * runs[("flat.csv", False)]


def test_band_limited_noise_has_its_band_and_unit_rms():
    """The inverse model's test signal: unit RMS, zero mean, and no power outside [f_low, f_high]."""
    from msrubber.signals import band_limited_noise

    x = band_limited_noise(4000, 1e-3, 5.0, 25.0, np.random.default_rng(3))
    assert np.sqrt(np.mean(x**2)) == pytest.approx(1.0, rel=1e-12) and abs(np.mean(x)) < 1e-12
    f = np.fft.rfftfreq(x.size, 1e-3)
    P = np.abs(np.fft.rfft(x)) ** 2
    outside = (f > 0) & ((f < 5.0) | (f > 25.0))
    assert np.sum(P[outside]) < 1e-20 * np.sum(P)
    assert np.sum(P[(f >= 5.0) & (f < 10.0)]) > 0.1 * np.sum(P)
