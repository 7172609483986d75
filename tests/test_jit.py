"""The one compile cache (taperarm.core.jit): a compiled loop loads once per source and flags, and a loop that
cannot be compiled falls back in one line on stderr, never a traceback."""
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
