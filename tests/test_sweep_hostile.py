"""Hostile inputs of sweep, converge, map and reproduce: grids whose axes set one parameter twice, results files
edited or of another program, two sweeps into one store, options the run would ignore, settings files the
report's sections would fail on (or exhaust the machine with), and the outputs' exact values."""
import json
import os
import time

import numpy as np
import pytest

from taperarm import TaperarmError
from taperarm.cli import main
from taperarm.study.reproduce import load_config
from taperarm.model.system import load_system, packaged_system_file
from taperarm.model.system_edit import system_to_dict
from taperarm.study.sweep.grid import grid_from_dict, load_grid
from taperarm.study.sweep.row import evaluate_row
from taperarm.study.sweep.store import ResultStore, read_results

#: a grid of four f1 rows (well under a second)
F1_GRID = 'outputs = ["f1"]\n[axes]\ntarget = [[0, 0], [0, 90]]\nm3 = [0.0, 0.4]\n'


@pytest.fixture
def swept(tmp_path, capsys):
    """A finished four-row CSV sweep: (grid file, results file, its text)."""
    grid = tmp_path / "g.toml"
    grid.write_text(F1_GRID)
    out = tmp_path / "r.csv"
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    return grid, out, out.read_text()


def _grid(axes, **top):
    return grid_from_dict({"outputs": ["f1"], **top, "axes": {"target": [[0, 0]], **axes}}, "g.toml")


# ------------------------------------------------------------------------------------------- grid axes

@pytest.mark.parametrize("axes, words", [
    ({"m3": [0.0, 0.4], "tip.mass": [1.0]}, ("axes.m3", "axes.tip.mass", "tip.mass")),
    ({"taper2": [0.5], "link2.height_tip": [0.01]}, ("axes.taper2", "links[2].height_tip")),
    ({"thickness": [0.005], "link1.width": [0.01]}, ("axes.thickness", "axes.link1.width")),
])
def test_two_axes_setting_one_parameter_are_refused(axes, words):
    """Each row would be infeasible, or labelled with a value (thickness = 0.005) it was not computed with."""
    with pytest.raises(TaperarmError) as exc:
        _grid(axes)
    for w in words:
        assert w in str(exc.value)


def test_a_name_quoted_and_dotted_is_refused():
    """``"tip.mass" = [...]`` and ``tip.mass = [...]`` are two TOML keys; one axis would silently vanish."""
    with pytest.raises(TaperarmError, match="axes.tip.mass is given twice"):
        _grid({"tip.mass": [0.0, 0.4], "tip": {"mass": [1.0]}})


def test_thickness_of_an_arm_tapering_in_width_is_refused_when_read():
    with pytest.raises(TaperarmError, match="axes.thickness: links.2..width: link 2 tapers in width"):
        grid_from_dict({"system": "arm3", "outputs": ["f1"], "axes": {"target": [[0, 0, 0]], "thickness": [0.01]}},
                       "g.toml")


@pytest.mark.parametrize("kwargs, words", [
    (dict(where=5), ("where must be a text", "5")),
    (dict(where=None), ("where must be a text", "None")),
    (dict(base=5), ("base", "must be a file path, got 5")),
    (dict(base=b"/tmp"), ("base", "b'/tmp'")),
    (dict(data={5: 1, "colour": 2}), ("unknown key",)),
    (dict(data={"axes": {5: [1.0]}}), ("axis names must be text, got 5",)),
    (dict(data={"axes": {"tip": {}}}), ("axes.tip is an empty table",)),
])
def test_wrongly_typed_grid_arguments_are_one_line(kwargs, words):
    """A number as ``where`` was taken as the grid's name (``5: ...``), a number as ``base`` and keys of mixed
    types were a TypeError, an empty table of axes vanished."""
    data = {"outputs": ["f1"], "axes": {"target": [[0, 0]]}}
    if "data" in kwargs:
        data = {**data, **kwargs.pop("data")}
        data["axes"] = {**data["axes"], "target": [[0, 0]]}
    with pytest.raises(TaperarmError) as exc:
        grid_from_dict(data, **{"where": "g.toml", **kwargs})
    assert "\n" not in str(exc.value)
    for w in words:
        assert w in str(exc.value), str(exc.value)


