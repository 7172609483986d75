"""The modes of the spinning arm (modal.analysis.rotating_modes, ``modal --speed``) on arms of N links: sy1 with
link 2 split by a stiff joint spins like sy1, q1 changes nothing, the stiffening raises and the softening lowers
the frequencies, and the CLI's one-line errors."""
import math

import numpy as np
import pytest

from taperarm import build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import natural_modes, rotating_modes
from test_nlink import _split_last_link


@pytest.mark.parametrize("stiffening", [True, False])
def test_sy1_split_by_a_stiff_joint_spins_like_sy1(stiffening):
    """At 0.5, -0.8 rad/s the lowest pair is λ = -3.2e-4 ± 19.8i 1/s (the frozen equations of links turning at
    different rates are not conservative): an oscillating mode, not a divergence."""
    sy1 = load_system("sy1")
    whole = build_model(sy1, "exact", elements=(6, 8))
    split = build_model(_split_last_link(sy1), "exact", elements=(6, 4, 4))
    for (t2, t3), (w2, w3) in [((0.0, 0.0), (1.5, 0.0)), ((0.5, 1.2), (0.5, -0.8)), ((1.5, 2.8), (0.0, 1.0))]:
        f = rotating_modes(whole, t2, t3, (w2, w3), 4, stiffening=stiffening).frequencies_hz
        g = rotating_modes(split, (t2, t3, 0.0), None, (w2, w3, 0.0), 4, stiffening=stiffening).frequencies_hz
        assert np.max(np.abs(g / f - 1)) < 1e-6


def test_three_links_spinning_q1_changes_nothing_and_the_stiffening_stiffens():
    arm = build_model("arm3", "exact", elements=(3, 3, 3))
    speeds = (1.0, -0.5, 0.7)
    ref = rotating_modes(arm, (0.0, 1.0, -0.5), None, speeds, 4).frequencies_hz
    assert np.allclose(rotating_modes(arm, (2.1, 1.0, -0.5), None, speeds, 4).frequencies_hz, ref, rtol=1e-10)
    soft = rotating_modes(arm, (0.0, 1.0, -0.5), None, speeds, 4, stiffening=False).frequencies_hz
    rest = natural_modes(arm, (0.0, 1.0, -0.5), n_modes=4, shapes=False).frequencies_hz
    assert soft[0] < rest[0] < ref[0]
    # a vanishing speed is the arm at rest
    slow = rotating_modes(arm, (0.0, 1.0, -0.5), None, (1e-9, 0.0, 0.0), 4).frequencies_hz
    assert np.allclose(slow, rest, rtol=1e-9)


def test_the_cli_spins_three_links_and_refuses_a_wrong_count_in_one_line(capsys):
    argv = ["modal", "--system", "arm3", "--model", "exact", "--elements", "3,3,3", "--pose", "30,60,-45"]
    assert main([*argv, "--speed", "60,0,0", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"speeds_deg_s": [60.0, 0.0, 0.0]' in out
    assert main([*argv, "--speed", "60,0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--speed must be 3 finite numbers 'w1,...,w3' in deg/s" in err and "\n" not in err
    assert main([*argv, "--speed", "nan,0,0"]) == 2
    assert math.isfinite(1.0) and "--speed" in capsys.readouterr().err
