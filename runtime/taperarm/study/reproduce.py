"""``taperarm reproduce`` / ``make reproduce``: the whole study in one report.

Sections (settings in ``reproduce.toml``): Tables 5.1-5.3 and the f1 map (:mod:`taperarm.study.report.modal`), the
thesis errata and their effect (:mod:`taperarm.study.report.errata`), model updating on Exp-1 and Exp-3
(:mod:`taperarm.study.report.calibration`), Tables 5.10, 5.11, 5.13 with RMS-against-k and signal figures
(:mod:`taperarm.study.report.transient`, using the calibrated systems), and the optimal profiles against the
trapezoids and shapers (:mod:`taperarm.study.report.optimal`).

The sections' computations run on a local process pool (``workers``); the optimal-profile cases, the long
ones, start first on a pool of their own (the minimum-time search, the headline item, at its head).  There is no
time budget: every item runs to its end, so a loaded machine makes the run slower, never the report shorter.

An item that raises is a FAILED entry of the report and the run is *incomplete*: the report is still written
(its stamp, :data:`taperarm.study.report.document.MANIFEST`, says ``"complete": false`` and lists the failures), but never
over a complete report -- then it goes beside it, into ``<out>.incomplete`` -- and :func:`reproduce` returns the
failures (the command exits 1 unless ``--allow-incomplete``).  Rendering happens in this process, into a
staging directory that replaces the output only when written in full (:func:`taperarm.study.report.document.staged_directory`).
Progress on stderr; Ctrl-C stops the workers without their tracebacks.
"""
from __future__ import annotations

import concurrent.futures as cf
import time
from pathlib import Path

import taperarm
from taperarm.core.data import read_toml
from taperarm.core.errors import TaperarmError
from taperarm.core.files import load_toml_file
from taperarm.core.limits import (check_elements, check_flag, check_transient_size, check_workers, file_path,
                                  finite_number)
from taperarm.core.pools import executor, stop, task_pool, worker_count
from taperarm.core.progress import Progress
from taperarm.modal.analysis import map_grid_deg
from taperarm.model.arm import MODELS, build_model, parse_element_counts
from taperarm.model.dofs import DofLayout
from taperarm.model.poses import CASE_NAMES, make_case
from taperarm.model.system import load_system
from taperarm.study.calibration import parse_measurements
from taperarm.study.record_calibration import check_fit
from taperarm.transient.profiles import deceleration_time_profile
from taperarm.transient.simulation import DEFAULT_TM, target_f1
from taperarm.study.report.document import Report, check_output_directory, staged_directory
import taperarm.study.report.calibration as report_calibration
import taperarm.study.report.errata as report_errata
import taperarm.study.report.loop as report_loop
import taperarm.study.report.mesh as report_mesh
import taperarm.study.report.modal as report_modal
import taperarm.study.report.optimal as report_optimal
import taperarm.study.report.transient as report_transient


#: the sections without the optimal profiles, in report order: (settings table, title)
SECTIONS = {"modal": "Tables 5.1–5.3 and the f1 workspace map", "errata": "Thesis errata",
            "calibration": "Model updating", "transient": "Tables 5.10, 5.11, 5.13",
            "mesh": "Table 5.10: mesh convergence", "loop": "The measured-data loop on synthetic records"}


def load_config(path=None) -> dict:
    """The settings: the packaged ``reproduce.toml``, or a file of the same layout (``--config``; a section whose
    table it leaves out is not computed, e.g. for a quick check of one section)."""

    if path is None:
        return read_toml("reproduce.toml")
    path = file_path("settings file", path)
    if path.exists() and not path.is_file():  # a folder, /dev/zero: never read
        raise TaperarmError(f"cannot read settings {str(path)!r}: not a regular file")
    try:
        cfg = load_toml_file(path, "settings file")
    except OSError as exc:
        raise TaperarmError(f"cannot read settings {str(path)!r}: {exc.strerror or exc}") from None
    return check_config(cfg, path)


