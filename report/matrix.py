"""The verdict matrix that opens the report: one row per case, one column per method, each cell
a verdict coloured by its level with the numbers behind it, linked to its section; built from the
studies' cells (studies.verdicts.Cell, each study's `matrix`)."""
from __future__ import annotations

import numpy as np

from studies.verdicts import TARGETS, Cell

CASES = ("bulk P wave", "head waves", "free-surface strain", "S0 guided wave", "late-time focusing",
         "Rayleigh waves on Lamb's block", "cracked plate")
METHODS = ("FDM o2", "FDM o4", "MPS paper", "MPS corrected", "MPS tlsph", "MPS lsmps")


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


def detail(c: Cell) -> str:
    """The numbers behind a verdict; a missing one is '-' with its reason (a cell without numbers,
    `empty_cell`, has its one reason in the verdict already)."""
    if c.level == "none" and not np.isfinite(c.error):
        return ""
    parts = [f"error {_pct(c.error)} ({c.measure})" if np.isfinite(c.error) else f"error - ({c.measure})"]
    parts.append(f"order {c.order:.2f}" if np.isfinite(c.order) else f"order - ({c.order_note})")
    for t in TARGETS:
        v = c.ppw.get(t)
        parts.append(f"{t:.0%}: " + (("~" if v[1] else "") + f"{v[0]:.0f} points/wavelength" if v else f"- ({c.ppw_note})"))
    parts.append(f"cost {c.cost_ratio:.3g}x FDM ({c.cost_note})" if np.isfinite(c.cost_ratio) else f"cost - ({c.cost_note})")
    return "; ".join(parts)


def cell_entry(c: Cell | None, method: str) -> dict:
    if c is None:
        return {"text": f"- (not in the studies for {method})", "cls": "none", "href": "", "detail": ""}
    return {"text": c.verdict, "cls": c.level, "href": f"#{c.section}", "detail": detail(c)}


def matrix_section(cells: list[Cell], mode: str) -> dict:
    by = {(c.case, c.method): c for c in cells}
    cases = [k for k in CASES if any(c.case == k for c in cells)]
    rows = [["case"] + list(METHODS)] + [[k] + [cell_entry(by.get((k, m)), m) for m in METHODS] for k in cases]
    text = (f"Each cell: the verdict (green: trust; amber: use with care; red: avoid), then the error at the paper's "
            f"spacing, the observed order, the points per shortest wavelength for {TARGETS[0]:.0%} and {TARGETS[1]:.0%} "
            "(~: extrapolated beyond the finest run) and the CPU cost against the FDM's; each links to its section. "
            f"Mode: {mode}" + (" (coarse ladders: orders rest on two spacings or none)." if mode != "full" else "."))
    return {"id": "verdicts", "title": "Verdicts: when can the particle method be trusted?", "text": text, "tables": [rows],
            "images": []}
