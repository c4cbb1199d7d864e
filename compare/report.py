"""`mpsfdm compare A.nc B.nc`: the comparison of two runs of one scene as a dict or text."""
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


def format_text(result: dict) -> str:
    lines = [f"{result['a']['solver']} ({result['a']['file']}) against {result['b']['solver']} ({result['b']['file']})",
             f"relative L2 error of u over all snapshots: {result['window_l2']:.4f}",
             "time [s]   L2(ux)   L2(uz)   max|u|   energy"]
    for k, t in enumerate(result["time"]):
        en = result["energy_norm"][k] if "energy_norm" in result else float("nan")
        lines.append(f"{t:8.4f}  {result['l2_ux'][k]:7.4f}  {result['l2_uz'][k]:7.4f}  {result['max_magnitude'][k]:7.4f}"
                     f"  {en:7.4f}")
    if "trace_l2_ux_median" in result:
        lines.append(f"receiver traces: median relative L2 misfit of ux {result['trace_l2_ux_median']:.4f}")
    if "strain_deficit_top_rows" in result:
        lines.append("strain deficit 1 - |eps_a|/|eps_b|, top rows 0..3: "
                     + ", ".join(f"{x:+.3f}" for x in result["strain_deficit_top_rows"])
                     + f"; interior {result['strain_deficit_interior']:+.3f}")
    for key in ("head_wave_a", "head_wave_b"):
        if key in result:
            hw = result[key]
            lines.append(f"head-wave picks ({key[-1]}): mean |pick - theory| = {hw['mean_abs_error_s']:.4f} s, "
                         f"head-wave/direct-P amplitude {hw['amplitude_ratio']:.3f}")
    return "\n".join(lines)
