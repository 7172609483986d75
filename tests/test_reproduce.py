"""``taperarm reproduce``: one run of the whole report (without the optimal-profile section, which has its own
tests in test_report_optimal.py), its tables against the library and the thesis, atomic output, the errata what-if."""
import csv
import json
import math
import time

import numpy as np
import pytest

from taperarm import build_model, load_system
from taperarm.cli import main
from taperarm.core.data import data_file
from taperarm.study.errata import derived_entries, printed_entries, with_printed_mass
from taperarm.modal.analysis import first_natural_frequency, natural_frequencies
from taperarm.model.poses import THESIS_POSES_DEG
from taperarm.thesis.published import modal_f1, table_5_10



@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "reproduce"
    out.mkdir()
    (out / "report.md").write_text("an earlier report")
    (out / "stale.txt").write_text("from an earlier run")
    (out / ".taperarm-report.json").write_text(json.dumps({"complete": True, "files": ["report.md", "stale.txt"]}))
    # the packaged settings without the geometric stiffening: what is tested here is the report's structure and
    # its --thesis and modal columns, which the stiffening does not touch; it would triple the run's time
    cfg = tmp_path_factory.mktemp("cfg") / "reproduce.toml"
    # and the mesh section on two meshes (its order needs three: tests/test_report_mesh.py)
    cfg.write_text(data_file("reproduce.toml").read_text().replace("stiffening = true", "stiffening = false")
                   .replace("factors = [1, 2, 4]", "factors = [1, 2]"))
    code = main(["reproduce", "--out", str(out), "--config", str(cfg), "--no-optimal", "--quiet", "--json"])
    assert code == 0
    return out


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_report_sections_and_files(report):
    text = (report / "report.md").read_text()
    for heading in ("Tables 5.1–5.3", "f1 workspace map", "Thesis errata", "Model updating", "Table 5.10: sy1",
                    "Table 5.11", "Table 5.13", "RMS against k", "Sensor signals", "mesh convergence",
                    "Optimal motion profiles"):
        assert heading in text, heading
    for name in ("f1_map", "rms_vs_k", "signal_FF", "signal_FS", "signal_FR", "signal_SR"):
        assert (report / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"({name}.png)" in text
    for link in [w.split("](")[1].rstrip(")") for w in text.split() if ".csv)" in w]:
        assert (report / link.rstrip(")")).exists(), link
    assert not (report / "stale.txt").exists()  # the directory was replaced, not merged
    assert not list(report.parent.glob(".reproduce.*"))  # no staging left behind


def test_modal_table_is_the_library_and_the_thesis(report):
    rows = {(r["system"], r["pose"][0]): r for r in _csv(report / "table_5_1_to_5_3.csv")}
    published = modal_f1("sy1")
    for pose, (t2, t3) in THESIS_POSES_DEG.items():
        r = rows[("sy1", pose)]
        assert float(r["thesis Sim-M1"]) == published["M1"][pose]
        assert float(r["stepped"]) == pytest.approx(published["M1"][pose], abs=5e-5)
        assert float(r["exact --thesis"]) == pytest.approx(published["M2"][pose], abs=5e-5)
        arm = build_model("sy1", "exact")
        assert float(r["exact"]) == first_natural_frequency(arm, math.radians(t2), math.radians(t3))
        assert abs(float(r["continuum"]) / float(r["exact"]) - 1) < 1e-4
        assert float(r["experiment"]) == published["Exp"][pose]


def test_table_5_10_reproduces_the_published_model_ii_column(report):
    rows = _csv(report / "table_5_10.csv")
    assert len(rows) == 16
    published = table_5_10()
    for r in rows:
        value = published[r["case"]]["Sim1_M2"][int(r["k"]) - 1]
        assert float(r["published Sim1_M2"]) == value
        assert float(r["exact --thesis"]) == pytest.approx(value, abs=6e-5)
    deviation = {r["column"]: float(r["RMS of (column − Exp1) (m/s²)"]) for r in _csv(report / "table_5_10_vs_exp1.csv")}
    assert deviation["exact --thesis"] == pytest.approx(deviation["published Sim1_M2"], abs=1e-3)
    assert any(k.startswith("cal.") for k in deviation)


def test_the_mesh_section_starts_from_table_5_10s_default_columns(report):
    """The mesh section's system-file mesh is Table 5.10's default columns, the same runs to the bit; the exact
    model moves by less than the time scheme's promise (1e-3) on the finer mesh."""
    table = {(r["case"], r["k"]): r for r in _csv(report / "table_5_10.csv")}
    rows = _csv(report / "table_5_10_mesh.csv")
    assert len(rows) == 16
    for r in rows:
        for model in ("stepped", "exact"):
            assert float(r[f"{model} 20+40"]) == float(table[(r["case"], r["k"])][model])
        assert abs(float(r["exact 20+40"]) / float(r["exact 40+80"]) - 1) < 1e-3


def test_calibration_table_names_the_fits(report):
    rows = _csv(report / "calibration.csv")
    assert {r["system"] for r in rows} == {"sy1", "sy3"}
    joints = next(r for r in rows if r["fit"].endswith("(kmot2,kmot3)"))
    after = [float(x) for x in joints["residual after (Hz)"].split()]
    assert after[1] < -0.1 and after[2] < -0.1  # rigid joints cannot reach Exp-1


def test_refuses_to_replace_what_is_not_a_report(tmp_path, capsys):
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "notes.txt").write_text("mine")
    (tmp_path / "file").write_text("mine")
    for out in ("work", "file"):
        code = main(["reproduce", "--out", str(tmp_path / out), "--no-optimal", "--quiet"])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith("taperarm: ") and err.count("\n") == 1
    assert (tmp_path / "work" / "notes.txt").read_text() == "mine" and (tmp_path / "file").read_text() == "mine"


