"""`mpsfdm compare A.nc B.nc`: the comparison of two run files of one scene as a plain dict (the
command line formats it, mpsfdm.text)."""
from __future__ import annotations

import numpy as np
import xarray as xr

from mpsfdm.shared.schema import open_run

from .norms import energy_norm_error, error_norms, trace_error, window_error
from .picks import head_wave_picks
from .strain import boundary_deficit


def head_wave_summary(ds: xr.Dataset, line: str = "top_1", x_min: float = 0.3, x_max: float = 0.9) -> dict:
    """`picks.head_wave_picks` as plain numbers for JSON and text output."""
    hw = head_wave_picks(ds, line, x_min, x_max)
    out = {"x": hw.receiver_x.values.tolist(), "pick": hw.pick.values.tolist(), "theory": hw.theory.values.tolist(),
           "mean_abs_error_s": float(hw.mean_abs_error), "amplitude_ratio": float(hw.amplitude_ratio)}
    if "pick_particle" in hw:
        out["pick_particle"] = hw.pick_particle.values.tolist()
        out["mean_abs_error_particle_s"] = float(np.nanmean(np.abs(hw.pick_particle.values - hw.theory.values)))
    return out


def compare_files(path_a: str, path_b: str) -> dict:
    a, b = open_run(path_a), open_run(path_b)
    norms = error_norms(a, b)  # refuses runs of different scenes first
    out = {"a": {"file": str(path_a), "solver": a.attrs["solver"]},
           "b": {"file": str(path_b), "solver": b.attrs["solver"]},
           "time": [float(t) for t in norms.time.values],
           "window_l2": window_error(a, b)}
    for v in norms.data_vars:
        out[v] = [float(x) for x in norms[v].values]
    if a.sizes.get("y") is None and "ux" in a and "uz" in a:
        out["energy_norm"] = [float(x) for x in energy_norm_error(a, b).values]
    if "trace_ux" in a and "trace_ux" in b and a.sizes["receiver"] == b.sizes["receiver"]:
        out["trace_l2_ux_median"] = float(np.nanmedian(trace_error(a, b, "trace_ux").values))
    if float(a.attrs["spacing"]) == float(b.attrs["spacing"]) and "ux" in a and "uz" in a:
        dfc = boundary_deficit(a, b)
        out["strain_deficit_top_rows"] = [float(x) for x in dfc.deficit.sel(face="top").values]
        out["strain_deficit_bottom_rows"] = [float(x) for x in dfc.deficit.sel(face="bottom").values]
        out["strain_deficit_interior"] = float(dfc.interior_deficit)
    if "trace_ux" in a and "trace_ux" in b and "top_1" in set(a.receiver_line.values.tolist()):
        out["head_wave_a"] = head_wave_summary(a)
        out["head_wave_b"] = head_wave_summary(b)
    return out
