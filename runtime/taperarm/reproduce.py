"""``taperarm reproduce`` / ``make reproduce``: the whole study in one report.

Sections (settings in ``reproduce.toml``): Tables 5.1-5.3 and the f1 map (:mod:`taperarm.report_modal`), the
thesis errata and their effect (:mod:`taperarm.report_errata`), model updating on Exp-1 and Exp-3
(:mod:`taperarm.report_calibration`), Tables 5.10, 5.11, 5.13 with RMS-against-k and signal figures
(:mod:`taperarm.report_transient`, using the calibrated systems), and the optimal profiles against the
trapezoids and shapers (:mod:`taperarm.report_optimal`, when :mod:`taperarm.optimal` is available).

The sections' computations run on a local process pool (``workers``); the optimal-profile cases, the long
ones, start first on a pool of their own that is terminated at ``[optimal] budget_s`` (a case not finished by
then is reported as not computed, so ``make reproduce`` stays under 3 minutes).  Rendering happens in this
process, into a staging directory that replaces ``out`` only when everything succeeded
(:func:`taperarm.report_doc.staged_directory`).  Progress on stderr.
"""
from __future__ import annotations

import concurrent.futures as cf
import importlib.util
import multiprocessing
import os
import time
import tomllib
from importlib import resources
from pathlib import Path

from . import report_calibration, report_errata, report_modal, report_transient
from .progress import Progress
from .report_doc import Report, check_output_directory, staged_directory


def load_config() -> dict:
    return tomllib.loads(resources.files("taperarm").joinpath("reproduce.toml").read_text())


def optimal_available() -> bool:
    return importlib.util.find_spec("taperarm.optimal") is not None


def _pool(workers: int):
    if workers <= 1:
        return None
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)


class _Inline:
    """The executor interface, running each task at submission (workers = 1)."""

    def submit(self, fn, *args):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - re-raised by fut.result()
            fut.set_exception(exc)
        return fut

    def shutdown(self, *a, **k):
        pass


def reproduce(out, workers: int | None = None, quiet: bool = False, optimal: bool = True) -> dict:
    """Write the report to ``out``; returns {"seconds": wall time, "sections": {name: seconds}, "files": [...]}."""
    cfg = load_config()
    check_output_directory(out)
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    opt_mod = None
    if optimal and optimal_available():
        from . import report_optimal as opt_mod
    opt_tasks = opt_mod.tasks(cfg["optimal"]) if opt_mod else []
    opt_pool = _optimal_pool(workers) if opt_tasks else None
    pool = _pool(workers) or _Inline()
    timings: dict = {}
    try:
        opt_async = [(t, opt_pool.apply_async(opt_mod.compute_case, (t,))) if opt_pool else (t, None)
                     for t in opt_tasks]
        futures, started = {}, {}

        def submit(name, fn, *args):
            started[name] = time.perf_counter()
            futures[name] = pool.submit(fn, *args)

        submit("calibration", report_calibration.compute, cfg["calibration"])
        submit("modal", report_modal.compute, cfg["modal"])
        submit("errata", report_errata.compute)
        results: dict = {}
        with Progress(len(futures) + 1 + len(opt_tasks), "reproduce", quiet=quiet) as bar:
            pending = dict(futures)
            while pending:
                done, _ = cf.wait(list(pending.values()), return_when=cf.FIRST_COMPLETED)
                for name in [n for n, f in pending.items() if f in done]:
                    results[name] = pending.pop(name).result()
                    timings[name] = time.perf_counter() - started[name]
                    bar.advance(f"{name} ({timings[name]:.1f} s)")
                    if name == "calibration":
                        calibrated = report_calibration.calibrated_systems(results["calibration"])
                        submit("transient", report_transient.compute, cfg["transient"], calibrated)
                        pending["transient"] = futures["transient"]
            budget = float(cfg["optimal"]["budget_s"])
            opt_results = []
            for task, handle in opt_async:
                opt_results.append(_optimal_outcome(task, handle, opt_mod, t0 + budget))
                bar.advance(f"optimal {opt_mod.task_label(task)}")
        if opt_async:
            timings["optimal"] = time.perf_counter() - t0
        t_render = time.perf_counter()
        with staged_directory(out) as stage:
            report = Report(stage, "taperarm: the study of the thesis, reproduced")
            report.text(_preamble())
            report_modal.render(report, results["modal"])
            report_errata.render(report, results["errata"])
            report_calibration.render(report, results["calibration"])
            report_transient.render(report, results["transient"])
            if opt_mod is not None:
                opt_mod.render(report, cfg["optimal"], opt_results)
            else:
                report.heading("Optimal motion profiles")
                report.text("Not in this report: " + ("`taperarm.optimal` is not installed in this tree (issue 5)."
                                                      if optimal else "left out by --no-optimal."))
            timings["render"] = time.perf_counter() - t_render
            seconds = time.perf_counter() - t0
            report.text(_timings(timings, seconds, workers))
            report.save()
            files = list(report.files)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        if opt_pool is not None:
            opt_pool.terminate()
            opt_pool.join()
    return {"seconds": seconds, "sections": timings, "files": files, "out": str(Path(out))}


def _optimal_pool(workers: int):
    """A separate pool for the optimal-profile cases (multiprocessing.Pool: it can be terminated when a case
    overruns the time budget)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    return (ctx or multiprocessing).Pool(processes=max(1, workers))


def _optimal_outcome(task, handle, opt_mod, deadline: float):
    """The case's result, or the exception it raised, or a TimeoutError past the budget (reported, never hidden)."""
    try:
        if handle is None:
            return opt_mod.compute_case(task)
        return handle.get(timeout=max(0.0, deadline - time.perf_counter()))
    except multiprocessing.TimeoutError:
        return TimeoutError(f"{opt_mod.task_label(task)}: not finished within the time budget of the report "
                            f"(reproduce.toml [optimal] budget_s)")
    except Exception as exc:  # noqa: BLE001 - the report states the failure
        return exc


def _preamble() -> str:
    from . import __version__

    return (f"Generated by `taperarm reproduce` (taperarm {__version__}); every number below is computed by this "
            "run, except the columns marked *published* / *thesis*, which are the thesis's printed values "
            "(`runtime/taperarm/thesis_tables.toml`).  Settings: `runtime/taperarm/reproduce.toml`.")


def _timings(timings: dict, seconds: float, workers: int) -> str:
    parts = ", ".join(f"{k} {v:.1f} s" for k, v in timings.items())
    return f"\n---\nWall time {seconds:.1f} s on {workers} worker process(es) ({parts})."