def check_config(cfg, path="config") -> dict:
    """The settings ``cfg`` (the tables of ``reproduce.toml``, or some of them) checked as a settings file is
    (``path`` names it in the messages): known tables of the packaged layout, values of the packaged kinds, at
    least one section."""
    if not isinstance(cfg, dict):
        raise TaperarmError(f"{path}: the settings must be a dict of tables (those of reproduce.toml), got {cfg!r}")
    unknown = sorted(set(cfg) - set(SECTIONS) - {"optimal"})
    if unknown:
        raise TaperarmError(f"{path}: unknown table [{unknown[0]}] (allowed: {', '.join([*SECTIONS, 'optimal'])})")
    if not cfg:  # a report of nothing
        raise TaperarmError(f"{path}: no section to compute (tables: {', '.join([*SECTIONS, 'optimal'])})")
    packaged = load_config()
    for name, section in cfg.items():
        _check_layout(path, name, section, packaged[name])
        _check_values(path, name, section, packaged[name])
        _check_section(path, name, section)
    return cfg


def _transient_size(name: str, system_name: str, tm, tres) -> None:
    """The transient caps of :func:`taperarm.core.limits.check_transient_size` for a run of ``tm`` and ``tres``
    on the system's default model (what the section builds)."""
    system = load_system(system_name)
    try:
        check_transient_size(tm, tres, system.dt, DofLayout(*system.element_counts).n_dofs)
    except TaperarmError as exc:
        raise TaperarmError(f"{name}: {exc}") from None


def _fit(name: str, system_name: str, fit, damping: bool) -> None:
    """The parameter names ``fit`` of a fit on ``system_name`` checked as the fit checks them
    (:func:`taperarm.study.record_calibration.check_fit`; ``damping``: the Rayleigh parameters are fittable too)."""
    try:
        check_fit(load_system(system_name), fit, damping)
    except TaperarmError as exc:
        raise TaperarmError(f"{name}: fit: {exc}") from None


def _signal_profiles(name: str, section) -> None:
    """The trapezoids of the transient section's signal figures (every case at the default tm, each ``signal_k``)
    built as the section builds them: a k for which the profile is infeasible at that tm is refused here, not
    after the section's tables have run."""
    arm = build_model(section["signal_system"], section["signal_model"])
    for case in CASE_NAMES:
        f1 = target_f1(arm, make_case(case))
        for k in section["signal_k"]:
            try:
                deceleration_time_profile(DEFAULT_TM, f1, k)
            except TaperarmError as exc:
                raise TaperarmError(f"{name}: signal_k = {k!r}, case {case}: {exc}") from None


def _trapezoid_feasible(name: str, system_name: str, model: str, case: str, tm) -> None:
    """Refuse a motion time ``tm`` of ``case`` at which not even the k = 1 trapezoid of the deceleration-time rule
    is feasible on ``system_name``'s ``model``: the optimal profiles' default limits are the trapezoids' peaks, and
    without one the item would fail after the work before it."""
    f1 = target_f1(build_model(system_name, model), make_case(case))
    try:
        deceleration_time_profile(tm, f1, 1)
    except TaperarmError as exc:
        raise TaperarmError(f"{name}: tm = {tm!r} for case {case} on {system_name} {model}: no feasible trapezoid "
                            f"for the default limits: {exc}") from None


