"""Report section: the thesis errata (``generated/errata.md``) and their effect on the natural frequencies
(a clearly labelled what-if, :mod:`taperarm.study.errata`)."""
from __future__ import annotations

from importlib import resources

from taperarm.study.errata import errata_effect


VARIANTS = (("sy1", "exact", False), ("sy1", "exact", True), ("sy1", "stepped", False))


def compute() -> dict:
    """The errata rows of ``generated/errata.md`` and the what-if frequencies of :data:`VARIANTS`."""
    errata = resources.files("taperarm._generated").joinpath("errata.md").read_text()
    section = errata.split("## Errata", 1)[1].split("\n## ", 1)[0]
    table = [line for line in section.splitlines() if line.startswith("| 3.")]
    rows = []
    for system, model, thesis in VARIANTS:
        for pose, derived, printed in errata_effect(system, model, thesis):
            rows.append([f"{system} {model}{' --thesis' if thesis else ''}", pose, derived[0], printed[0],
                         100 * (printed[0] / derived[0] - 1), derived[1], printed[1],
                         100 * (printed[1] / derived[1] - 1)])
    return {"errata_rows": table, "rows": rows}


def render(report, data: dict) -> None:
    """Write the section into ``report`` from :func:`compute`'s data."""
    report.heading("Thesis errata and their effect")
    report.text("Two printed closed forms of the tapered element's consistent mass disagree with the SymPy derivation "
                "(every other printed form is proved equal to it; `generated/errata.md`):\n\n"
                "| equation | entry | printed | correct (derived) | value printed / derived at alpha = 1/2 | reading |\n"
                "|---|---|---|---|---|---|\n" + "\n".join(data["errata_rows"]))
    report.text("**What-if (not used anywhere else):** the same models with the printed m22^A and m34^B put into every "
                "element's local mass (a numpy copy of the kernels' matrices; the generated kernels are untouched).  "
                "For `stepped` (uniform elements, alpha = 0) only the axial m22 changes (printed 1/6 instead of 1/3 "
                "of rho A L).  Since the appendix code has the correct forms, the published numbers are not affected.")
    report.table("errata_effect", ["model", "pose", "f1 derived (Hz)", "f1 printed (Hz)", "f1 change (%)",
                                   "f2 derived (Hz)", "f2 printed (Hz)", "f2 change (%)"], data["rows"], digits=4)
