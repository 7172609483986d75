"""The generated kernels against 50-digit mpmath evaluation of the derivation, the compiled C
against SymPy at random inputs, bad input, and the compiler-less fallback."""
import os
import subprocess
import sys

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from derive import tapered_element as te
import taperarm.model.element as element

#: the stability grid of the issue: (-0.95, 10], exactly 0 and |alpha| down to 1e-9
ALPHAS = sorted({0.0, 10.0, -0.95, -0.9, -0.7, -0.5, -0.4999, 0.5, 0.5001, 2.0, 5.0}
                | {sgn * 10.0**p for sgn in (1, -1) for p in range(-9, 0)}
                | {sgn * 3e-3 for sgn in (1, -1)} | {0.25, -0.25, 0.49, -0.49, 0.51, -0.51})
PARAMS = dict(E=71e9, A1=4.8e-4, I1=1.44e-9, L=0.023, rho=2700.0)
TOL = 1e-12


def _mp_matrix(expr_matrix, alpha, n_extra=None):
    """Evaluate a SymPy matrix at PARAMS and alpha with 50 significant digits."""
    mp.mp.dps = 50
    subs = {te.E: PARAMS["E"], te.A1: PARAMS["A1"], te.I1: PARAMS["I1"], te.L: PARAMS["L"], te.rho: PARAMS["rho"]}
    syms = sorted(expr_matrix.free_symbols - set(subs), key=str)
    f = sp.lambdify(syms, expr_matrix.subs({k: sp.Float(v, 60) for k, v in subs.items()}), modules="mpmath")
    vals = {te.alpha: mp.mpf(alpha)}
    if n_extra:
        vals.update({k: mp.mpf(v) for k, v in n_extra.items()})
    return np.array(mp.matrix(f(*[vals[s] for s in syms])).tolist(), dtype=object)


def _reference_stiffness(n, alpha):
    if alpha == 0.0:
        return _mp_uniform_stiffness()
    return _mp_matrix(te.stiffness_closed_form(n), alpha)


def _mp_uniform_stiffness():
    mp.mp.dps = 50
    K = te.stiffness_uniform().subs({te.E: sp.Float(PARAMS["E"], 60), te.A1: sp.Float(PARAMS["A1"], 60),
                                     te.I1: sp.Float(PARAMS["I1"], 60), te.L: sp.Float(PARAMS["L"], 60)})
    return np.array([[mp.mpf(str(sp.N(K[i, j], 50))) for j in range(6)] for i in range(6)], dtype=object)


def _row_scaled_error(computed, reference, scale):
    err = np.array([[float(abs(mp.mpf(float(computed[i, j])) - reference[i, j])) for j in range(6)] for i in range(6)])
    row = np.max(np.abs(scale), axis=1, keepdims=True)
    return np.max(err / row)


@pytest.fixture(scope="module")
def uniform_scale():
    return np.array(_mp_uniform_stiffness(), dtype=float)


@pytest.mark.parametrize("n", [1, 3])
def test_stiffness_accurate_on_alpha_grid(n, uniform_scale):
    for a in ALPHAS:
        K = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], a, n=n)
        ref = _reference_stiffness(n, a)
        err = _row_scaled_error(K, ref, uniform_scale)
        assert err <= TOL, (a, err)


def test_mass_and_load_accurate_on_alpha_grid():
    M_unif = np.array(_mp_matrix(te.mass_consistent(), 0.0), dtype=float)
    f_sym = te.inertia_load_consistent()
    acc = {"a0x": 1.3, "a0y": -2.1, "a1x": 0.7, "a1y": 4.0}
    f_unif = np.array(_mp_matrix(f_sym, 0.0, {getattr(te, k): v for k, v in acc.items()}), dtype=float).ravel()
    for a in ALPHAS:
        M = element.mass(PARAMS["rho"], PARAMS["A1"], PARAMS["L"], a)
        assert _row_scaled_error(M, _mp_matrix(te.mass_consistent(), a), M_unif) <= TOL, a
        f = element.inertia_load(PARAMS["rho"], PARAMS["A1"], PARAMS["L"], a, [acc["a0x"], acc["a0y"]], [acc["a1x"], acc["a1y"]])
        ref = _mp_matrix(f_sym, a, {getattr(te, k): v for k, v in acc.items()}).ravel()
        err = max(float(abs(mp.mpf(float(f[i])) - ref[i])) for i in range(6)) / np.max(np.abs(f_unif))
        assert err <= TOL, a


def test_compiled_kernels_agree_with_sympy_at_random_inputs():
    rng = np.random.default_rng(20261212)
    assert element.backend() == "compiled"
    for _ in range(20):
        E, A1, I1, L, rho = 10 ** rng.uniform(9, 12), 10 ** rng.uniform(-5, -2), 10 ** rng.uniform(-11, -7), \
            10 ** rng.uniform(-3, 0), rng.uniform(1000, 8000)
        a = rng.uniform(-0.95, 10)
        n = int(rng.choice([1, 3]))
        sub = {sym: sp.Float(float(v), 40) for sym, v in
               {te.E: E, te.A1: A1, te.I1: I1, te.L: L, te.rho: rho, te.alpha: a}.items()}
        Kref = np.array(te.stiffness_closed_form(n).subs(sub).evalf(30), dtype=float)
        Mref = np.array(te.mass_consistent().subs(sub).evalf(30), dtype=float)
        K = element.stiffness(E, A1, I1, L, a, n=n)
        M = element.mass(rho, A1, L, a)
        assert np.max(np.abs(K - Kref) / np.max(np.abs(Kref), axis=1, keepdims=True)) < TOL
        assert np.max(np.abs(M - Mref) / np.max(np.abs(Mref), axis=1, keepdims=True)) < TOL


