"""The reflection of the absorbing edges: the MPS sponge (mps.edges) against the FDM's CPML.

Three pulses meet an absorbing right edge at normal incidence, in the Lamb material with its 2 Hz
Ricker line force: a P pulse (a horizontal force on a symmetry edge, the bottom: its P wave runs
along x, its S wave has a node there), an S pulse (a vertical force on a symmetry edge, the left:
the P wave has the node) and a Rayleigh pulse (the vertical force on the free top face, on the
left symmetry edge). A receiver 0.3 m from the source records the pulse's component; the
absorbing edge lies 0.6 m beyond it. The other edges lie so far that their first echo reaches the
receiver after the window, and the reference moves the absorbing edge out as far (a free edge),
so that the two runs differ by the layer's reflection alone. Reflection = max |trace - reference|
from 1.2 periods before the reflected pulse's arrival to 1.2 periods after its return from the
far end of the layer, over max |reference| within 1.2 periods of the direct arrival, against the
layer's width in rows of particles or cells, for the MPS paper and lsmps schemes (node layout;
the quick mode runs the paper scheme alone) and the FDM (order 2, CPML)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from mps.edges import default_width
from scene import load_scene

from .common import PerMode, open_result, scene_cost
from .sweep import Job, run_jobs
from .text import figures_of

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENE = "lamb_block"  # the material, the force's Ricker and the free edges
SPACING = PerMode(quick=0.025, full=0.0125)
WIDTHS = PerMode(quick=(10,), full=(10, 20, 40, 80))
METHODS = (("mps", {"scheme": "paper"}, "MPS paper"), ("mps", {"scheme": "lsmps"}, "MPS lsmps"),
           ("fdm", {"order": 2}, "FDM o2"))
OFFSET, MARGIN = 0.3, 0.6  # m: receiver from the source; the absorbing edge from the receiver
WINDOW = 1.2  # periods either side of an arrival
CASES = ("P", "S", "Rayleigh")
BOUND = {"P": 0.01, "S": 0.01, "Rayleigh": 0.02}  # the acceptance: at most 1 % body, 2 % Rayleigh
# per case: the symmetry edge through the source, the force's components, the surface (Rayleigh)
LAYOUT = {"P": ("bottom", (1.0, 0.0), None), "S": ("left", (0.0, -1.0), None), "Rayleigh": ("left", (0.0, -1.0), "top")}


def _speeds() -> dict[str, float]:
    m = load_scene(SCENE).material
    return {"P": m.cp(2), "S": m.cs(), "Rayleigh": m.cR(2)}


def _period() -> float:
    return load_scene(SCENE).forces[0].wavelet.period


def arrivals(case: str) -> tuple[float, float]:
    """(direct, reflected) arrival times [s] of the case's pulse at the receiver (the Ricker's centre 1.5 T)."""
    c, t0 = _speeds()[case], 1.5 * _period()
    return t0 + OFFSET / c, t0 + (OFFSET + 2 * MARGIN) / c


def echo_window(case: str, width_m: float) -> tuple[float, float]:
    """The window [s] of the reflection of a layer width_m thick: from WINDOW periods before the
    reflected pulse's arrival to WINDOW periods after its return from the layer's far end."""
    t_r, T = arrivals(case)[1], _period()
    return t_r - WINDOW * T, t_r + WINDOW * T + 2 * width_m / _speeds()[case]


def overrides(case: str, reference: bool, mode: str) -> dict:
    """The case's scene as overrides of SCENE. The source lies on a symmetry edge (its force along
    the plane), the receiver OFFSET from it along x and the right edge MARGIN beyond the receiver,
    absorbing. The other edges (free; the Rayleigh case's top is its surface) lie so far that their
    first P echo reaches the receiver after the echo window of the widest layer, and so does the
    reference's right edge (free), so that the two runs differ by the layer's reflection alone."""
    T, cp = _period(), _speeds()["P"]
    end = echo_window(case, max(widths(mode)) * SPACING[mode])[1]
    far = math.ceil(max(0.0, (cp * (end - 1.5 * T + WINDOW * T) - MARGIN) / 2) / 0.1) * 0.1 + MARGIN
    right = far if reference else MARGIN
    mirror, (fx, fz), free = LAYOUT[case]
    if mirror == "bottom":  # P: the source at (far, 0)
        xs, zs, Lx, Lz = far, 0.0, far + OFFSET + right, far
    elif free is None:  # S: the source at (0, far)
        xs, zs, Lx, Lz = 0.0, far, OFFSET + right, 2 * far
    else:  # Rayleigh: the source at (0, far) on the top face
        xs, zs, Lx, Lz = 0.0, far, OFFSET + right, far
    kinds = {e: "free" for e in ("left", "right", "bottom", "top")}
    kinds[mirror] = "symmetry"
    kinds["right"] = "free" if reference else "absorbing"
    out = {"geometry.Lx": round(Lx, 6), "geometry.Lz": round(Lz, 6), "duration": round(end, 6),
           "forces.0.x": round(xs, 6), "forces.0.z": round(zs, 6), "forces.0.fx": fx, "forces.0.fz": fz,
           "receivers.points": [[round(xs + OFFSET, 6), round(zs, 6)]]}
    out.update({f"boundaries.{e}.kind": k for e, k in kinds.items()})
    return out


def _width_key(solver: str) -> str:
    return "pml_width" if solver == "fdm" else "absorbing_width"


def methods(mode: str) -> tuple:
    """The quick mode measures the paper scheme's sponge and the CPML (lsmps's sponge reflects the same, to
    0.05 % points in the full table)."""
    return METHODS if mode == "full" else tuple(m for m in METHODS if m[2] != "MPS lsmps")


def jobs(mode: str) -> dict[tuple, Job]:
    h = SPACING[mode]
    out = {}
    for solver, cfg, name in methods(mode):
        for case in CASES:
            out[(name, case, None)] = Job(solver, SCENE, {**cfg, "spacing": h}, overrides(case, True, mode))
            for w in widths(mode):
                out[(name, case, w)] = Job(solver, SCENE, {**cfg, "spacing": h, _width_key(solver): w},
                                           overrides(case, False, mode))
    return out


def widths(mode: str) -> list[int]:
    """The mode's widths and the MPS default width at its spacing, ascending."""
    return sorted(set(WIDTHS[mode]) | {mps_default_width(mode)})