def _check_optimal(path, section, settings: dict) -> None:
    """The optimal section's work items checked as they would fail: a motion time without a feasible trapezoid
    (:func:`_trapezoid_feasible`), a robust frequency error ``delta`` :class:`taperarm.optimal.OcpSettings` refuses,
    a minimum-time RMS bound ``rms_of`` that names no baseline feasible at ``limits_tm``."""
    import taperarm.optimal as optimal  # casadi's problems: imported only for an optimal section

    system = section["system"]
    for model in section["models"]:
        for tm in section["tm"]:
            for case in section["cases"]:
                _trapezoid_feasible(f"{path}: [optimal]", system, model, case, tm)
    rb = section.get("robust")
    if rb:
        try:
            optimal.OcpSettings(**{**settings, "robust": rb["delta"]})
        except TaperarmError as exc:
            raise TaperarmError(f"{path}: [optimal.robust]: delta: {exc}") from None
        for case in rb["cases"]:
            _trapezoid_feasible(f"{path}: [optimal.robust]", system, rb["model"], case, rb["tm"])
    mt = section.get("min_time")
    if mt:
        _trapezoid_feasible(f"{path}: [optimal.min_time]", system, mt["model"], mt["case"], mt["limits_tm"])
        arm, case = build_model(system, mt["model"]), make_case(mt["case"])
        dropped: dict[str, str] = {}
        base = optimal.baseline_motions(arm, case.start, case.move, mt["limits_tm"], target_f1(arm, case), dropped)
        if mt["rms_of"] not in base:
            why = f" ({dropped[mt['rms_of']]})" if mt["rms_of"] in dropped else ""
            raise TaperarmError(f"{path}: [optimal.min_time]: rms_of = {mt['rms_of']!r} is no baseline at limits_tm = "
                                f"{mt['limits_tm']:g} s{why} (baselines: {', '.join([*base, *dropped])})")


def _mesh_factors(name: str, system_name: str, factors) -> None:
    """The mesh section's multiples of the system file's elements per link: integers increasing from 1, at least
    two, every refined mesh within the element caps."""
    if (not isinstance(factors, list) or len(factors) < 2 or factors[0] != 1
            or not all(isinstance(f, int) and not isinstance(f, bool) for f in factors)
            or any(b <= a for a, b in zip(factors, factors[1:]))):
        raise TaperarmError(f"{name}: factors must be integers increasing from 1, at least two, got {factors!r}")
    counts = load_system(system_name).element_counts
    try:
        check_elements(*(factors[-1] * n for n in counts), where="factors: ")
    except TaperarmError as exc:
        raise TaperarmError(f"{name}: {exc}") from None


def _check_section(path, where: str, section) -> None:
    """Refuse, before any work, the settings the sections would fail on after it (or that would exhaust the
    machine): a seed that is not an integer, element counts that are not a pair within the caps, a parameter
    name a fit cannot fit, a signal trapezoid infeasible at its tm, a motion time with no feasible trapezoid for
    an optimal profile's default limits, a run beyond the transient caps, optimal-control settings
    :class:`taperarm.optimal.OcpSettings` refuses (:func:`_check_optimal`)."""
    name = f"{path}: [{where}]"
    if where == "modal":
        try:
            parse_element_counts(tuple(section["continuum_elements"]), 2)
        except TaperarmError as exc:
            raise TaperarmError(f"{name}: continuum_elements: {exc}") from None
    elif where == "loop":
        seed = section["seed"]
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise TaperarmError(f"{name}: seed must be an integer >= 0, got {seed!r}")
        _fit(name, section["system"], section["fit"], damping=True)
        _transient_size(name, section["system"], section["tm"], section["tres"])
        _trapezoid_feasible(name, section["system"], section["model"], section["case"], section["tm"])
    elif where == "transient":
        _signal_profiles(name, section)
    elif where == "mesh":
        _mesh_factors(name, section["system"], section["factors"])
    elif where == "optimal":
        from taperarm.optimal import OcpSettings  # casadi's problems: imported only for an optimal section

        settings = section["settings"]
        try:
            OcpSettings(**settings)
        except TypeError:
            raise TaperarmError(f"{name}: settings: unknown key in {settings!r} (the fields of "
                                "taperarm.optimal.OcpSettings)") from None
        except TaperarmError as exc:
            raise TaperarmError(f"{name}: settings: {exc}") from None
        runs = [*section["tm"], section.get("min_time", {}).get("limits_tm"), section.get("robust", {}).get("tm")]
        for tm in (t for t in runs if t is not None):
            _transient_size(name, section["system"], tm, section["tres"])
        _check_optimal(path, section, settings)
    elif where == "calibration":
        for i, entry in enumerate(section, 1):
            try:
                parse_measurements(entry["measured"])
            except TaperarmError as exc:
                raise TaperarmError(f"{path}: [[calibration]] entry {i}: measured: {exc}") from None
            _fit(f"{path}: [[calibration]] entry {i}", entry["system"], entry["fit"], damping=False)


