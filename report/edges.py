"""The report's section on the absorbing edges (studies.absorbing): the reflection table and its verdicts."""
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import figures_of


def absorbing_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    default = int(ds.attrs["mps_default_width"])
    cases = [str(c) for c in ds.case.values]
    bound = {c: float(ds.bound.sel(case=c)) for c in cases}
    for s, solver in zip(ds.scheme.values, ds.solver.values):
        if solver != "mps":
            continue
        r = {c: float(ds.reflection.sel(scheme=s, case=c, width=default)) for c in cases}
        missed = [c for c in cases if not r[c] <= bound[c]]
        findings.append(f"Absorbing MPS edges ({s}, the default sponge of {default} rows, "
                        f"{float(ds.width_wavelengths.sel(width=default)):.2f} dominant P wavelengths, at h = "
                        f"{ds.attrs['spacing']:g} m): reflection " + ", ".join(f"{c} {100 * r[c]:.2f} %" for c in cases)
                        + " at normal incidence; " + ("every bound (" + ", ".join(f"{c} {100 * bound[c]:g} %" for c in cases)
                                                      + ") met." if not missed else "bound missed for " + ", ".join(missed) + "."))
    header = ["method", "layer width [rows]", "width [P wavelengths]"] + [f"{c} reflection" for c in cases] + ["CPU of the P run [s]"]
    rows = []
    for s in ds.scheme.values:
        for w in ds.width.values:
            r = ds.reflection.sel(scheme=s, width=w).values
            if not np.isfinite(r).any():
                continue
            mark = " (MPS default)" if int(w) == default and not str(s).startswith("FDM") else ""
            rows.append([str(s), f"{int(w)}{mark}", f"{float(ds.width_wavelengths.sel(width=w)):.2f}"]
                        + ["-" if not np.isfinite(x) else f"{100 * x:.2g} %" for x in r]
                        + [f"{float(ds.cpu_time_s.sel(scheme=s, width=w)):.3g}"])
    worst = {c: float(np.nanmax(ds.reflection.sel(case=c, width=default).where(ds.solver == "mps"))) for c in cases}
    caption = (f"Reflection against the layer's width, each case's bound dotted; at the MPS default ({default} rows) the "
               "worst MPS scheme reflects " + ", ".join(f"{c} {100 * worst[c]:.2f} %" for c in cases) + ".")
    sections.append(dict(id="absorbing", title="Absorbing edges: the MPS sponge against the FDM's CPML",
                         text=ds.reflection.attrs.get("method", ""), tables=[[header] + rows],
                         images=figures_of(studies / "absorbing", {"plot": caption})))
