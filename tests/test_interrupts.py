"""Interrupts and concurrent runs: Ctrl-C and SIGTERM end a command in one line with its outputs complete or as
they were and no scratch left; ``kill -9`` leaves scratch that the next write of the same output removes (and
nothing of the user's); pool workers never outlive their process; two reports into one folder at once end with
one complete report.  The commands run in child processes (``python -c``) that signal when they are inside the
moment under test, so no test depends on how long a computation takes."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from taperarm.core import files
from taperarm.core.files import write_text_atomic, written_by_taperarm
from taperarm.study.report.document import MANIFEST, staged_directory

from test_sweep import GRID  # the sweep mechanics' grid



def _child(code: str, cwd: Path, **popen):
    """A Python child running ``code`` in ``cwd`` (this session's state folder, the package importable)."""
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, env=dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def _wait_for(proc, word: str, timeout: float = 30.0) -> None:
    """Read the child's stdout until the line ``word``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.strip() == word:
            return
        if not line and proc.poll() is not None:
            break
    proc.kill()
    raise AssertionError(f"the child never printed {word!r}: {proc.communicate()[1][-2000:]}")


def _finish(proc, timeout: float = 20.0):
    """(exit code, stdout, stderr) of the child; one that does not end in ``timeout`` seconds is killed with its
    process group (a child made with ``start_new_session``: its workers too, which would hold its pipes)."""
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            proc.kill()
        out, err = proc.communicate(timeout=10)
        raise AssertionError(f"the child did not end within {timeout} s: {err[-2000:]}") from None
    return proc.returncode, out, err


def _ended(pid: int) -> bool:
    """True when the process ``pid`` is gone or a zombie (it ran its last instruction)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


#: a command whose run writes its --csv atomically and waits inside the write (the moment of a torn file)
IN_A_WRITE = """
    import sys, time
    from taperarm.cli import main
    from taperarm.commands import simulate
    from taperarm.core.files import atomic_path

    def run(args):
        with atomic_path(args.csv) as tmp:
            tmp.write_text("half of a ")
            print("ready", flush=True)
            time.sleep(60)
        return 0

    simulate.run = run
    sys.exit(main(["simulate", "--csv", "out.csv"]))
"""


@pytest.mark.parametrize("sig, code, word", [(signal.SIGTERM, 143, "terminated"),
                                             (signal.SIGINT, 130, "interrupted")])
def test_a_signal_in_a_write_is_one_line_and_leaves_the_old_file(tmp_path, sig, code, word):
    write_text_atomic(tmp_path / "out.csv", "old,complete\n")
    proc = _child(IN_A_WRITE, tmp_path)
    _wait_for(proc, "ready")
    proc.send_signal(sig)
    rc, out, err = _finish(proc)
    assert (rc, err) == (code, f"taperarm: {word}\n")
    assert (tmp_path / "out.csv").read_text() == "old,complete\n"
    assert _hidden(tmp_path) == []  # the temporary file is gone
    assert written_by_taperarm(tmp_path / "out.csv")  # a rerun may still replace it


def test_an_interrupt_during_the_start_up_imports_is_one_line(tmp_path):
    # Ctrl-C while the sub-commands are being imported (the first half second of every command)
    proc = _child("""
        import sys

        class Interrupt:
            def find_spec(self, name, path=None, target=None):
                if name == "taperarm.commands._common":
                    raise KeyboardInterrupt

        sys.meta_path.insert(0, Interrupt())
        from taperarm.cli import main
        sys.exit(main(["simulate", "--help"]))
    """, tmp_path)
    rc, out, err = _finish(proc)
    assert (rc, out, err) == (130, "", "taperarm: interrupted\n")


@pytest.mark.parametrize("sig, code, word", [(signal.SIGTERM, 143, "terminated"),
                                             (signal.SIGINT, 130, "interrupted")])
def test_an_interrupt_a_library_turns_into_an_error_is_still_an_interrupt(tmp_path, sig, code, word):
    # CasADi turns the KeyboardInterrupt of a callback of IPOPT into a failed solve ("IPOPT failed ...: exit 2)
    proc = _child(f"""
        import os, sys
        from taperarm.cli import main
        from taperarm.commands import optimize
        from taperarm.core.errors import TaperarmError

        def run(args):
            try:
                os.kill(os.getpid(), {int(sig)})
            except KeyboardInterrupt:
                raise TaperarmError("IPOPT failed (min_energy): NonIpopt_Exception_Thrown") from None
            return 0

        optimize.run = run
        sys.exit(main(["optimize"]))
    """, tmp_path)
    rc, out, err = _finish(proc)
    assert (rc, out, err) == (code, "", f"taperarm: {word}\n")


def test_an_interrupt_after_the_rename_still_records_the_file(tmp_path, monkeypatch):
    # a signal between the rename and the journal entry: the file in place is one of ours, not refused next time
    from taperarm.core.errors import Terminated

    path = tmp_path / "out.csv"
    real = files.record_written

    def record_after_a_signal(p):
        os.kill(os.getpid(), signal.SIGTERM)
        real(p)

    def terminate(signum, frame):
        raise Terminated()

    # another thread of the process (a pool's, BLAS's) may be the one the signal is delivered to
    release = threading.Event()
    threading.Thread(target=release.wait, daemon=True).start()
    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        monkeypatch.setattr(files, "record_written", record_after_a_signal)
        with pytest.raises(Terminated):
            write_text_atomic(path, "new\n")
    finally:
        signal.signal(signal.SIGTERM, previous)
        release.set()
    assert path.read_text() == "new\n" and written_by_taperarm(path)
    assert _hidden(tmp_path) == []


KILLED_IN_A_WRITE = """
    import os, signal
    from taperarm.core.files import atomic_path

    with atomic_path("out.csv") as tmp:
        tmp.write_text("half of a ")
        os.kill(os.getpid(), signal.SIGKILL)
"""


def test_scratch_a_kill_left_is_removed_by_the_next_write(tmp_path):
    write_text_atomic(tmp_path / "out.csv", "old\n")
    mine = [".out.csv.notes.csv", ".out.csv.taperarm-tmp.mine", ".other.csv.taperarm-tmp.abcdefgh.csv"]
    for name in mine:  # the user's files of look-alike names: never touched
        (tmp_path / name).write_text("the user's\n")
    for _ in range(2):
        assert _finish(_child(KILLED_IN_A_WRITE, tmp_path))[0] == -signal.SIGKILL
    left = [n for n in _hidden(tmp_path) if n not in mine]
    assert len(left) == 1 and left[0].startswith(".out.csv.taperarm-tmp.")  # the second run removed the first's
    assert (tmp_path / "out.csv").read_text() == "old\n"
    write_text_atomic(tmp_path / "out.csv", "new\n")
    assert _hidden(tmp_path) == sorted(mine) and (tmp_path / "out.csv").read_text() == "new\n"
    assert all((tmp_path / n).read_text() == "the user's\n" for n in mine)


def test_the_scratch_of_a_running_write_is_kept(tmp_path):
    proc = _child("""
        import time
        from taperarm.core.files import atomic_path

        with atomic_path("out.csv") as tmp:
            tmp.write_text("slow")
            print("ready", flush=True)
            time.sleep(60)
    """, tmp_path)
    try:
        _wait_for(proc, "ready")
        running = _hidden(tmp_path)
        write_text_atomic(tmp_path / "out.csv", "other\n")
        assert _hidden(tmp_path) == running and len(running) == 1
    finally:
        proc.kill()
        proc.communicate()


def test_no_home_directory_makes_no_folder_named_tilde(tmp_path, monkeypatch):
    # a container user without a home (no HOME, no passwd entry): no "~" folder in the working directory
    for name in ("TAPERARM_STATE_DIR", "XDG_STATE_HOME", "HOME"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(os.path, "expanduser", lambda p: p)
    monkeypatch.chdir(tmp_path)
    write_text_atomic("out.csv", "x\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    with pytest.raises(files.TaperarmError, match="TAPERARM_STATE_DIR"):
        files.check_output_path("out.csv")  # not one of ours as far as taperarm can tell: refused, saying why


def test_a_report_signalled_while_staged_leaves_the_old_report(tmp_path):
    settings = tmp_path / "settings.toml"
    settings.write_text("[errata]\n")
    run = ["reproduce", "--out", str(tmp_path / "rep"), "--config", str(settings), "--quiet", "--workers", "1"]
    from taperarm.cli import main
    assert main(run) == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "rep").iterdir()}
    proc = _child(f"""
        import sys, time
        from taperarm.cli import main
        from taperarm.study.report.document import Report

        def save(self):
            print("ready", flush=True)
            time.sleep(60)

        Report.save = save
        sys.exit(main({run!r}))
    """, tmp_path)
    _wait_for(proc, "ready")
    proc.send_signal(signal.SIGTERM)
    rc, out, err = _finish(proc)
    assert (rc, err) == (143, "taperarm: terminated\n")
    assert {p.name: p.read_bytes() for p in (tmp_path / "rep").iterdir()} == before
    assert _hidden(tmp_path) == []


KILLED_WHILE_STAGED = """
    import os, signal
    from taperarm.study.report.document import staged_directory

    with staged_directory("rep", {"complete": True}) as stage:
        (stage / "report.md").write_text("half")
        os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_staging_folder_a_kill_left_is_removed_by_the_next_report(tmp_path):
    with staged_directory(tmp_path / "rep", {"complete": True}) as stage:
        (stage / "report.md").write_text("old\n")
    (tmp_path / ".rep.mine").mkdir()  # the user's: kept
    assert _finish(_child(KILLED_WHILE_STAGED, tmp_path))[0] == -signal.SIGKILL
    assert len([n for n in _hidden(tmp_path) if n.startswith(".rep.taperarm-stage.")]) == 1
    assert (tmp_path / "rep" / "report.md").read_text() == "old\n"
    with staged_directory(tmp_path / "rep", {"complete": True}) as stage:
        (stage / "report.md").write_text("new\n")
    assert _hidden(tmp_path) == [".rep.mine"]
    assert (tmp_path / "rep" / "report.md").read_text() == "new\n"


def test_reports_into_one_folder_at_once_end_complete(tmp_path):
    # four writers replacing one report as fast as they can, and a reader that must always find a complete one
    writer = """
        import os, sys
        from taperarm.study.report.document import staged_directory

        failures = 0
        for i in range(100):
            try:
                with staged_directory("rep", {"complete": True}) as stage:
                    (stage / "report.md").write_text(f"{os.getpid()} {i}\\n")
                    (stage / "table.csv").write_text(f"{os.getpid()},{i}\\n")
            except Exception as exc:
                failures += 1
                print(type(exc).__name__, exc, file=sys.stderr)
        print(failures)
    """
    reader = """
        import json, os, sys, time
        print("ready", flush=True)
        seen = missing = torn = 0
        end = time.monotonic() + 60
        while not os.path.exists("done") and time.monotonic() < end:
            try:
                names = sorted(os.listdir("rep"))
            except FileNotFoundError:
                if seen:
                    missing += 1
                continue
            if not names:
                continue
            seen += 1
            try:  # the files of one folder (a reader of a report opens the folder once, then its files)
                folder = os.open("rep", os.O_RDONLY)
            except FileNotFoundError:
                missing += 1
                continue
            def read(name):
                fd = os.open(name, os.O_RDONLY, dir_fd=folder)
                try:
                    return os.read(fd, 1 << 16).decode()
                finally:
                    os.close(fd)

            try:
                stamp = json.loads(read(".taperarm-report.json"))
                report, table = read("report.md"), read("table.csv")
            except FileNotFoundError:  # the folder replaced, and being removed, while it was read
                continue
            finally:
                os.close(folder)
            if stamp["files"] != ["report.md", "table.csv"] or report.split() != table.strip().split(","):
                torn += 1
        print(seen, missing, torn)
    """
    with staged_directory(tmp_path / "rep", {"complete": True}) as stage:
        (stage / "report.md").write_text("0 0\n")
        (stage / "table.csv").write_text("0,0\n")
    watcher = _child(reader, tmp_path)
    _wait_for(watcher, "ready")
    writers = [_child(writer, tmp_path) for _ in range(4)]
    results = [_finish(w, timeout=60) for w in writers]
    (tmp_path / "done").write_text("")
    seen, missing, torn = map(int, _finish(watcher)[1].split())
    assert [r[1].strip() for r in results] == ["0"] * 4, [r[2][-500:] for r in results]
    assert seen > 0 and (missing, torn) == (0, 0)
    assert _hidden(tmp_path) == []
    stamp = json.loads((tmp_path / "rep" / MANIFEST).read_text())
    assert stamp["files"] == ["report.md", "table.csv"]


def test_a_terminated_sweep_stops_its_workers_and_resumes(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    out = tmp_path / "r.csv"
    proc = _child(f"""
        import sys
        from taperarm.cli import main
        sys.exit(main(["sweep", {str(grid)!r}, "--out", {str(out)!r}, "--workers", "2", "--chunk", "1",
                       "--quiet"]))
    """, tmp_path, start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and out.read_text().count("\n") >= 3:  # the header and two rows: the workers run
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the sweep finished before it could be stopped"
        workers = [int(p) for p in subprocess.run(["ps", "-o", "pid=", "--ppid", str(proc.pid)],
                                                  capture_output=True, text=True).stdout.split()]
        proc.send_signal(signal.SIGTERM)
        rc, _, err = _finish(proc)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of this test's processes
        except ProcessLookupError:
            pass
    assert (rc, err) == (143, "taperarm: terminated\n")
    assert workers and all(_wait_ended(pid) for pid in workers)
    from taperarm.cli import main
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    rows = [int(line.split(",")[0]) for line in out.read_text().splitlines()[1:]]
    assert sorted(rows) == list(range(16))  # none lost, none twice


def _wait_ended(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if _ended(pid):
            return True
        time.sleep(0.02)
    return False


def test_pool_workers_end_with_the_process_that_made_them(tmp_path):
    # kill -9 of the main process alone (not its group): its workers must not stay behind, idle, forever
    proc = _child("""
        import os, signal, time
        from taperarm.core.pools import executor, task_pool

        pool = executor(2)
        pids = set()
        while len(pids) < 2:
            pids |= {f.result() for f in [pool.submit(os.getpid) for _ in range(8)]}
        other = task_pool(1)
        pids.add(other.apply(os.getpid))
        print(" ".join(map(str, sorted(pids))), flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
    """, tmp_path, start_new_session=True)
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        proc.wait(timeout=20)
        assert len(pids) == 3
        alive = [pid for pid in pids if not _wait_ended(pid)]
        assert alive == []
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.communicate()


def test_a_pool_worker_dies_of_sigterm_even_under_the_cli_handler():
    import taperarm.cli as cli
    from taperarm.core.pools import executor, stop

    previous = cli._install_handlers()
    pool = executor(2)
    try:
        pid = pool.submit(os.getpid).result()
        sleeping = pool.submit(time.sleep, 30)
        time.sleep(0.1)
        for worker in list(pool._processes):
            os.kill(worker, signal.SIGTERM)
        try:
            sleeping.result(timeout=10)
            caught = None
        except BaseException as exc:  # noqa: BLE001 - a Terminated sent back by the worker must not end pytest
            caught = exc
        # the pool is broken (its worker died), not a Terminated raised in the worker and sent back as a result
        assert isinstance(caught, Exception) and not isinstance(caught, KeyboardInterrupt), caught
        assert _wait_ended(pid)
    finally:
        stop(pool)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def test_files_written_into_a_staging_folder_do_not_wait_for_its_lock(tmp_path):
    # a report's figures are written atomically into the staging folder that this process holds locked
    start = time.monotonic()
    with staged_directory(tmp_path / "rep", {"complete": True}) as stage:
        write_text_atomic(stage / "f1_map.csv", "x\n")
        with files.folder_lock(tmp_path) as held:  # and a lock this thread holds is not taken twice
            assert held
            write_text_atomic(tmp_path / "other.csv", "y\n")
    assert time.monotonic() - start < 2.0
    assert sorted(p.name for p in (tmp_path / "rep").iterdir()) == [MANIFEST, "f1_map.csv"]


def test_a_sweep_interrupted_before_its_record_is_written_resumes(tmp_path, monkeypatch):
    # Ctrl-C (or kill -9) just after the results file is made, before <out>.sweep.json: the file is the sweep's
    import taperarm.study.sweep.store as store
    from taperarm.study.sweep.grid import grid_from_dict
    from taperarm.study.sweep.run import run_sweep

    grid = grid_from_dict({"system": "sy1", "outputs": ["f1"], "axes": {"case": ["FF", "FR"]}})
    real = store.write_text_atomic

    def interrupted(path, text):
        if str(path).endswith(".sweep.json"):
            raise KeyboardInterrupt
        real(path, text)

    for out in (tmp_path / "r.csv", tmp_path / "r.parquet"):
        monkeypatch.setattr(store, "write_text_atomic", interrupted)
        with pytest.raises(KeyboardInterrupt):
            run_sweep(grid, out, workers=1, quiet=True)
        monkeypatch.setattr(store, "write_text_atomic", real)
        s = run_sweep(grid, out, workers=1, quiet=True)
        assert (s.total, s.computed) == (2, 2)
        assert sorted(r["row"] for r in store.read_results(out)) == [0, 1]


def test_a_sweep_that_looked_before_another_made_the_journal_does_not_replace_it(tmp_path, monkeypatch):
    # two sweeps into one new --out at once: the second found no file, the first made it meanwhile
    import taperarm.study.sweep.store as store
    from taperarm.study.sweep.grid import grid_from_dict

    grid = grid_from_dict({"system": "sy1", "outputs": ["f1"], "axes": {"case": ["FF", "FR"]}})
    out = tmp_path / "r.csv"
    first = store.ResultStore(out, grid, grid.base_system())
    try:
        inode = out.stat().st_ino
        real = Path.exists
        monkeypatch.setattr(Path, "exists", lambda self: False if self == out else real(self))
        with pytest.raises(files.TaperarmError, match="another taperarm sweep is writing into it"):
            store.ResultStore(out, grid, grid.base_system())
        monkeypatch.undo()
        assert out.stat().st_ino == inode  # one journal: the rows of both would not go to two files
    finally:
        first.close()
