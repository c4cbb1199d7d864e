"""The report's section on the cracked plate (studies/crack.py)."""
from pathlib import Path

import numpy as np
import xarray as xr

from .sections import _fmt, _images, _table


def _span(values: np.ndarray, scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    v = values[np.isfinite(values)] * scale
    return "n/a" if v.size == 0 else f"{fmt.format(v.min())} .. {fmt.format(v.max())}"


def crack_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for scene in ds.scene.values:
        for m in ds.scheme.values:
            for h in ds.spacing.values:
                at = {"scene": scene, "scheme": m, "spacing": h}
                cost = float(ds.cpu_time_s.sel(at))
                if not np.isfinite(cost):
                    continue
                err = float(ds.error_l2.sel(at))
                rows.append([str(scene).replace("_", " "), m, f"{h:g}", "reference" if not np.isfinite(err) else f"{err:.2%}",
                             _span(ds.scattered_amplitude_ratio.sel(at).values),
                             _span(ds.scattered_arrival_error.sel(at).values, 1e3, "{:+.1f}"),
                             _span(ds.tip_strain_ratio.sel(at).values), _span(ds.tip_strain_concentration.sel(at).values, 1, "{:.2f}"),
                             _fmt(cost)])
            e = ds.error_l2.sel(scene=scene, scheme=m).values
            ok = np.isfinite(e)
            if ok.any():
                findings.append(f"Cracked plate ({str(scene).replace('_', ' ')}), {m}: L2 error against the finest FDM "
                                + ", ".join(f"{x:.1%}" for x in e[ok]) + " at h = "
                                + ", ".join(f"{h:g}" for h in ds.spacing.values[ok])
                                + f" m (order {float(ds.order.sel(scene=scene, scheme=m)):.2f}).")
    text = (ds.attrs.get("method", "") + f" Reference: FDM o2 at h = {float(ds.attrs['reference_spacing']):g} m. "
            "Ranges are over the six receivers behind the crack (scattered wave) and over the tips.")
    sections.append(dict(id="crack", title="A plate with a crack: MPS against the converged FDM", text=text,
                         tables=[_table(["scene", "method", "h [m]", "L2 error", "scattered amplitude ratio",
                                         "scattered arrival error [ms]", "tip strain ratio", "tip strain concentration",
                                         "CPU [s]"], rows)],
                         images=_images(studies / "crack")))
