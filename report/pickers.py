"""The report's section comparing the head-wave picker with ObsPy's (studies/pickers.py)."""
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import figures_of
from .sections import _table


def pickers_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for run in ds.run.values:
        for line in ds.line.values:
            cells = []
            for p in ds.picker.values:
                at = {"run": run, "line": line, "picker": p}
                missing = int(ds.missing_picks.sel(at))
                cells.append(f"{1e3 * float(ds.median_abs_error.sel(at)):.1f} / {1e3 * float(ds.worst_abs_error.sel(at)):.1f}"
                             + (f" ({missing} missing)" if missing else ""))
            rows.append([run, line] + cells)
    ref = [r for r in ds.run.values if "reference" in str(r)]
    if ref:
        med = {p: 1e3 * ds.median_abs_error.sel(run=ref[0], picker=p).values for p in ds.picker.values}
        best = min(med, key=lambda p: float(np.nanmax(med[p])))
        findings.append("Head-wave pickers on the reference FDM's curl traces (median |pick - theory| over lines "
                        + ", ".join(ds.line.values) + "): "
                        + "; ".join(f"{p} {np.nanmin(v):.1f}-{np.nanmax(v):.1f} ms" for p, v in med.items())
                        + f". The {best} picker is the closest to the theory" + (
                            ", so the studies keep it." if best.startswith("envelope") else "."))
    sections.append(dict(id="pickers", title="The head-wave picker against ObsPy's AIC and STA/LTA",
                         text=ds.attrs.get("method", ""),
                         tables=[_table(["run", "line"] + [f"{p}: median / worst |error| [ms]" for p in ds.picker.values], rows)],
                         images=figures_of(studies / "pickers")))
