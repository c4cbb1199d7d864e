"""The claims study's rules (studies.claims) on constructed results: which levels the reference
resolves, the cells built from them, and the spacing from which a claim no longer holds."""
import numpy as np
import pytest
import xarray as xr

import fdm
from compare.claims import reference_ladder
from mpsfdm.shared.unfold import unfold_half
from scene import load_scene
from scene.symmetry import mirror_half
from studies import claims

HS = np.array([0.01, 0.005, 0.0025, 0.00125])


def _result(errors: dict[str, np.ndarray], band: float, mode: str = "full") -> xr.Dataset:
    names = list(claims.METHODS)
    err = np.full((len(names), len(HS), len(claims.CASES)), 0.5)
    for name, e in errors.items():
        err[names.index(name)] = np.asarray(e)[:, None]
    cpu = np.tile(HS[None, :] ** -3 * 1e-6, (len(names), 1))
    return xr.Dataset({"error": (("scheme", "spacing", "case"), err), "cpu_time_s": (("scheme", "spacing"), cpu),
                       "reference_band": (("measure",), np.full(len(claims.MEASURES), band))},
                      coords={"scheme": names, "spacing": HS, "case": list(claims.CASES), "measure": list(claims.MEASURES),
                              "solver": ("scheme", [claims.METHODS[n][0] for n in names])},
                      attrs={"mode": mode, "reference_margin": claims.REFERENCE_MARGIN})


def test_a_cell_uses_only_the_levels_the_reference_resolves():
    """A ladder 0.08, 0.02, 0.01, 0.008 that flattens where the reference's own error takes over,
    against a reference band of 0.0015: the two finest errors lie below ten bands and are dropped,
    so the cell's order (2.00) comes from the two coarsest levels (all four would give 1.10); with a
    band of 0.01 only one level is resolved and the full mode gives no verdict, naming the band; a
    band of zero resolves every level of a pure second-order ladder."""
    second = 0.08 * (HS / HS[0]) ** 2
    flattening = np.array([0.08, 0.02, 0.01, 0.008])
    cells = {(c.case, c.method): c for c in claims.matrix(_result({"MPS lsmps": flattening}, 0.0015))}
    cell = cells[("head waves", "MPS lsmps")]
    assert abs(cell.order - 2.0) < 1e-9 and cell.level != "none"
    coarse = {(c.case, c.method): c for c in claims.matrix(_result({"MPS lsmps": second}, 0.01))}
    assert coarse[("head waves", "MPS lsmps")].level == "none" and "band (1.00%)" in coarse[("head waves", "MPS lsmps")].verdict
    every = {(c.case, c.method): c for c in claims.matrix(_result({"MPS lsmps": second}, 0.0))}
    assert abs(every[("head waves", "MPS lsmps")].order - 2.0) < 1e-9 and every[("head waves", "MPS lsmps")].error == 0.08
    assert {c.method for c in cells.values()} == set(claims.MATRIX)


def test_a_claim_no_longer_holds_from_the_coarsest_spacing_of_its_last_failing_run():
    """Holding at 0.01 and 0.005, failing at 0.0025 and 0.00125: no longer from 0.0025 m; failing at
    0.005 but holding again at 0.0025: from 0.00125 m; holding at the finest: never."""
    assert claims.no_longer_from(HS, np.array([1, 1, 0, 0])) == 0.0025
    assert claims.no_longer_from(HS, np.array([1, 0, 1, 0])) == 0.00125
    assert claims.no_longer_from(HS, np.array([1, 0, 0, 1])) is None


@pytest.mark.parametrize("scene_name, allowed", [("uenishi2009", 1.0), ("uenishi2009_smooth", 2.0)])
def test_the_reference_ladder_converges_at_the_order_its_drive_and_faces_allow(scene_name, allowed):
    """The claims study's reference, FDM o4 at courant 0.5 on the upper half, h = 5, 2.5 and 1.25 mm:
    the observed order of u on the paper grid's nodes over the ten snapshots (compare.claims.
    reference_ladder, refinement ratio 2) lies within 0.3 of what the problem allows, not of the
    scheme's 4: the paper's drive, one sine cycle of displacement, starts and stops with a jump of
    velocity (first order for any scheme, measured 1.03); with the smooth drive the free faces'
    stress imaging, second order (docs/cli.md), bounds it (measured 1.98)."""
    scene = load_scene(scene_name)
    runs = []
    for h in (0.005, 0.0025, 0.00125):
        runs.append(unfold_half(fdm.solve(mirror_half(scene, h), fdm.FDMConfig(spacing=h, order=4)), scene, h))
    _, ladder = reference_ladder(runs, ("focus_ratio",), 4.0)
    assert abs(float(ladder.reference_field_order) - allowed) < 0.3