#: the settings whose values name a system, a model, a case, a step of the frequency map or a seed: checked as the
#: commands check them (the other values: by their kind, below)
_SYSTEM_KEYS = {"system", "systems", "map_system", "signal_system"}
_MODEL_KEYS = {"model", "models", "signal_model", "figure_models"}
_CASE_KEYS = {"case", "cases", "record_cases"}
#: the lists a section computes over (an empty figure list only leaves its figures out)
_NON_EMPTY = {"systems", "continuum_elements", "record_cases", "fit", "models", "cases", "tm"}


def _check_values(path, where: str, given, packaged) -> None:
    """Refuse, before any work, a settings value of another kind than the packaged one's (a number, a string, true
    or false, a list of them), a number that is not finite, not positive where the packaged one is (not
    negative for a seed), and a system, model, case or map step the commands would refuse."""
    if isinstance(packaged, list) and packaged and isinstance(packaged[0], dict):  # [[calibration]]
        for i, entry in enumerate(given, 1):
            _check_values(path, f"[[{where}]] entry {i}", entry, packaged[0])
        return
    for key, value in given.items():
        ref = packaged.get(key)
        name = f"{path}: {where if where.startswith('[') else f'[{where}]'}: {key}"
        if isinstance(ref, dict):
            if key != "settings":
                _check_values(path, f"{where}.{key}", value, ref)
            continue
        items, refs = (value, ref) if isinstance(ref, list) else ([value], [ref])
        if isinstance(ref, list) and not isinstance(value, list):
            raise TaperarmError(f"{name} must be a list, got {value!r}")
        if key in _NON_EMPTY and not value:  # the section would compute nothing, or fail on it
            raise TaperarmError(f"{name} must not be empty, got {value!r}")
        kind = refs[0] if refs else None
        for item in items:
            if isinstance(kind, bool):
                ok = isinstance(item, bool)
            elif isinstance(kind, (int, float)):
                ok = finite_number(item) is not None and (item > 0 if kind > 0 and key != "seed" else item >= 0)
            elif isinstance(kind, str):
                ok = isinstance(item, str)
            else:
                ok = True
            if not ok:
                what = ("true or false" if isinstance(kind, bool) else "a string" if isinstance(kind, str) else
                        "a finite number" + (" > 0" if isinstance(kind, (int, float)) and kind > 0 and key != "seed"
                                             else " >= 0"))
                raise TaperarmError(f"{name} must be {what}{' (each)' if isinstance(ref, list) else ''}, "
                                    f"got {value!r}")
            if key in _SYSTEM_KEYS:
                try:  # every section computes the thesis's two-link arm
                    load_system(item).require_two_links("the study of reproduce")
                except TaperarmError as exc:
                    raise TaperarmError(f"{name}: {exc}") from None
            elif key in _MODEL_KEYS and item not in MODELS:
                raise TaperarmError(f"{name}: unknown model {item!r} (choose from {', '.join(MODELS)})")
            elif key in _CASE_KEYS and item not in CASE_NAMES:
                raise TaperarmError(f"{name}: unknown case {item!r} (choose from {', '.join(CASE_NAMES)})")
        if key == "map_step_deg":
            try:
                map_grid_deg(value)
            except TaperarmError as exc:
                raise TaperarmError(f"{name}: {exc}") from None


