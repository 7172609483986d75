"""Sweeps of an arm of N links: axes per link and joint (taperarm.model.system_edit names, taperI, thickness),
poses of N angles, the modal outputs against the model solved directly, the rms rows on the compiled path and on
the dense reference and on the reduced engine, and the grid's one-line refusals."""
import math

import pytest

from taperarm import TaperarmError, build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.system_edit import with_parameters
from taperarm.study.sweep.grid import grid_from_dict
from taperarm.study.sweep.row import evaluate_row
from taperarm.study.sweep.store import read_results
from taperarm.transient.simulation import simulate

GRID = """
system = "arm3"
model = "exact"
outputs = ["f1"]
elements = [4, 4, 4]
[axes]
target = [[0, 0, 0], [0, 60, -60], [30, 90, 45]]
"links[2].height_tip" = [0.03, 0.05]
taper3 = [0.5]
tip.mass = [0.25, 0.5]        # unquoted: the TOML table tip, read as the name tip.mass
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep_nlink")
    (folder / "grid.toml").write_text(GRID)
    assert main(["sweep", str(folder / "grid.toml"), "--out", str(folder / "r.csv"), "--workers", "1", "--quiet",
                 "--plot", str(folder / "v")]) == 0
    return read_results(folder / "r.csv"), folder


def test_the_rows_are_the_design_systems_solved_directly(results):
    rows, folder = results
    assert len(rows) == 12 and all(r["status"] == "ok" for r in rows)
    assert [c for c in rows[0] if c.startswith("target_")] == ["target_q1_deg", "target_q2_deg", "target_q3_deg"]
    arm3 = load_system("arm3")
    for r in rows:
        system = with_parameters(arm3, {"links[2].height_tip": r["links[2].height_tip"], "tip.mass": r["tip.mass"],
                                        "links[3].height_tip": 0.5 * arm3.links[2].height_root})
        pose = [math.radians(r[f"target_q{i}_deg"]) for i in (1, 2, 3)]
        arm = build_model(system, "exact", elements=(4, 4, 4))
        assert r["f1_target_hz"] == first_natural_frequency(arm, pose)  # bit for bit: the same model
        links = arm.elements.element_mass.sum() + sum(link.motor_mass for link in system.links) + system.tip.mass
        assert r["mass_kg"] == pytest.approx(links, rel=1e-15)
    assert (folder / "v_f1mass.png").is_file()  # one line per target pose along links[2].height_tip


def test_rms_rows_run_on_the_compiled_path_the_dense_reference_or_the_reduced_engine_as_the_grid_says():
    data = {"system": "arm3", "model": "exact", "elements": [2, 2, 2], "tres": 1.0,
            "axes": {"start": [[0, 0, 0]], "target": [[60, 90, 45]], "k": [2], "tm": [1.0]}}
    for backend in ("fast", "reference"):
        grid = grid_from_dict({**data, "backend": backend}, "g.toml")
        row = evaluate_row(grid.settings(), next(grid.rows()), grid.design_names)
        direct = simulate("arm3", "exact", None, 2, tm=1.0, tres=1.0, start=(0, 0, 0), move=(60, 90, 45),
                          elements=(2, 2, 2), backend=backend)
        assert row["status"] == "ok" and row["rms_residual"] == direct.rms_residual
        assert [row[f"peak_speed_{i}"] for i in (1, 2, 3)] == list(direct.peak_speeds)
    grid = grid_from_dict({**data, "engine": "reduced"}, "g.toml")
    row = evaluate_row(grid.settings(), next(grid.rows()), grid.design_names)
    direct = simulate("arm3", "exact", None, 2, tm=1.0, tres=1.0, start=(0, 0, 0), move=(60, 90, 45),
                      elements=(2, 2, 2), engine="reduced")
    assert row["status"] == "ok" and row["rms_residual"] == direct.rms_residual


BASE = {"system": "arm3", "outputs": ["f1"], "axes": {"target": [[0, 0, 0]]}}


@pytest.mark.parametrize("change,message", [
    ({"axes": {"target": [[0, 0, 0]], "links[4].length": [0.3]}}, "g.toml: axes.links[4].length: arm3 has 3 links"),
    ({"axes": {"target": [[0, 0, 0]], "kmot2": [1e4]}}, "kmot2 names a parameter of the thesis's two-link arm"),
    ({"axes": {"target": [[0, 0, 0]], "links[2].height_tip": [-0.04]}},
     "axes.links[2].height_tip must be > 0, got -0.04"),
    ({"axes": {"target": [[0, 0, 0]], "taper4": [0.5]}}, "axes.taper4: arm3 has 3 links"),
    ({"axes": {"target": [[0, 60]]}}, "axes.target entries must be [q1, ..., q3] in degrees"),
    ({"axes": {"case": ["FF"]}}, "axes.case: the cases FF, FS, FR, SR are moves of the thesis's two-link arm"),
    ({"elements": [4, 4]}, "elements must be 3 counts, one per link"),
    ({"thesis": True}, "thesis = true reads the appendix code of the two-link arm; arm3 has 3 links"),
])
def test_bad_n_link_grids_are_one_line_errors(change, message):
    with pytest.raises(TaperarmError) as err:
        grid_from_dict({**BASE, **change}, "g.toml")
    assert message in str(err.value) and "\n" not in str(err.value)


def test_the_example_grids_of_the_docs_load():
    from pathlib import Path

    from taperarm.study.sweep.grid import load_grid

    grids = sorted((Path(__file__).resolve().parents[1] / "docs" / "sweeps").glob("*.toml"))
    assert any(g.name == "arm3_link2_taper.toml" for g in grids)
    for path in grids:
        assert len(load_grid(path)) > 0, path.name