def test_batched_evaluation_matches_single_calls():
    alphas = np.array([-0.3, 0.0, 1e-7, 0.6, 4.0])
    Ls = np.array([0.01, 0.02, 0.03, 0.04, 0.05])
    Kb = element.stiffness(71e9, 1e-4, 1e-9, Ls, alphas)
    Mb = element.mass(2700.0, 1e-4, Ls, alphas)
    fb = element.inertia_load(2700.0, 1e-4, Ls, alphas, [[1.0, 2.0]] * 5, [0.5, -1.0])
    for i in range(5):
        np.testing.assert_array_equal(Kb[i], element.stiffness(71e9, 1e-4, 1e-9, Ls[i], alphas[i]))
        np.testing.assert_array_equal(Mb[i], element.mass(2700.0, 1e-4, Ls[i], alphas[i]))
        np.testing.assert_array_equal(fb[i], element.inertia_load(2700.0, 1e-4, Ls[i], alphas[i], [1.0, 2.0], [0.5, -1.0]))


def test_to_global_equals_explicit_rotation():
    K = element.stiffness(71e9, 1e-4, 1e-9, 0.05, -0.2)
    for th in (0.0, 0.3, -2.0, np.pi):
        c, s = np.cos(th), np.sin(th)
        R = np.array([[c, s], [-s, c]])
        T = np.zeros((6, 6))
        T[:2, :2] = R
        T[3:5, 3:5] = R
        T[2, 2] = T[5, 5] = 1
        np.testing.assert_allclose(element.to_global(K, th), T.T @ K @ T, rtol=0, atol=1e-12 * np.abs(K).max())
        T[3:5, 3:5] = np.eye(2)  # node 1 only
        np.testing.assert_allclose(element.to_global(K, th, nodes=(1,)), T.T @ K @ T, rtol=0,
                                   atol=1e-12 * np.abs(K).max())


@pytest.mark.parametrize("call, word", [
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, 0.0, 0.1), "L must be > 0, got 0.0"),
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, -0.1, 0.1), "L must be > 0, got -0.1"),
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, 0.1, -1.0), "alpha must be > -1"),
    (lambda: element.stiffness(-71e9, 1e-4, 1e-9, 0.1, 0.0), "E must be > 0, got -71000000000.0"),
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, 0.1, 0.0, n=2), "section exponent n"),
    (lambda: element.mass(2700, 1e-4, 0.1, -1.5), "got -1.5"),
    (lambda: element.mass(0.0, 1e-4, 0.1, 0.0), "rho must be > 0"),
    (lambda: element.mass(2700, 1e-4, float("nan"), 0.0), "L must be finite"),
    (lambda: element.inertia_load(2700, 1e-4, 0.1, 0.0, [1.0], [0.0, 0.0]), "a0 must have"),
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, [0.1, -0.2], 0.0), "got -0.2"),
])
def test_bad_input_raises_value_error_naming_the_value(call, word):
    with pytest.raises(ValueError, match=None) as info:
        call()
    assert word in str(info.value)
    assert "\n" not in str(info.value)


_SNIPPET = """
import numpy as np, sys
from taperarm.model import element
K = element.stiffness(71e9, 1e-4, 1e-9, 0.05, -0.2)
M = element.mass(2700.0, 1e-4, 0.05, -0.2)
element.stiffness(71e9, 1e-4, 1e-9, 0.05, 0.3)
np.save(sys.argv[1], np.concatenate([K, M]))
print(element.backend())
"""


def _run_snippet(tmp_path, env_extra, name):
    out = tmp_path / f"{name}.npy"
    env = dict(os.environ, **env_extra)
    p = subprocess.run([sys.executable, "-c", _SNIPPET, str(out)], capture_output=True, text=True, env=env, check=True)
    return p, np.load(out)


def test_fallback_without_compiler_matches_and_warns_once(tmp_path):
    p_fast, fast = _run_snippet(tmp_path, {"TAPERARM_CACHE": str(tmp_path / "c1")}, "fast")
    p_slow, slow = _run_snippet(tmp_path, {"TAPERARM_NO_COMPILE": "1"}, "slow")
    assert p_fast.stdout.strip() == "compiled" and p_fast.stderr == ""
    assert p_slow.stdout.strip() == "in-process"
    assert p_slow.stderr.count("using the in-process CasADi functions") == 1
    np.testing.assert_allclose(slow, fast, rtol=1e-14, atol=0)


def test_compiled_library_is_cached_by_content_hash(tmp_path):
    for d in ("a", "b"):
        _run_snippet(tmp_path, {"TAPERARM_CACHE": str(tmp_path / d)}, d)
    libs_a = sorted(p.name for p in (tmp_path / "a").glob("*.so"))
    libs_b = sorted(p.name for p in (tmp_path / "b").glob("*.so"))
    assert len(libs_a) == 1 and libs_a == libs_b
    mtime = (tmp_path / "a" / libs_a[0]).stat().st_mtime_ns
    _run_snippet(tmp_path, {"TAPERARM_CACHE": str(tmp_path / "a")}, "again")
    assert (tmp_path / "a" / libs_a[0]).stat().st_mtime_ns == mtime  # reused, not rebuilt