def _check_layout(path, where: str, given, packaged) -> None:
    """Refuse a settings table whose keys differ from the packaged one's: an unknown key, a missing setting
    (a sub-table may be left out: it is then not computed), or a table where a value belongs (and back)."""

    if isinstance(packaged, list):  # an array of tables ([[calibration]]): every entry like the packaged ones
        if not isinstance(given, list) or not all(isinstance(x, dict) for x in given):
            raise TaperarmError(f"{path}: [[{where}]] must be an array of tables")
        allowed = set().union(*(x.keys() for x in packaged))
        required = set.intersection(*(set(x) for x in packaged))
        for i, entry in enumerate(given, 1):
            for key in sorted(set(entry) - allowed):
                raise TaperarmError(f"{path}: [[{where}]] entry {i}: unknown key {key!r}")
            for key in sorted(required - set(entry)):
                raise TaperarmError(f"{path}: [[{where}]] entry {i}: missing key {key!r}")
        return
    if not isinstance(given, dict):
        raise TaperarmError(f"{path}: {where} must be a table")
    for key in sorted(set(given) - set(packaged)):
        raise TaperarmError(f"{path}: [{where}]: unknown key {key!r} (allowed: {', '.join(sorted(packaged))})")
    for key, value in packaged.items():
        if key not in given:
            if not isinstance(value, dict):
                raise TaperarmError(f"{path}: [{where}]: missing key {key!r}")
        elif isinstance(value, dict) and key != "settings":
            _check_layout(path, f"{where}.{key}", given[key], value)
        elif isinstance(given[key], dict) != isinstance(value, dict):
            raise TaperarmError(f"{path}: [{where}]: {key!r} must be {'a table' if isinstance(value, dict) else 'a value'}")