@pytest.mark.parametrize("axes, words", [
    ({"case": ["FF"], "k": [1, 2, 2]}, ("axes.k gives the value 2 twice",)),
    ({"case": ["FF"], "tm": [3, 3.0]}, ("axes.tm gives the value 3.0 twice",)),
    ({"case": ["FF", "FR", "FF"]}, ("axes.case gives the value 'FF' twice",)),
    ({"target": [[90, 0], [0, 0], [90.0, 0]]}, ("axes.target gives the value [90.0, 0] twice",)),
    ({"target": [[0, 0]], "taper2": [0.5, 0.5]}, ("axes.taper2 gives the value 0.5 twice",)),
    ({"target": [[0, 0]], "tip.mass": [0.0, 0.1, 0.0]}, ("axes.tip.mass gives the value 0.0 twice",)),
    ({"target": [[0, 0]], "link1.elements": [10, 10]}, ("axes.link1.elements gives the value 10 twice",)),
])
def test_an_axis_giving_a_value_twice_is_refused(axes, words):
    """Each row of the repeated value would be computed twice and written as two rows with the same labels."""
    with pytest.raises(TaperarmError) as exc:
        grid_from_dict({"axes": axes}, "g.toml")
    assert "\n" not in str(exc.value)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_a_grid_file_with_a_repeated_value_is_refused_before_any_row(tmp_path, fails):
    grid = tmp_path / "g.toml"
    grid.write_text('[axes]\ncase = ["FF"]\nk = [1, 2, 2]\n')
    fails(["sweep", str(grid), "--out", str(tmp_path / "r.csv"), "--workers", "1", "--quiet"], "axes.k", "2 twice")
    assert not (tmp_path / "r.csv").exists()


def test_numpy_numbers_are_numbers_of_a_grid():
    """The grid's values are checked by core.limits (a Python or numpy number, not a bool): a Grid built in
    Python from numpy arrays is a grid."""
    g = _grid({"target": [[np.int64(0), np.float32(90.0)]], "taper2": [np.float32(0.5), np.float64(0.6)],
               "m3": [np.int64(0)]}, tres=np.float64(2.0))
    assert g.axes["target"] == [[0.0, 90.0]] and g.axes["taper2"] == [0.5, pytest.approx(0.6)] and g.tres == 2.0
    for bad in (np.bool_(True), True):
        with pytest.raises(TaperarmError, match="axes.taper2 values must be finite numbers"):
            _grid({"taper2": [bad]})
        with pytest.raises(TaperarmError, match="tres must be a number"):
            _grid({}, tres=bad)


def test_the_rows_use_the_system_as_the_sweep_read_it(tmp_path):
    """The workers get the system's content, not its path: a file gone (a Dask worker's machine) or edited
    since the sweep started cannot change the rows."""
    path = tmp_path / "arm.toml"
    path.write_bytes(packaged_system_file("sy1").read_bytes())
    g = grid_from_dict({"system": str(path), "outputs": ["f1"], "axes": {"target": [[0, 0]]}}, "g.toml")
    content = json.dumps(system_to_dict(load_system(str(path))), sort_keys=True)
    reference = evaluate_row(g.settings(), next(g.rows()), g.design_names)
    path.unlink()
    row = evaluate_row(g.settings(), next(g.rows()), g.design_names, content)
    assert row["status"] == "ok" and row["f1_target_hz"] == reference["f1_target_hz"]


# ------------------------------------------------------------------------------------------- the store

