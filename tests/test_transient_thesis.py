"""--thesis reproduces Tables 5.10/5.11 (Sim1-M2) and the A1 listing; the k = 2 claim in both modes."""
import json
from pathlib import Path

import numpy as np
import pytest

from taperarm.model.poses import CASE_NAMES
from taperarm.thesis.published import modal_f1, table_5_10, table_5_11
from taperarm.transient.simulation import residual_table, simulate

DATA = json.loads((Path(__file__).parent / "data" / "transient_tables.json").read_text())


@pytest.fixture(scope="module")
def thesis_tables():
    return {m: residual_table("sy1", model=m, thesis=True) for m in ("exact", "stepped")}


@pytest.fixture(scope="module")
def default_tables():
    return {m: residual_table("sy1", model=m) for m in ("exact", "stepped")}


def test_table_5_10_sim1_m2(thesis_tables):
    for case in CASE_NAMES:
        published = table_5_10()[case]["Sim1_M2"]
        assert np.abs(np.array(thesis_tables["exact"][case]) - published).max() <= 0.00015, case


def test_table_5_11_fr_tm2():
    got = [simulate("sy1", "exact", "FR", k, thesis=True, tm=2.0).rms_residual for k in (1, 2, 3, 4)]
    assert np.abs(np.array(got) - table_5_11()["FR"]["Sim1_M2"]).max() <= 0.00015


def test_a1_listing_literal(thesis_tables):
    for case in CASE_NAMES:
        got, want = np.array(thesis_tables["stepped"][case]), np.array(DATA["a1_listing_literal"][case])
        assert np.all(np.abs(got[[0, 2]] - want[[0, 2]]) <= 0.005 * want[[0, 2]]), case
        assert np.all(np.abs(got[[1, 3]] - want[[1, 3]]) <= 0.005), case


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_claim_k2_below_a_fifth_of_k1(mode, thesis_tables, default_tables):
    tables = thesis_tables if mode == "thesis" else default_tables
    for model, table in tables.items():
        for case, row in table.items():
            assert row[1] < 0.2 * row[0], (model, case, row)


def test_default_mode_uses_modal_f1():
    from taperarm.model.arm import build_model
    from taperarm.modal.analysis import first_natural_frequency

    r = simulate("sy1", "exact", "FS", 1, tres=0.5)
    arm = build_model("sy1", "exact")
    assert r.f1_target_hz == pytest.approx(first_natural_frequency(arm, np.pi / 4, np.pi / 2), rel=1e-12)
    assert r.f1_target_hz != pytest.approx(modal_f1("sy1")["M2"]["S"], rel=1e-3)  # not the thesis's typed value
