"""The report's mesh-convergence section (:mod:`taperarm.study.report.mesh`): the observed order and what the
text and the table say of given data (the runs themselves: tests/test_reproduce.py and
tests/test_convergence_orders.py)."""
import csv

import pytest

from taperarm.model.poses import CASE_NAMES
from taperarm.study.report.document import Report
from taperarm.study.report.mesh import observed_order, render


@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_observed_order_of_a_power_law(p):
    limit, c = 0.3, 0.01
    values = [limit + c * h**p for h in (1.0, 0.5, 0.25)]
    assert observed_order(*values) == pytest.approx(p, rel=1e-9)


def test_no_order_where_the_differences_are_round_off_or_change_sign():
    assert observed_order(1.0, 1.0 + 1e-12, 1.0) is None
    assert observed_order(1.0, 1.1, 1.05) is None


def _data(exact_change: float):
    """Synthetic RMS: the stepped model off by 1e-3 h^2 (relative), the exact one by ``exact_change`` h."""
    base = {case: [1.0 + i + 0.1 * j for j in range(4)] for i, case in enumerate(CASE_NAMES)}
    factors = (1, 2, 4)

    def level(rel):
        return {case: [v * (1 + rel) for v in row] for case, row in base.items()}

    return {"system": "sy1", "counts": [(20 * f, 40 * f) for f in factors], "stiffening": True,
            "rms": {"stepped": [level(-1e-3 / f**2) for f in factors],
                    "exact": [level(exact_change / f) for f in factors]}}


def test_the_section_reports_the_order_and_the_largest_change(tmp_path):
    report = Report(tmp_path, "t")
    render(report, _data(1e-7))
    text = "\n".join(report.parts)
    assert "20+40" in text and "80+160" in text
    assert "below the time scheme's promise" in text
    rows = list(csv.DictReader(open(tmp_path / "table_5_10_mesh.csv")))
    assert len(rows) == 16
    for r in rows:
        assert float(r["stepped observed order"]) == pytest.approx(2.0, rel=1e-6)
    # the stepped model at 20+40 is 1 - (1 - 1e-3) / (1 - 1e-3 / 16) from its finest value: 0.094 %
    assert "up to 0.09 % from its own 80+160 value" in text


def test_a_mesh_that_moves_the_exact_model_is_said_to(tmp_path):
    report = Report(tmp_path, "t")
    render(report, _data(1e-2))
    assert "not mesh-converged" in "\n".join(report.parts)
