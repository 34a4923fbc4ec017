"""The report's verdicts and the identification's staging, against hand-built inputs: a record length
that explains one row of Table 1 but not the others explains none; round 3 frees the friction only under
the refit staging."""

from __future__ import annotations

import types
import warnings

import pytest

from msrubber.control.strategies import PAPER_STRATEGIES
from msrubber.identification import fit_msrubber_least_squares, read_modulus_csv, shipped_data_path
from msrubber.paper import reference as ref
from msrubber.paper.checks import deviation_rows
from msrubber.simulation import METRICS


def _tables(value):
    return {road: {s: {m: value for m in METRICS} for s in PAPER_STRATEGIES} for road in ("bump", "random")}


def _design():
    import numpy as np

    K = np.array([ref.HINF["K"]])
    return types.SimpleNamespace(K=K, lmi_K=K, gamma=ref.HINF["gamma"])


def test_a_record_length_explains_table1_only_if_it_fits_every_row():
    paper = _tables(1.0)
    ours = _tables(1.0)
    ours["bump"]["hinf"]["body_acceleration"] = 2.0  # one deviating row (ratio 2)
    # a record length that matches the deviating row but moves another row out of the band
    partial = _tables(1.0)
    partial["bump"]["hinf"]["body_acceleration"] = 1.1
    partial["bump"]["skyhook"]["tire_deflection"] = 1.6
    rows = deviation_rows(ours, paper, {"bump record 3 s": partial}, {}, _design(), ref.HINF["gamma"])
    row = next(r for r in rows if r["road"] == "bump" and r["strategy"] == "hinf" and r["metric"] == "body_acceleration")
    assert "bump record 3 s" in row["hypothesis"]
    assert not row["explanation"].startswith("explained by bump record"), row["explanation"]
    assert "not explained" in row["explanation"]
    # a record length that fits every row explains it
    whole = _tables(1.0)
    whole["bump"]["hinf"]["body_acceleration"] = 1.1
    rows = deviation_rows(ours, paper, {"bump record 3 s": whole}, {}, _design(), ref.HINF["gamma"])
    row = next(r for r in rows if r["road"] == "bump" and r["strategy"] == "hinf" and r["metric"] == "body_acceleration")
    assert row["explanation"].startswith("explained by bump record 3 s")
    # rows within 25 % are not explained at all
    assert all(r["explanation"] == "" for r in rows if r["table"] == "Table 2")


@pytest.mark.parametrize("staging, friction_free", [("paper", False), ("refit", True)])
def test_round3_frees_the_friction_only_under_the_refit_staging(staging, friction_free):
    data = read_modulus_csv(shipped_data_path())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_msrubber_least_squares(data, 3, starts=2, seed=0, joint=False, staging=staging)
    free3 = set(res.rounds["round3"].free)
    assert {"B_s", "delta1", "delta2", "delta3"} <= free3
    assert ({"tau_fmax0", "gamma_half0"} <= free3) == friction_free
    assert not ({"tau_fmax0", "gamma_half0"} & free3) or friction_free
    final = res.parameters.to_dict()
    for k in ("tau_fmax0", "gamma_half0"):
        # the value of the last earlier round that fitted it
        before = next(r.free[k] for name, r in reversed(list(res.rounds.items()))
                      if name not in ("round3", "joint") and k in r.free)
        assert (final[k] != before) == friction_free, k
