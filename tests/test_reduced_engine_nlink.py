"""The reduced-order engine on arms of N links (taperarm.transient.reduced_engine): the three-link move against
the full model (the accuracy the two-link engine is held to: max 1 %, and its estimate bounding the error), the
N-link motion-phase mapping against the two-link one on sy1, a one-link arm, and the CLI."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from taperarm import build_model
from taperarm.cli import main
from taperarm.transient import reduced_engine as engine
from taperarm.transient.motions import rigid_motion_from
from taperarm.transient.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = json.loads((ROOT / "validation" / "results_nlink.json").read_text())["transient"]
MOVE = REFERENCE["move"]


@pytest.fixture(scope="module")
def arm3_pairs():
    """The three-link move k = 1..4 (4 elements per link), full and reduced."""
    arm = build_model("arm3", model="exact", elements=(4, 4, 4))
    out = []
    for k in (1, 2, 3, 4):
        kw = dict(k=k, start=MOVE["start"], move=MOVE["move"], tm=MOVE["tm"], tres=MOVE["tres"],
                  f1=REFERENCE["f1_target_hz"], arm=arm)
        out.append((simulate("arm3", **kw), simulate("arm3", engine="reduced", **kw)))
    return out


def test_three_link_reduced_engine_against_the_full_model(arm3_pairs):
    """Measured at 4 elements per link (and 20): |relative error| ≤ 8.2e-5 (k = 4), each at most 0.37 of its
    estimate."""
    for full, red in arm3_pairs:
        error = abs(red.rms_residual - full.rms_residual)
        assert error <= 1e-3 * full.rms_residual
        assert error <= red.reduction_error_estimate
        assert red.run.basis_size >= 7 and red.engine == "reduced"


def test_three_link_reduced_signal_follows_the_full_one(arm3_pairs):
    """The residual window sample by sample (RMS of the difference: the high modes the basis leaves out) and
    the motion phase at the reduced run's step ends."""
    for full, red in arm3_pairs:
        a = full.signal[full.window[0]:full.window[1] + 1]
        b = red.signal[red.window[0]:red.window[1] + 1]
        assert a.size == b.size
        assert np.sqrt(np.mean((a - b) ** 2)) < 0.01 * np.sqrt(np.mean(a**2)) + 1e-3
        tf, tr = full.t[:full.window[0]], red.t[:red.window[0]]
        moving = np.interp(tr, tf, full.signal[:full.window[0]])
        assert np.max(np.abs(moving - red.signal[:red.window[0]])) < 0.02 * np.abs(moving).max()


def test_the_motion_mapping_of_sy1_is_the_two_link_link_axes_equation():
    """The N-link mapping on sy1 against the two-link form written out: q = T(φ) z with T of
    :func:`taperarm.model.reduced.apply_relative_transform` and its φ-derivatives, Ω = ω2 J1 + ω3 J2."""
    from taperarm.model import reduced
    from taperarm.model.axes import link_axes_to_global, spin
    from taperarm.model.link_axes import link_axes_model

    arm = build_model("sy1", model="exact", elements=(4, 6))
    r = simulate("sy1", case="FR", k=2, arm=arm, engine="reduced").run
    last = r.window[0]
    run = engine._head(r.phase, last)
    rigid = rigid_motion_from(lambda tt: r._motion.evaluate_pieces(tt, run.piece), r._start, run.t)
    dofs = np.arange(arm.n_dofs)
    lax, X = link_axes_model(arm), r.rarm.red.basis
    z, zd, zdd = run.eta @ X.T, run.etad @ X.T, run.etadd @ X.T
    phi = rigid.relative_angle
    phid, phidd = rigid.link2_omega - rigid.omega2, rigid.link2_alpha - rigid.alpha2
    c, s = np.cos(phi), np.sin(phi)

    def apply(x, k):
        return reduced.apply_relative_transform(lax, c, s, x, k)

    def omega(x, w2, w3):
        return spin(x, ((lax.pairs1, w2[:, None]), (lax.pairs2, w3[:, None])))

    q = apply(z, 0)
    qd = apply(zd, 0) + phid[:, None] * apply(z, 1)
    qdd = apply(zdd, 0) + 2 * phid[:, None] * apply(zd, 1) + phidd[:, None] * apply(z, 1) \
        + (phid**2)[:, None] * apply(z, 2)
    w2, w3, a2, a3 = rigid.omega2, rigid.link2_omega, rigid.alpha2, rigid.link2_alpha
    Oq = omega(q, w2, w3)
    two = [link_axes_to_global(arm.layout, x, rigid.theta2, rigid.link2_angle)
           for x in (q, qd + Oq, qdd + 2 * omega(qd, w2, w3) + omega(q, a2, a3) + omega(Oq, w2, w3))]
    general = engine._global_motion(arm, r.rarm.red, rigid, run, dofs)
    for x, y in zip(two, general):
        assert np.max(np.abs(x - y)) <= 1e-12 * np.abs(x).max()


def test_the_compiled_n_link_steps_are_the_numpy_twin(monkeypatch, arm3_pairs):
    """reduced_steps (the matrices evaluated in numpy, the steps compiled) against the numpy loop."""
    _, red = arm3_pairs[1]
    run = red.run
    compiled = engine.integrate(run.rarm, run._motion, run._start, run._rate)
    monkeypatch.setattr(engine, "_steps_library", lambda: None)
    twin = engine.integrate(run.rarm, run._motion, run._start, run._rate)
    for field in ("eta", "etad", "etadd"):
        x, y = getattr(compiled, field), getattr(twin, field)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.abs(x).max()


def test_a_one_link_arm_on_the_reduced_engine():
    sys.path.insert(0, str(ROOT / "tests"))
    from test_nlink import _cantilever

    system, _ = _cantilever(elements=12, joint=2000.0)
    arm = build_model(system, "exact")
    kw = dict(arm=arm, start=(0.0,), move=(40.0,), k=1, tm=2.0, tres=3.0, case=None)
    full, red = simulate(system, **kw), simulate(system, engine="reduced", **kw)
    assert abs(red.rms_residual - full.rms_residual) <= red.reduction_error_estimate
    assert red.rms_residual == pytest.approx(full.rms_residual, rel=1e-4)


def test_the_cli_runs_the_reduced_engine_on_three_links(capsys):
    argv = ["simulate", "--system", "arm3", "--from", "0,0,0", "--move", "60,90,45", "--k", "2", "--elements",
            "3,3,3", "--engine", "reduced"]
    assert main([*argv, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["engine"] == "reduced" and s["reduction_error_estimate"] < 0.01 * s["rms_residual"]
    assert main(argv) == 0
    assert "reduced engine (" in capsys.readouterr().out
