"""The thesis's published numbers (``thesis_tables.toml``, transcribed from the thesis; source in the file)."""
from __future__ import annotations

import functools

from taperarm.core.data import read_toml



@functools.lru_cache(maxsize=1)
def tables() -> dict:
    return read_toml("thesis_tables.toml")


def modal_f1(system: str) -> dict:
    """{"M1": {pose: f1}, "M2": {...}, "Exp": {...}} of Tables 5.1-5.3 (empty dicts where not published).
    sy2's Sim-2 (uniform links: Model-I = Model-II) is given as both M1 and M2."""
    t = tables()["modal_f1_hz"].get(system, {})
    if system == "sy1":
        return {"M1": t["Sim1_M1_stepped"], "M2": t["Sim1_M2_exact"], "Exp": t["Exp1"]}
    if system == "sy2":
        return {"M1": t["Sim2"], "M2": t["Sim2"], "Exp": t["Exp2"]}
    if system == "sy3":
        return {"M1": {}, "M2": t["Sim3_M2"], "Exp": t["Exp3"]}
    return {"M1": {}, "M2": {}, "Exp": {}}


def table_5_10() -> dict:
    """{case: {column: [k=1..4]}}; columns Exp2, Sim2 (sy2), Sim1_M1, Sim1_M2, Exp1 (sy1)."""
    return tables()["table_5_10"]


def table_5_11() -> dict:
    """{"FR": {"Exp1": [...], "Sim1_M2": [...]}} (sy1, tm = 2 s)."""
    return tables()["table_5_11"]


def table_5_13() -> dict:
    """{"FF": {"Exp3": [...], "Sim3_M2": [...]}} (sy3 without payload, tm = 3 s)."""
    return tables()["table_5_13"]