def mps_default_width(mode: str) -> int:
    return default_width(load_scene(SCENE), SPACING[mode])


def reflection(case: str, test: xr.Dataset, ref: xr.Dataset, width_m: float) -> float:
    """max |test - ref| within the echo window over max |ref| within WINDOW periods of the direct
    arrival, on the case's component (ux for P, uz otherwise)."""
    var = "trace_ux" if case == "P" else "trace_uz"
    t = ref.trace_time.values
    a, b = test[var].values[0], ref[var].values[0]
    n = min(len(a), len(b))
    direct = arrivals(case)[0]
    T = _period()
    lo, hi = echo_window(case, width_m)
    echo = (t[:n] >= lo) & (t[:n] <= hi)
    near = (t[:n] >= direct - WINDOW * T) & (t[:n] <= direct + WINDOW * T)
    return float(np.abs(a[:n] - b[:n])[echo].max() / np.abs(b[:n])[near].max())


def runs(mode: str) -> list[Job]:
    return list(jobs(mode).values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    todo = jobs(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    names, ws = [m[2] for m in methods(mode)], widths(mode)
    R = np.full((len(names), len(CASES), len(ws)), np.nan)
    cost = np.full((len(names), len(ws)), np.nan)
    for (name, case, w), job in todo.items():
        ref_job = todo[(name, case, None)]
        if w is None or job not in files or ref_job not in files:
            continue
        test = open_result(files[job])
        m, c, k = names.index(name), CASES.index(case), ws.index(w)
        R[m, c, k] = reflection(case, test, open_result(files[ref_job]), w * SPACING[mode])
        if case == "P":
            cost[m, k] = scene_cost(test)
    h = SPACING[mode]
    T, cp = _period(), _speeds()["P"]
    ds = xr.Dataset(
        {"reflection": (("scheme", "case", "width"), R,
                        {"units": "1", "long_name": "reflected over incident amplitude at normal incidence",
                         "method": __doc__.split("\n\n")[1].replace("\n", " ")}),
         "cpu_time_s": (("scheme", "width"), cost, {"units": "s", "long_name": "cost of the P case's run"}),
         "bound": (("case",), [BOUND[c] for c in CASES], {"units": "1", "long_name": "acceptance bound"})},
        coords={"scheme": names, "case": list(CASES), "width": ws,
                "solver": ("scheme", [m[0] for m in methods(mode)]),
                "width_wavelengths": ("width", [w * h / (cp * T) for w in ws])})
    ds.width.attrs.update(units="1", long_name="layer width in rows of particles (MPS) or cells (FDM)")
    ds.width_wavelengths.attrs.update(units="1", long_name="layer width in dominant P wavelengths cp T")
    ds.attrs.update(mode=mode, spacing=h, mps_default_width=mps_default_width(mode),
                    points_per_s_wavelength=_speeds()["S"] * T / h)
    return ds


def default_verdicts(ds: xr.Dataset) -> dict[str, dict[str, float]]:
    """{scheme: {case: reflection}} at the MPS default width, for the MPS schemes."""
    w = int(ds.attrs["mps_default_width"])
    return {str(s): {str(c): float(ds.reflection.sel(scheme=s, case=c, width=w)) for c in ds.case.values}
            for s, solver in zip(ds.scheme.values, ds.solver.values) if solver == "mps"}


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(CASES), figsize=(9.5, 3.4), sharey=True)
    w = ds.width.values
    for ax, case in zip(axes, ds.case.values):
        for i, s in enumerate(ds.scheme.values):
            r = ds.reflection.sel(scheme=s, case=case).values
            ok = np.isfinite(r)
            ax.loglog(w[ok], 100 * r[ok], "o-" if str(s).startswith("FDM") else "s--", color=f"C{i}", label=str(s))
        ax.axhline(100 * float(ds.bound.sel(case=case)), color="k", lw=0.8, ls=":")
        ax.axvline(int(ds.attrs["mps_default_width"]), color="0.6", lw=0.8)
        ax.set_title(f"{case} pulse", fontsize=9)
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        default = int(ds.attrs["mps_default_width"])
        ticks = [int(x) for x in w if x != default]  # the default is the grey line, labelled on it
        ax.set_xticks(ticks, [str(x) for x in ticks], fontsize=7)
        ax.annotate(f"default {default}", (default, 0.98), xycoords=("data", "axes fraction"), fontsize=6, ha="right",
                    va="top", rotation=90, color="0.4")
        ax.set_xlabel("layer width [rows]")
    axes[0].set_ylabel("reflection [%]")
    axes[-1].legend(fontsize=7)
    fig.suptitle(f"Absorbing edges at h = {ds.attrs['spacing']:g} m: dotted, the bound; grey, the MPS default width",
                 fontsize=9)
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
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

