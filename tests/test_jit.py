"""The one compile cache (taperarm.core.jit): a compiled loop loads once per source and flags, and a loop that
cannot be compiled falls back in one line on stderr, never a traceback; a cached library that is not intact is
compiled again, never loaded."""
import os
import subprocess
import sys

import pytest

from taperarm.core import jit


def test_no_compiler_gives_none(monkeypatch):
    monkeypatch.setenv("TAPERARM_NO_COMPILE", "1")
    assert jit.compiler() is None
    assert jit.load_library("taperarm.transient", "newmark_step.c") is None


def test_a_failing_compilation_falls_back_in_one_line(monkeypatch, tmp_path, capsys):
    if jit.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("TAPERARM_CACHE", str(tmp_path))
    # flags the compiler refuses: the compilation fails, the caller gets None and one line names the file
    assert jit.load_library("taperarm.transient", "newmark_step.c", ["-fPIC", "-shared", "--no-such-flag"],
                            "the numpy step loop") is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "newmark_step.c" in err and "the numpy step loop" in err


def test_the_library_is_cached_by_source_and_flags(monkeypatch, tmp_path):
    if jit.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("TAPERARM_CACHE", str(tmp_path))
    flags = ["-O1", "-fPIC", "-shared"]
    assert jit.load_library("taperarm.modal", "subspace.c", flags) is not None
    first = sorted(p.name for p in tmp_path.iterdir())
    assert jit.load_library("taperarm.modal", "subspace.c", flags) is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == first and len(first) == 1


SUBSPACE_FLAGS = ["-O0", "-fPIC", "-shared"]  # quick to compile; a library of its own in the cache


def _compiled(tmp_path, monkeypatch):
    if jit.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("TAPERARM_CACHE", str(tmp_path))
    assert jit.load_library("taperarm.modal", "subspace.c", SUBSPACE_FLAGS) is not None
    (lib,) = tmp_path.glob("libsubspace_*.so")
    return lib


def test_a_corrupted_library_is_compiled_again(monkeypatch, tmp_path, capsys):
    lib = _compiled(tmp_path, monkeypatch)
    good = lib.read_bytes()
    for garbage in (os.urandom(len(good)), b"", good[:100], good[:-1]):
        lib.write_bytes(garbage)
        capsys.readouterr()
        assert jit.load_library("taperarm.modal", "subspace.c", SUBSPACE_FLAGS) is not None
        assert capsys.readouterr().err == ""  # no fallback: the library is rebuilt
        assert jit.verified(lib) and lib.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == [lib.name]


def test_a_truncated_library_is_never_loaded(monkeypatch, tmp_path):
    # half of the file: the loader maps it, and the first call beyond its end would crash with SIGBUS
    lib = _compiled(tmp_path, monkeypatch)
    lib.write_bytes(lib.read_bytes()[: lib.stat().st_size // 2])
    code = ("from taperarm.modal import subspace\n"
            f"subspace.CFLAGS[:] = {SUBSPACE_FLAGS!r}\n"  # the iteration's library is the one truncated above
            "print(subspace._library() is not None)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "TAPERARM_CACHE": str(tmp_path)})
    assert (proc.returncode, proc.stdout.strip(), proc.stderr) == (0, "True", ""), proc.stderr[-2000:]
    assert jit.verified(lib)


def test_processes_compiling_at_once_all_load_one_complete_library(monkeypatch, tmp_path):
    if jit.compiler() is None:
        pytest.skip("no C compiler")
    code = ("from taperarm.core import jit\n"
            f"print(jit.load_library('taperarm.modal', 'subspace.c', {SUBSPACE_FLAGS!r}) is not None)\n")
    env = {**os.environ, "TAPERARM_CACHE": str(tmp_path)}
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for _ in range(4)]
    results = [p.communicate(timeout=120) for p in procs]
    assert [(p.returncode, out.strip(), err) for p, (out, err) in zip(procs, results)] == [(0, "True", "")] * 4
    (lib,) = tmp_path.iterdir()  # one library, no build folder left
    assert jit.verified(lib)


def test_no_usable_cache_falls_back_in_one_line(monkeypatch, tmp_path, capsys):
    if jit.compiler() is None:
        pytest.skip("no C compiler")
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("TAPERARM_CACHE", str(tmp_path / "file" / "cache"))  # below a file: cannot be made
    assert jit.load_library("taperarm.modal", "subspace.c", SUBSPACE_FLAGS, "the numpy subspace iteration") is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "subspace.c" in err and "numpy subspace iteration" in err
    # no home directory and no TAPERARM_CACHE (a container user): the same, not a traceback
    monkeypatch.delenv("TAPERARM_CACHE")
    monkeypatch.delenv("HOME", raising=False)
    monkeypatch.setattr(os.path, "expanduser", lambda p: p)
    assert jit.load_library("taperarm.modal", "subspace.c", SUBSPACE_FLAGS, "the numpy subspace iteration") is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "TAPERARM_CACHE" in err