@pytest.mark.parametrize("extra, words", [
    ("abc,0,0,0,0,0,1,1,ok\n", ("row must be an index", "'abc'")),
    ("1.5,0,0,0,0,0,1,1,ok\n", ("row must be an index", "1.5")),
    ("99,0,0,0,0,0,1,1,ok\n", ("row 99 is not a row of this grid",)),
    ("1\n", ("line 6 has another number of fields",)),
])
def test_a_results_file_edited_by_hand_is_refused_on_resume(swept, fails, extra, words):
    grid, out, text = swept
    out.write_text(text + extra)
    fails(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"], *words)
    assert out.read_text() == text + extra


def test_a_row_twice_is_refused_on_resume(swept, fails):
    grid, out, text = swept
    out.write_text(text + text.splitlines(keepends=True)[-1])
    fails(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"], "row 3 appears twice")


def test_a_torn_last_line_is_still_cut(swept, capsys):
    grid, out, text = swept
    out.write_text(text + "1,0.0")
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert out.read_text() == text


def test_a_broken_parquet_file_is_one_line(tmp_path, fails, capsys):
    pytest.importorskip("pyarrow")
    grid = tmp_path / "g.toml"
    grid.write_text(F1_GRID)
    out = tmp_path / "r.parquet"
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    out.write_bytes(b"junk\n")
    fails(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"], "not a readable Parquet file")
    fails(["sweep", "--out", str(out), "--plot", str(tmp_path / "v")], "not a readable Parquet file")


def test_a_second_sweep_into_one_store_is_refused(swept, fails):
    """Both would compute and append every missing row: each row twice."""
    grid, out, text = swept
    store = ResultStore(out, load_grid(grid), load_system("sy1"))  # a sweep of this grid, running
    try:
        fails(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"], "another taperarm sweep")
    finally:
        store.close()
    assert out.read_text() == text


def test_a_forked_worker_does_not_keep_the_store_locked(tmp_path):
    """A worker outliving its killed sweep must not lock the results file for good."""
    g = _grid({"m3": [0.0]})
    store = ResultStore(tmp_path / "r.csv", g, load_system("sy1"))
    ready, tell = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: like a pool worker, it lives on after its parent closes the store
        os.write(tell, b"1")  # the fork hooks have run (on a busy machine the child may start late)
        time.sleep(0.5)
        os._exit(0)
    try:
        os.read(ready, 1)
        store.close()
        again = ResultStore(tmp_path / "r.csv", g, load_system("sy1"))
        again.close()
    finally:
        os.waitpid(pid, 0)
        os.close(ready)
        os.close(tell)


# ------------------------------------------------------------------------------------------- options

def test_options_a_run_would_ignore_are_refused(swept, fails):
    grid, out, _ = swept
    fails(["sweep", "--out", str(out), "--plot", str(out.parent / "v"), "--workers", "2"], "--workers",
          "without a grid file")
    fails(["sweep", "--out", str(out), "--plot", str(out.parent / "v"), "--chunk", "2"], "--chunk")
    fails(["sweep", str(grid), "--out", str(out), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
          "--workers", "--scheduler")
    fails(["sweep", str(grid), "--out", str(out), "--no-stiffening"], "--no-stiffening", "only f1")
    fails(["sweep", str(grid), "--out", str(out), "--damping", "strain-rate"], "--damping", "only f1")


# ------------------------------------------------------------------------------------------- views

@pytest.mark.parametrize("text, words", [
    ("row,status\n0,ok\n", ("no column 'f1_target_hz'",)),
    ("row,k,rms_residual,f1_target_hz,mass_kg,status\n0,1,0.1,2,1,ok\n1,2,0.2,2,1,ok\n", ("no column 'tm'",)),
    ("row,k,tm,rms_residual,f1_target_hz,mass_kg,status\n0,1,3,nan,2,1,ok\n1,2,3,0.1,2,1,ok\n",
     ("row 0: rms_residual = nan is not a finite number",)),
    ("row,k,tm,taper2,mass_kg,rms_residual,f1_target_hz,status\n0,1,3,abc,1,0.1,2,ok\n1,2,3,0.5,1,0.2,2,ok\n",
     ("taper2 = 'abc'",)),
    ("row,k,tm,rms_residual,f1_target_hz,status\n0,1,3\n", ("line 2 has another number of fields",)),
    ("a,b\n1,2\n", ("no column 'row'",)),
])
def test_views_of_a_foreign_or_edited_results_file_are_one_line(tmp_path, fails, text, words):
    path = tmp_path / "in.csv"
    path.write_text(text)
    fails(["sweep", "--out", str(path), "--plot", str(tmp_path / "v")], *words)
    assert not list(tmp_path.glob("v_*.png"))


#: five target poses x two tip masses (f1 rows): rows 0 to 3 support the f1mass view only, all ten the f1map too
VIEWS_GRID = 'outputs = ["f1"]\n[axes]\ntarget = [[0, -90], [0, -45], [0, 0], [0, 90], [0, 180]]\nm3 = [0.0, 0.4]\n'


def _keep_rows(out, below):
    lines = out.read_text().splitlines(keepends=True)
    out.write_text(lines[0] + "".join(line for line in lines[1:] if int(line.split(",")[0]) < below))


def test_views_are_never_left_stale(tmp_path, capsys):
    """The views of a prefix are of one set of rows: a view the rows no longer support is removed when the others
    are drawn, and a run that appends rows to the results removes the views drawn from them (they would show
    fewer rows than the file); --plot with the run draws them again."""
    grid, out = tmp_path / "g.toml", tmp_path / "r.csv"
    grid.write_text(VIEWS_GRID)
    prefix, run = tmp_path / "v", ["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]
    f1map, f1mass = tmp_path / "v_f1map.png", tmp_path / "v_f1mass.png"
    assert main([*run, "--plot", str(prefix)]) == 0 and f1map.is_file() and f1mass.is_file()
    _keep_rows(out, 4)  # as a killed sweep leaves them
    assert main(["sweep", "--out", str(out), "--plot", str(prefix)]) == 0
    assert f1mass.is_file() and not f1map.exists()  # the map of ten rows beside a view of four
    assert main(run) == 0
    assert not f1mass.exists() and len(read_results(out)) == 10  # a view of four rows beside ten
    _keep_rows(out, 4)
    assert main(["sweep", "--out", str(out), "--plot", str(prefix)]) == 0
    assert main([*run, "--plot", str(prefix)]) == 0 and f1map.is_file() and f1mass.is_file()
    capsys.readouterr()


def test_a_view_replaced_by_another_file_is_kept(tmp_path, capsys):
    grid, out = tmp_path / "g.toml", tmp_path / "r.csv"
    grid.write_text(VIEWS_GRID)
    run = ["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]
    assert main([*run, "--plot", str(tmp_path / "v")]) == 0
    (tmp_path / "v_f1map.png").write_bytes(b"mine")
    _keep_rows(out, 4)
    assert main(run) == 0
    assert (tmp_path / "v_f1map.png").read_bytes() == b"mine" and not (tmp_path / "v_f1mass.png").exists()
    capsys.readouterr()


def test_views_of_a_binary_file_are_one_line(tmp_path, fails):
    path = tmp_path / "in.csv"
    path.write_bytes(b"row,status\n\xd0\xff\x00\n")
    fails(["sweep", "--out", str(path), "--plot", str(tmp_path / "v")], "not a text (CSV) file")


# ------------------------------------------------------------------------------------------- converge, map

def test_converge_refuses_a_repeated_count(fails):
    """The table has one row per count: the third one asked for would be missing."""
    fails(["converge", "--counts", "2,3,2"], "--counts", "2 is given twice")


def test_map_writes_every_digit_of_its_angles(tmp_path, capsys):
    """A 0.9375° step: -179.0625 is a pose of the map; six digits (-179.062) name another one."""
    csv = tmp_path / "m.csv"
    assert main(["map", "--step", "0.9375", "--elements", "1,1", "--csv", str(csv)]) == 0
    out = capsys.readouterr().out
    assert csv.read_text().splitlines()[2].startswith("-179.0625,")
    assert "-179.0625" in out and "-179.062 " not in out


# ------------------------------------------------------------------------------------------- reproduce

MODAL = '[modal]\nsystems = ["sy1"]\ncontinuum_elements = [10, 10]\nmap_system = "sy1"\nmap_step_deg = 90.0\n'
LOOP = ('[loop]\nsystem = "sy1"\nmodel = "exact"\nrecord_cases = ["FF"]\nseed = 15\nfit = ["m2"]\ncase = "FR"\n'
        'tm = 1.5\ntres = 5.0\nstiffening = false\n')
OPTIMAL = ('[optimal]\nsystem = "sy1"\nmodels = ["exact"]\ncases = ["FF"]\ntm = [3.0]\ntres = 5.0\n'
           'figure_models = ["exact"]\nfigure_tm = [3.0]\nsettings = {}\n')


@pytest.mark.parametrize("text, words", [
    (MODAL.replace("[10, 10]", "[100000, 100000]"), ("continuum_elements", "100000", "cap")),
    (MODAL.replace("[10, 10]", "[10.5, 20]"), ("continuum_elements", "10.5")),
    (MODAL.replace("[10, 10]", "[10]"), ("continuum_elements", "pair")),
    (MODAL.replace('["sy1"]', "[]"), ("systems must not be empty",)),
    (MODAL.replace('["sy1"]', '["arm3"]'), ("systems", "arm3", "two-link")),
    (LOOP.replace("tm = 1.5", "tm = 1e6"), ("[loop]", "time samples", "cap")),
    (LOOP.replace("seed = 15", "seed = 1.5"), ("seed must be an integer", "1.5")),
    (OPTIMAL.replace("tm = [3.0]", "tm = [1e7]"), ("[optimal]", "time samples")),
    (OPTIMAL.replace("settings = {}", "settings = {colour = 1}"), ("settings", "colour")),
    (OPTIMAL.replace("settings = {}", "settings = {intervals = 100000}"), ("settings", "intervals", "cap")),
    ('[[calibration]]\nsystem = "sy1"\nmeasured = "garbage"\nfit = ["kmot2"]\n', ("entry 1", "measured", "garbage")),
    ("", ("no section to compute",)),
])
def test_reproduce_settings_the_sections_would_fail_on_are_refused_before_any_work(tmp_path, text, words):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(TaperarmError) as exc:
        load_config(path)
    assert "\n" not in str(exc.value)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_reproduce_config_never_reads_a_device(fails, tmp_path):
    fails(["reproduce", "--config", "/dev/zero", "--out", str(tmp_path / "o")], "/dev/zero", "not a regular file")
    assert not (tmp_path / "o").exists()
