"""SymPy forms -> CasADi SX Functions -> C (and a serialized copy for compiler-less machines).

Numerically stable evaluation.  The closed forms of the flexibility integrals g_k(alpha; n) are 0/0 at
alpha = 0 and lose about |log10(alpha**3)| digits near it (the thesis' common denominator
(alpha+2) ln(1+alpha) - 2 alpha behaves like alpha**3/6).  The generated code therefore evaluates

    g_k = series_k(alpha)          for |alpha| <= SERIES_RADIUS   (exact Taylor coefficients, Horner)
    g_k = closed_form_k(alpha)     otherwise                      (log1p, no cancellation left)

and assembles the element matrices from the g_k through the (well-conditioned) rational expressions
of :func:`derive.tapered_element.stiffness_in_g`.  The series is truncated where its remainder is
below 1e-17 relative at |alpha| = SERIES_RADIUS.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import casadi as ca
import sympy as sp

from . import geometric_stiffness as gs
from . import tapered_element as te

SERIES_RADIUS = 0.5
#: Taylor orders: |binomial(-n, N)| SERIES_RADIUS**N / (N+1) < 1e-17
SERIES_ORDER = {1: 56, 3: 72}
SECTION_EXPONENTS = (1, 3)
C_NAME = "taperarm_kernels"  # a valid C identifier: CasADi derives CASADI_PREFIX from it

_log1p = sp.Function("log1p")


def _to_casadi(expr: sp.Expr, symbols: list, values: list):
    """Evaluate a SymPy expression on CasADi SX values (log(1 + alpha) -> log1p(alpha))."""
    expr = expr.replace(lambda e: isinstance(e, sp.log) and sp.simplify(e.args[0] - 1 - te.alpha) == 0,
                        lambda e: _log1p(te.alpha))
    f = sp.lambdify(symbols, expr, modules=[{"log1p": ca.log1p}, ca])
    return f(*values)


def _horner(coeffs: list, a):
    out = ca.SX(float(coeffs[-1]))
    for c in reversed(coeffs[:-1]):
        out = out * a + float(c)
    return out


def flexibility_integrals(n: int, a):
    """[g0, g1, g2](a; n) as SX, stable on (-1, inf)."""
    near = ca.fabs(a) <= SERIES_RADIUS
    a_far = ca.if_else(near, 1.0, a)  # keeps the closed form finite where it is not used
    out = []
    for k, closed in enumerate(te.g_closed_forms(n)):
        series = _horner(te.g_series_coefficients(n, k, SERIES_ORDER[n]), a)
        far = _to_casadi(closed, [te.alpha], [a_far])
        out.append(ca.if_else(near, series, far))
    return out


def _scalar_inputs(*names):
    return [ca.SX.sym(nm) for nm in names]


def stiffness_function(n: int) -> ca.Function:
    """K(E, A1, I1, L, alpha): exact 6x6 stiffness with I = I1 (1 + alpha s)**n (Eq. 3.27)."""
    E, A1, I1, L, a = _scalar_inputs("E", "A1", "I1", "L", "alpha")
    g = flexibility_integrals(n, a)
    c0 = flexibility_integrals(1, a)[0]
    K = te.stiffness_in_g()
    syms = [te.E, te.A1, te.I1, te.L, *te.g, te.c0]
    vals = [E, A1, I1, L, *g, c0]
    Kc = ca.SX(6, 6)
    for i in range(6):
        for j in range(6):
            if K[i, j] != 0:
                Kc[i, j] = _to_casadi(K[i, j], syms, vals)
    return ca.Function(f"stiffness_n{n}", [E, A1, I1, L, a], [ca.densify(Kc)],
                       ["E", "A1", "I1", "L", "alpha"], ["K"])


def mass_function() -> ca.Function:
    """M(rho, A1, L, alpha): consistent 6x6 mass (Eqs. 3.28, 3.35)."""
    rho, A1, L, a = _scalar_inputs("rho", "A1", "L", "alpha")
    M = te.mass_consistent()
    Mc = _matrix_to_casadi(M, [te.rho, te.A1, te.L, te.alpha], [rho, A1, L, a])
    return ca.Function("mass", [rho, A1, L, a], [Mc], ["rho", "A1", "L", "alpha"], ["M"])


def inertia_load_function() -> ca.Function:
    """f(rho, A1, L, alpha, a0, a1) = int N^T rho A(x) (a0 + a1 x/L) dx (local axial/transverse)."""
    rho, A1, L, a = _scalar_inputs("rho", "A1", "L", "alpha")
    a0 = ca.SX.sym("a0", 2)
    a1 = ca.SX.sym("a1", 2)
    f = te.inertia_load_consistent()
    syms = [te.rho, te.A1, te.L, te.alpha, te.a0x, te.a0y, te.a1x, te.a1y]
    vals = [rho, A1, L, a, a0[0], a0[1], a1[0], a1[1]]
    fc = ca.vertcat(*[_to_casadi(f[i], syms, vals) for i in range(6)])
    return ca.Function("inertia_load", [rho, A1, L, a, a0, a1], [fc],
                       ["rho", "A1", "L", "alpha", "a0", "a1"], ["f"])


def geometric_stiffness_function() -> ca.Function:
    """K_G(L, n0, n1, n2, n3): consistent geometric stiffness of the axial force
    N(x) = n0 + n1 x/L + n2 (x/L)**2 + n3 (x/L)**3 (see :mod:`derive.geometric_stiffness`)."""
    L, *nc = _scalar_inputs("L", *(str(nk) for nk in gs.n))
    KG = _matrix_to_casadi(gs.geometric_stiffness(), [te.L, *gs.n], [L, *nc])
    return ca.Function("geometric_stiffness", [L, *nc], [KG], ["L", *(str(nk) for nk in gs.n)], ["KG"])


def rotation_components_function(nodes=(1, 2)) -> ca.Function:
    """(k0, kc, ks, kc2, ks2)(k): T(th)^T k T(th) = k0 + kc cos th + ks sin th + kc2 cos 2th + ks2 sin 2th.

    nodes=(1, 2): the thesis' T (Eq. 2.12); nodes=(1,): only node 1's translations rotated
    (``rotation_components_node1``, link 2's first element with the elbow kept in link 1's axes)."""
    parts, ksym = te.rotation_components_symbolic(nodes)
    k = ca.SX.sym("k", 6, 6)
    syms = [ksym[i, j] for i in range(6) for j in range(i, 6)]
    vals = [k[i, j] for i in range(6) for j in range(i, 6)]
    outs = [_matrix_to_casadi(p, syms, vals) for p in parts]
    names = ["k0", "kc", "ks", "kc2", "ks2"]
    name = "rotation_components" if tuple(nodes) == (1, 2) else "rotation_components_node" + "".join(map(str, nodes))
    return ca.Function(name, [k], outs, ["k"], names)


def _matrix_to_casadi(M: sp.Matrix, syms, vals):
    out = ca.SX(M.rows, M.cols)
    for i in range(M.rows):
        for j in range(M.cols):
            if M[i, j] != 0:
                out[i, j] = _to_casadi(M[i, j], syms, vals)
    return ca.densify(out)


def all_functions() -> list[ca.Function]:
    return [*(stiffness_function(n) for n in SECTION_EXPONENTS), mass_function(),
            inertia_load_function(), rotation_components_function(), rotation_components_function((1,)),
            geometric_stiffness_function()]


def source_hash(derive_dir: Path) -> str:
    """sha256 over the derive/ sources (sorted by name): generated/ is stale when it changes."""
    h = hashlib.sha256()
    for p in sorted(derive_dir.glob("*.py")):
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _io(fn: ca.Function, which: str):
    n = fn.n_in() if which == "in" else fn.n_out()
    name = fn.name_in if which == "in" else fn.name_out
    sparsity = fn.sparsity_in if which == "in" else fn.sparsity_out
    return [{"name": name(i), "shape": [sparsity(i).size1(), sparsity(i).size2()]} for i in range(n)]


def generate(outdir: Path, derive_dir: Path) -> dict[str, bytes]:
    """Return {file name: bytes} of everything that belongs in generated/ (written by __main__)."""
    fns = all_functions()
    tmp = outdir / ".codegen_tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f"{C_NAME}.c", {"with_header": True})
    for fn in fns:
        cg.add(fn)
    cg.generate(str(tmp) + "/")
    files = {f"{C_NAME}.c": (tmp / f"{C_NAME}.c").read_bytes(), f"{C_NAME}.h": (tmp / f"{C_NAME}.h").read_bytes()}
    for p in tmp.iterdir():
        p.unlink()
    tmp.rmdir()

    ser = ca.StringSerializer()
    ser.pack(fns)
    files[f"{C_NAME}.casadi"] = ser.encode().encode()

    manifest = {
        "about": "generated by `make derive` (python -m derive); do not edit",
        "casadi_version": ca.__version__,
        "sympy_version": sp.__version__,
        "derive_source_sha256": source_hash(derive_dir),
        "c_file": f"{C_NAME}.c",
        "c_sha256": hashlib.sha256(files[f"{C_NAME}.c"]).hexdigest(),
        "serialized_file": f"{C_NAME}.casadi",
        "series_radius": SERIES_RADIUS,
        "series_order": {str(k): v for k, v in SERIES_ORDER.items()},
        "functions": [{"name": fn.name(), "inputs": _io(fn, "in"), "outputs": _io(fn, "out")} for fn in fns],
    }
    files["manifest.json"] = (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
    return files
