"""The optimal-profile section of ``taperarm reproduce`` (:mod:`taperarm.study.report.optimal`): the work items it
configures, the table / min-time / figure rendering with computed and failed items, and one real case through
``optimal.optimize_case``."""
import csv
from types import SimpleNamespace

import numpy as np
import pytest

import taperarm.study.report.optimal as report_optimal
from taperarm.core.errors import TaperarmError
from taperarm.study.report.document import Report
from taperarm.study.reproduce import load_config


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


CFG = {"system": "sy1", "models": ["exact"], "cases": ["FF", "FS"], "tm": [3.0], "tres": 5.0,
       "figure_models": ["exact"], "figure_tm": [3.0], "settings": {},
       "min_time": {"model": "exact", "case": "FR", "limits_tm": 3.0, "rms_of": "trapezoid_k2", "tolerance_s": 0.02}}


def test_configured_items_are_the_acceptance_cases_and_the_min_time_search():
    items = report_optimal.tasks(load_config()["optimal"])
    assert items[0]["kind"] == "min_time"  # the longest item starts first
    mt = items[0]
    assert (mt["model"], mt["case"], mt["tm"], mt["rms_of"]) == ("exact", "FR", 3.0, "trapezoid_k2")
    robust = [t for t in items if t["kind"] == "robust"]
    assert [(t["model"], t["case"], t["tm"], t["delta"]) for t in robust] == [("exact", "FF", 3.0, 0.1),
                                                                           ("exact", "FR", 3.0, 0.1)]
    assert items[1:3] == robust  # the next longest items
    cases = items[3:]
    assert all(t["kind"] == "case" and t["system"] == "sy1" for t in cases)
    assert sorted((t["model"], t["case"], t["tm"]) for t in cases) == sorted(
        (m, c, tm) for m in ("exact", "stepped") for c in ("FF", "FS", "FR", "SR") for tm in (3.0, 1.5))
    assert {(t["model"], t["tm"]) for t in cases if t["signals"]} == {("exact", 3.0), ("exact", 1.5)}


def _case_result(case):
    t = np.linspace(0, 8, 801)
    cands = [{"name": n, "rms": r, "peak_speed": [1.0, 0.5], "peak_accel": [2.0, 1.0], "within_limits": w, "t": t,
              "signal": r * np.sin(2 * np.pi * 3 * t)}
             for n, r, w in (("optimal", 0.001, True), ("trapezoid_k1", 7.0, True), ("trapezoid_k2", 0.2, True),
                             ("poly7", 0.02, False), ("zv", 0.1, False))]
    return {"kind": "case", "model": "exact", "case": case, "tm": 3.0, "label": "sy1 exact",
            "status": "Solve_Succeeded", "solve_s": 1.0, "seconds": 2.0, "limits": {}, "candidates": cands}


def _min_time_result():
    return {"kind": "min_time", "model": "exact", "case": "FR", "tm": 3.0, "label": "sy1 exact",
            "rms_of": "trapezoid_k2", "rms_bound": 0.8, "tolerance": 0.02, "tm_min": 1.8, "rms_at_tm_min": 0.7,
            "status": "Solve_Succeeded", "search_s": 30.0, "seconds": 31.0,
            "limits": {"speed": [1.0, 2.0], "accel": [8.0, 16.0]}}


def test_render_reports_ratios_failures_min_time_and_figures(tmp_path):
    rep = Report(tmp_path, "t")
    # the order of tasks(CFG): min-time, FF, FS; FS failed (an exception, as reproduce passes it)
    report_optimal.render(rep, CFG, [_min_time_result(), _case_result("FF"),
                                     TaperarmError("IPOPT failed (min_energy): Restoration_Failed")])
    rep.save()
    text = (tmp_path / "report.md").read_text()
    assert "FAILED: 1 of 2" in text and "exact FS tm = 3 s: `IPOPT failed (min_energy): Restoration_Failed`" in text
    rows = _csv(tmp_path / "optimal_profiles.csv")
    assert [(r["model"], r["case"]) for r in rows] == [("exact", "FF"), ("exact", "FS")]
    ff, fs = rows
    assert ff["best within limits"] == "trapezoid_k2" and float(ff["optimal / within (%)"]) == pytest.approx(0.5)
    assert ff["best of all"] == "poly7" and float(ff["optimal / all (%)"]) == pytest.approx(5.0)
    assert ff["solver status"] == "Solve_Succeeded"
    assert fs["solver status"] == "FAILED: IPOPT failed (min_energy): Restoration_Failed" and fs["optimal RMS"] == ""
    assert len(_csv(tmp_path / "optimal_candidates.csv")) == 5
    (mt,) = _csv(tmp_path / "optimal_min_time.csv")
    assert float(mt["tm_min (s)"]) == 1.8 and float(mt["reduction vs tm (%)"]) == pytest.approx(40.0)
    assert float(mt["speed limit 3 (deg/s)"]) == pytest.approx(np.rad2deg(2.0))
    assert (tmp_path / "optimal_exact_FF_tm3.png").exists() and not (tmp_path / "optimal_exact_FS_tm3.png").exists()
    assert "(optimal_exact_FF_tm3.png)" in text


