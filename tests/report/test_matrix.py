"""The verdict matrix (studies.verdicts, report.matrix) states what the study results say: its
numbers are the results' own, its verdicts follow them (a planted result changes the verdict),
and it never prints NaN."""
import numpy as np
import pytest
import xarray as xr

from report.matrix import matrix_section
from studies.lamb import matrix as lamb_matrix
from studies.verdicts import ladder_cell, ppw_for

SPACINGS = np.array([0.0125, 0.00625, 0.003125])
PPW = 0.124 / SPACINGS


def _lamb(errors: dict[str, list[float]]) -> xr.Dataset:
    """A Lamb study result with the given worst surface misfits per scheme (coarse to fine)."""
    schemes = list(errors)
    err = np.array([errors[m] for m in schemes], float)
    cpu = np.array([[1.0, 8.0, 64.0]] * len(schemes)) * np.array([[1.0 if m.startswith("FDM") else 20.0] for m in schemes])
    return xr.Dataset({"worst_surface_misfit": (("scheme", "spacing"), err), "cpu_time_s": (("scheme", "spacing"), cpu)},
                      coords={"scheme": schemes, "spacing": SPACINGS, "points_per_wavelength": ("spacing", PPW),
                              "solver": ("scheme", ["fdm" if m.startswith("FDM") else "mps" for m in schemes])},
                      attrs={"mode": "full"})


def test_cells_carry_the_results_numbers_and_verdicts():
    """A second-order FDM (6, 1.5, 0.375 %) is trusted at the points per wavelength where it
    crosses 3 %; a first-order MPS (32, 16, 8 %) is 'not for accurate surface waves'; the error at
    the paper's spacing, the order and the cost ratio are the result's."""
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS paper": [0.32, 0.16, 0.08]})
    cells = {c.method: c for c in lamb_matrix(ds)}
    fdm, mps = cells["FDM o2"], cells["MPS paper"]
    assert fdm.error == pytest.approx(0.06) and fdm.order == pytest.approx(2.0)
    assert fdm.ppw[0.03][0] == pytest.approx(PPW[0] * 2 ** 0.5)  # 6 % -> 3 % at order 2
    assert fdm.verdict == f"trust at >= {int(np.ceil(PPW[0] * 2 ** 0.5))} points per wavelength" and fdm.level == "trust"
    assert mps.order == pytest.approx(1.0) and mps.verdict == "first order: not for accurate surface waves"
    assert mps.ppw[0.03][1]  # beyond the finest run: extrapolated
    # the MPS reaches 3 % at 8 / 0.03 x the finest ppw (order 1); the FDM at its interpolated cost
    assert mps.cost_ratio > 100


def test_a_planted_result_changes_the_verdict():
    """The same case with a second-order particle scheme planted in: its verdict turns to trust."""
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS lsmps": [0.32, 0.16, 0.08]})
    before = {c.method: c for c in lamb_matrix(ds)}["MPS lsmps"]
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS lsmps": [0.08, 0.02, 0.005]})
    after = {c.method: c for c in lamb_matrix(ds)}["MPS lsmps"]
    assert before.level == "avoid" and after.level == "trust"


def test_the_matrix_links_cells_and_prints_no_nan():
    """Each cell links to its section; a method the study lacks is '-' with its reason; no 'nan'."""
    ds = _lamb({"FDM o2": [0.06, 0.015, np.nan], "MPS paper": [0.32, np.nan, np.nan]})
    sec = matrix_section(lamb_matrix(ds), "quick")
    text = repr(sec)
    assert "nan" not in text.lower()
    row = sec["tables"][0][1]
    assert row[0] == "Rayleigh waves on Lamb's block"
    assert all(c["href"] == "#lamb" for c in row[1:] if c["cls"] != "none")
    assert "one spacing" in text and "not in the studies" in text


def test_points_per_wavelength_interpolates_and_extrapolates():
    """Between two levels the target is met on their log-log segment; beyond the finest, along the
    finest two levels' slope (flagged); a ladder that stops improving gives none."""
    q = np.array([10.0, 20.0, 40.0])
    assert ppw_for(q, np.array([0.08, 0.02, 0.005]), 0.04) == pytest.approx((10 * 2 ** 0.5, False))
    assert ppw_for(q, np.array([0.08, 0.04, 0.02]), 0.01) == pytest.approx((80.0, True))
    assert ppw_for(q, np.array([0.08, 0.04, 0.05]), 0.01) is None


def test_a_ladder_on_its_measures_floor_prints_no_order():
    """Errors that sit on the measure's floor (0.22 %, the S0 estimator's on the convergence study's
    plate) give no order, the note naming the floor, while the verdict still reads the errors; a
    ladder that falls onto the floor fits its order to the levels above it (0.08 -> 0.02: 2.00)."""
    h = np.array([0.01, 0.005, 0.0025])
    flat = ladder_cell("S0 guided wave", "FDM o2", h, np.array([0.0025, 0.0023, 0.0022]), np.ones(3), 0.3, 1.0,
                       "worst S0 error", "guided-wave speeds", "convergence", "full", floor=0.0022)
    assert np.isnan(flat.order) and "floor (0.22%)" in flat.order_note and flat.level == "trust"
    falling = ladder_cell("S0 guided wave", "FDM o2", h, np.array([0.08, 0.02, 0.0023]), np.ones(3), 0.5, 1.0,
                          "worst S0 error", "guided-wave speeds", "convergence", "full", floor=0.0022)
    assert abs(falling.order - 2.0) < 1e-9