def test_errata_what_if_changes_only_the_printed_entries():
    arm = build_model(load_system("sy1"), "exact")
    alt = with_printed_mass(arm)
    diff = np.argwhere(np.any(alt.m_local != arm.m_local, axis=0))
    assert sorted(map(tuple, diff)) == [(3, 3), (4, 5), (5, 4)]
    p22, p34 = printed_entries(arm.elements)
    d22, d34 = derived_entries(arm.elements)
    assert np.all(p22 < d22) and np.all(alt.m_local[:, 4, 5] == p34)
    assert np.array_equal(arm.k_local, alt.k_local)
    f, g = (natural_frequencies(a, math.radians(45), math.radians(90), 1)[0] for a in (arm, alt))
    assert g > f  # less axial mass -> higher f1 at S, where link 2's axis carries the vibration



CALIBRATION = '[[calibration]]\nsystem = "sy1"\nmeasured = "F=2.9374,S=3.6152,R=4.7450"\nfit = ["m2", "zz"]\n'
LOOP = ('[loop]\nsystem = "sy1"\nmodel = "exact"\nrecord_cases = ["FF"]\nseed = 15\nfit = ["m2", "bogus"]\n'
        'case = "FR"\ntm = 1.5\ntres = 5.0\nstiffening = false\n')
TRANSIENT = '[transient]\nsignal_system = "sy1"\nsignal_model = "exact"\nsignal_k = [1, 20]\nstiffening = false\n'


@pytest.mark.parametrize("text, words", [
    (CALIBRATION, ("[[calibration]] entry 1: fit: cannot fit 'zz'", "fittable: kmot2, kmot3, m2")),
    (LOOP, ("[loop]: fit: cannot fit 'bogus'", "rayleigh_alpha, rayleigh_beta")),
    (LOOP.replace('"bogus"', '"elbow.mass"'), ("[loop]: fit: m2 and elbow.mass are the same parameter",)),
    (LOOP.replace("tm = 1.5", "tm = 0.2").replace(', "bogus"', ""),
     ("[loop]: tm = 0.2 for case FR", "no feasible trapezoid")),
    (TRANSIENT, ("[transient]: signal_k = 20, case FF", "infeasible velocity profile")),
    ('[mesh]\nsystem = "sy1"\nfactors = [2, 4]\nstiffening = false\n',
     ("[mesh]: factors must be integers increasing from 1, at least two, got [2, 4]",)),
    ('[mesh]\nsystem = "sy1"\nfactors = [1, 50]\nstiffening = false\n',
     ("[mesh]: factors: link1.elements = 1000 exceeds the cap of 500",)),
])
def test_settings_that_would_fail_after_the_work_exit_2_before_it(tmp_path, fails, text, words):
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    t0 = time.perf_counter()
    fails(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "o"), "--quiet", "--workers", "1"], *words)
    assert time.perf_counter() - t0 < 5.0  # the transient tables ran ~10 s before the signal figures failed
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("change, words", [
    (("robust", "delta", 0.7), ("[optimal.robust]: delta", "robust frequency error must be in [0, 0.5)")),
    (("robust", "tm", 0.3), ("[optimal.robust]: tm = 0.3 for case FF", "no feasible trapezoid")),
    ((None, "tm", [3.0, 0.2]), ("[optimal]: tm = 0.2 for case FF", "no feasible trapezoid")),
    (("min_time", "rms_of", "bogus"), ("[optimal.min_time]: rms_of = 'bogus' is no baseline", "trapezoid_k2")),
])
def test_optimal_items_that_would_fail_are_refused_with_the_settings(change, words):
    from taperarm.core.errors import TaperarmError
    from taperarm.study.reproduce import check_config, load_config

    cfg = load_config()
    table, key, value = change
    (cfg["optimal"] if table is None else cfg["optimal"][table])[key] = value
    with pytest.raises(TaperarmError) as exc:
        check_config({"optimal": cfg["optimal"]})
    assert "\n" not in str(exc.value)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_a_calibration_entry_is_named_once_in_a_message():
    from taperarm.core.errors import TaperarmError
    from taperarm.study.reproduce import check_config

    entry = {"system": "sy1", "measured": "F=2.9374", "fit": "m2"}
    with pytest.raises(TaperarmError, match=r"^config: \[\[calibration\]\] entry 1: fit must be a list"):
        check_config({"calibration": [entry]})