def test_render_reports_a_failed_min_time_search_and_refuses_a_short_result_list(tmp_path):
    rep = Report(tmp_path, "t")
    report_optimal.render(rep, CFG, [TimeoutError("case FR: not finished within the time budget"),
                                     _case_result("FF"), _case_result("FS")])
    rep.save()
    text = (tmp_path / "report.md").read_text()
    assert "**FAILED**: `case FR: not finished within the time budget`" in text
    assert not (tmp_path / "optimal_min_time.csv").exists()
    with pytest.raises(TaperarmError, match="2 results for 3 work items"):
        report_optimal.render(Report(tmp_path, "t"), CFG, [_case_result("FF"), _case_result("FS")])


def test_a_real_case_through_optimize_case(gate):
    """sy1 exact FF at 3 s (a few seconds): all candidates, the within-limits flags, the full-model RMS; the optimum
    against trapezoid_k4 (the best within the limits): measured 0.19 %, gated at 0.4 % beside the 10 % target."""
    from taperarm.transient.simulation import simulate

    task = next(t for t in report_optimal.tasks(CFG) if t["kind"] == "case" and t["case"] == "FF")
    res = report_optimal.compute_case(task)
    by = {c["name"]: c for c in res["candidates"]}
    assert set(by) == {"optimal", "trapezoid_k1", "trapezoid_k2", "trapezoid_k3", "trapezoid_k4", "poly7", "zv",
                       "zvd", "ei"}
    assert all(by[f"trapezoid_k{k}"]["within_limits"] for k in (1, 2, 3, 4)) and by["optimal"]["within_limits"]
    assert not by["poly7"]["within_limits"]
    assert by["trapezoid_k2"]["rms"] == pytest.approx(simulate("sy1", model="exact", case="FF", k=2).rms_residual,
                                                      rel=1e-9)
    assert by["optimal"]["rms"] < 0.1 * by["trapezoid_k4"]["rms"] and "signal" in by["optimal"]
    gate("optimal / trapezoid_k4 RMS, exact FF 3 s", by["optimal"]["rms"] / by["trapezoid_k4"]["rms"], 0.004)


def test_min_time_bound_and_limits_are_computed(monkeypatch):
    """The bound handed to optimal.minimum_time is the model's own trapezoid_k2 RMS at 3 s, the limits those of the
    3 s trapezoids (the search itself is stubbed: it takes tens of seconds)."""
    import taperarm.optimal as optimal
    from taperarm.model.arm import build_model
    from taperarm.modal.analysis import first_natural_frequency
    from taperarm.model.poses import load_case
    from taperarm.transient.simulation import simulate

    seen = {}

    def fake(arm, start, move, rms_bound, limits, tm_high, tm_low=None, tolerance=0.02, tres=5.0, settings=None):
        seen.update(rms_bound=rms_bound, limits=limits, tm_high=tm_high, tolerance=tolerance)
        return 1.9, SimpleNamespace(candidate=lambda name: SimpleNamespace(rms_residual=0.5),
                                    solution=SimpleNamespace(status="Solve_Succeeded"))

    monkeypatch.setattr(optimal, "minimum_time", fake)
    res = report_optimal.compute_case(report_optimal.tasks(CFG)[0])
    assert seen["rms_bound"] == pytest.approx(simulate("sy1", model="exact", case="FR", k=2).rms_residual, rel=1e-9)
    assert res["rms_bound"] == seen["rms_bound"] and seen["tm_high"] == 3.0 and seen["tolerance"] == 0.02
    arm, case = build_model("sy1", "exact"), load_case("FR")
    default = optimal.default_limits(optimal.baseline_motions(arm, case.start, case.move, 3.0,
                                                              first_natural_frequency(arm, *case.target)))
    assert seen["limits"] == default
    assert (res["tm_min"], res["rms_at_tm_min"]) == (1.9, 0.5)


def test_render_robust_table_and_its_failures(tmp_path):
    cfg = dict(CFG, robust={"model": "exact", "cases": ["FF", "FR"], "tm": 3.0, "delta": 0.1})
    items = report_optimal.tasks(cfg)
    assert [t["kind"] for t in items] == ["min_time", "robust", "robust", "case", "case"]
    ok = {"kind": "robust", "model": "exact", "case": "FF", "tm": 3.0, "delta": 0.1, "label": "sy1 exact",
          "factors": [0.9, 1.0, 1.1], "status": ["Solve_Succeeded"] * 2, "solve_s": [1.0, 2.0], "seconds": 4.0,
          "rms": {"optimal": [0.3, 0.0004, 0.2], "optimal_robust_0.1": [0.002, 0.0005, 0.0017]},
          "within": {"optimal": True, "optimal_robust_0.1": True}}
    rep = Report(tmp_path, "t")
    report_optimal.render(rep, cfg, [_min_time_result(), ok, TaperarmError("IPOPT failed (min_energy): X"),
                                     _case_result("FF"), _case_result("FS")])
    rep.save()
    rows = _csv(tmp_path / "optimal_robust.csv")
    assert [r["profile"] for r in rows[:2]] == ["optimal", "optimal_robust_0.1"]
    assert float(rows[0]["worst"]) == 0.3 and float(rows[1]["worst"]) == 0.002  # worst of the three
    assert rows[2]["case"] == "FR" and "FAILED" in rows[2]["within limits"]
    assert report_optimal.task_label(items[1]) == "exact FF tm=3 robust 0.1"