def _message(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def report_target(out, failed: bool) -> Path:
    """Where this run's report goes: ``out``; for a run with failures, ``<out>.incomplete`` when ``out`` holds a
    complete report (which an incomplete run never replaces).  Both are checked before any work."""
    out = Path(out)
    manifest = check_output_directory(out)
    if failed and manifest is not None and manifest.get("complete", False):
        beside = out.with_name(out.name + ".incomplete")
        check_output_directory(beside)
        return beside
    return out


def reproduce(out, workers: int | None = None, quiet: bool = False, optimal: bool = True,
              config: dict | None = None) -> dict:
    """Write the report; returns {"seconds", "sections": {name: seconds}, "files", "out" (where it went),
    "complete", "failed": ["item: message", ...]}.  See the module docstring for incomplete runs.  ``config``:
    the settings (default the packaged ones), checked as a settings file is (:func:`check_config`); ``workers``
    an integer 1 to ``MAX_WORKERS`` (None: all cores); ``quiet`` and ``optimal`` bools."""
    cfg = load_config() if config is None else check_config(config)
    out = file_path("output folder", out)
    check_workers(workers)
    check_flag("quiet", quiet)
    check_flag("optimal", optimal)
    report_target(out, failed=True)  # both possible places, before any work
    workers = worker_count(workers)
    t0 = time.perf_counter()
    opt_tasks = report_optimal.tasks(cfg["optimal"]) if optimal and "optimal" in cfg else []
    opt_pool = task_pool(workers) if opt_tasks else None
    pool = executor(workers)
    timings: dict = {}
    failed: list[str] = []
    interrupted = False
    try:
        opt_async = [(t, opt_pool.apply_async(report_optimal.compute_case, (t,))) if opt_pool else (t, None)
                     for t in opt_tasks]
        futures, started = {}, {}

        def submit(name, fn, *args):
            started[name] = time.perf_counter()
            futures[name] = pool.submit(fn, *args)

        if "calibration" in cfg:
            submit("calibration", report_calibration.compute, cfg["calibration"])
        if "modal" in cfg:
            submit("modal", report_modal.compute, cfg["modal"])
        if "errata" in cfg:
            submit("errata", report_errata.compute)
        if "loop" in cfg:
            submit("loop", report_loop.compute, cfg["loop"])
        if "mesh" in cfg:
            submit("mesh", report_mesh.compute, cfg["mesh"])
        results: dict = {}
        total = len(futures) + ("transient" in cfg) + len(opt_tasks)
        with Progress(total, "reproduce", quiet=quiet) as bar:
            if "transient" in cfg and "calibration" not in cfg:
                submit("transient", report_transient.compute, cfg["transient"], {})
            pending = dict(futures)
            while pending:
                done, _ = cf.wait(list(pending.values()), return_when=cf.FIRST_COMPLETED)
                for name in [n for n, f in pending.items() if f in done]:
                    try:
                        results[name] = pending.pop(name).result()
                    except Exception as exc:  # noqa: BLE001 - the report and the summary state the failure
                        results[name] = exc
                        failed.append(f"{name}: {_message(exc)}")
                    timings[name] = time.perf_counter() - started[name]
                    state = "FAILED" if isinstance(results[name], BaseException) else "done"
                    bar.advance(f"{name} {state} ({timings[name]:.1f} s)")
                    if name == "calibration" and "transient" in cfg:
                        if isinstance(results[name], BaseException):
                            results["transient"] = RuntimeError("not computed: the calibration failed")
                            failed.append("transient: not computed: the calibration failed")
                            bar.advance("transient FAILED")
                            continue
                        calibrated = report_calibration.calibrated_systems(results["calibration"])
                        submit("transient", report_transient.compute, cfg["transient"], calibrated)
                        pending["transient"] = futures["transient"]
            opt_results = []
            for task, handle in opt_async:
                outcome = _optimal_outcome(task, handle)
                opt_results.append(outcome)
                label = report_optimal.task_label(task)
                if isinstance(outcome, BaseException):
                    failed.append(f"optimal {label}: {_message(outcome)}")
                bar.advance(f"optimal {label} {'FAILED' if isinstance(outcome, BaseException) else 'done'}")
        if opt_async:
            timings["optimal"] = time.perf_counter() - t0
        t_render = time.perf_counter()
        target = report_target(out, bool(failed))
        with staged_directory(target, {"taperarm": _version(), "complete": not failed, "failed": failed}) as stage:
            report = Report(stage, "taperarm: the study of the thesis, reproduced")
            report.text(_preamble())
            if failed:
                report.text(f"**INCOMPLETE: {len(failed)} item(s) FAILED** — " + "; ".join(f"`{f}`" for f in failed))
            for name, render in (("modal", report_modal.render), ("errata", report_errata.render),
                                 ("calibration", report_calibration.render), ("transient", report_transient.render),
                                 ("mesh", report_mesh.render), ("loop", report_loop.render)):
                if name not in cfg:
                    continue
                if isinstance(results[name], BaseException):
                    report.heading(SECTIONS[name])
                    report.text(f"**FAILED**: `{_message(results[name])}`")
                else:
                    render(report, results[name])
            if optimal and "optimal" in cfg:
                report_optimal.render(report, cfg["optimal"], opt_results)
            else:
                report.heading("Optimal motion profiles")
                report.text("Not in this report: " + ("left out by --no-optimal." if not optimal
                                                      else "not in the settings."))
            timings["render"] = time.perf_counter() - t_render
            seconds = time.perf_counter() - t0
            report.text(_timings(timings, seconds, workers))
            report.save()
            files = list(report.files)
    except BaseException:
        interrupted = True  # Ctrl-C or an error: the workers' running tasks are not waited for
        raise
    finally:
        if interrupted:
            stop(pool)
        else:
            pool.shutdown(wait=True, cancel_futures=True)
        if opt_pool is not None:
            opt_pool.terminate()
            opt_pool.join()
    return {"seconds": seconds, "sections": timings, "files": files, "out": str(target), "complete": not failed,
            "failed": failed}


def _optimal_outcome(task, handle):
    """The case's result, or the exception it raised (reported as FAILED, never hidden)."""
    try:
        if handle is None:
            return report_optimal.compute_case(task)
        return handle.get()
    except Exception as exc:  # noqa: BLE001 - the report states the failure
        return exc


def _version() -> str:
    return taperarm.__version__


def _preamble() -> str:
    return (f"Generated by `taperarm reproduce` (taperarm {taperarm.__version__}); every number below is computed by this "
            "run, except the columns marked *published* / *thesis*, which are the thesis's printed values "
            "(`runtime/taperarm/data/thesis_tables.toml`).  Settings: `runtime/taperarm/data/reproduce.toml`.")


def _timings(timings: dict, seconds: float, workers: int) -> str:
    parts = ", ".join(f"{k} {v:.1f} s" for k, v in timings.items())
    return f"\n---\nWall time {seconds:.1f} s on {workers} worker process(es) ({parts})."
