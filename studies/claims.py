"""The paper's three claims about MPS (Uenishi 2009, sec. 3), each on a spacing ladder for every
method, against a reference whose own error is measured.

* Scene: the paper's plate and drive (uenishi2009), run as its upper half with a symmetry edge
  wherever the mid-plane is a node row (h <= 0.005 m; scene.symmetry), whole at the paper's 0.01 m.
* Reference: a ladder of its own, FDM o4 at REFERENCE spacings (courant 0.5, so that every paper
  snapshot time is a whole number of steps at every level). Each measure's value on it gets the
  observed order and Xing & Stern's band (compare.gci.ladder_estimate, formal order 4); the band of
  the finest level is the reference's uncertainty. A method's errors below REFERENCE_MARGIN times
  that uncertainty are not resolved by the reference: the cell is built from the resolved levels
  only, and has no verdict when fewer than two remain.
* Head waves: per line top_1, top_3 and top_5 (0.01, 0.03 and 0.05 m below the face at every
  spacing) the curl picks against x/cp + d cos(theta_c)/cs, whether the run shows the wave
  (compare.picks.HEAD_WAVE_RULE), the rise from the pick to the first lobe's peak; the error is
  the curl around the arrival (compare.claims.head_wave_window) against the reference's, relative L2.
* Late-time focusing: the mid-plane / face ratio of the peak |u| at 1.164 s for x >= 0.7 m
  (compare.focusing); the error is its relative difference from the reference's.
* Free-surface strain: the strain norm on the top row (compare.strain.row_strain_norm: each run's
  own node displacements at its own spacing, one operator for both solvers, sampled on the paper
  grid's 101 top-row nodes, which every level of the nested ladders holds, over the ten paper
  snapshots); the error is 1 - S / S_reference, positive where the run underestimates the strain.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import HEAD_WAVE_RULE
from compare.claims import CLAIMS, LINES, case_errors, claim_measures, claims_of, energy_kept, no_longer_from, reference_ladder
from mps.modes import corner_mode_zeta
from scene import load_scene

from .common import COST_MEASURE, PerMode, describe, open_result, scene_cost
from .sweep import Job, run_jobs
from .text import figures_of, table
from .verdicts import TARGETS, Cell, empty_cell, ladder_cell, time_to_target

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENE = "uenishi2009"
METHODS = {"FDM o2": ("fdm", {"order": 2}), "FDM o4": ("fdm", {"order": 4}),
           "MPS paper": ("mps", {}), "MPS paper cell": ("mps", {"layout": "cell"}),
           "MPS corrected": ("mps", {"scheme": "corrected"}), "MPS corrected cell": ("mps", {"scheme": "corrected", "layout": "cell"}),
           "MPS tlsph": ("mps", {"scheme": "tlsph"}), "MPS tlsph cell": ("mps", {"scheme": "tlsph", "layout": "cell"}),
           "MPS lsmps": ("mps", {"scheme": "lsmps"}), "MPS lsmps cell": ("mps", {"scheme": "lsmps", "layout": "cell"})}
SPACINGS = PerMode(smoke=(0.01, 0.005), quick=(0.01, 0.005, 0.0025), full=(0.01, 0.005, 0.0025, 0.00125))
REFERENCE = PerMode(smoke=(0.005, 0.0025, 0.00125), quick=(0.0025, 0.00125, 0.000625), full=(0.005, 0.0025, 0.00125, 0.000625, 0.0003125))
REFERENCE_CONFIG = {"order": 4}  # the preset's courant 0.5
REFERENCE_MARGIN = 10.0  # a reference resolves an error at least this many times its own uncertainty
CASES = {"head waves": "the curl around the head-wave arrival on top_1/3/5 against the reference's (relative L2)",
         "late-time focusing": "focusing ratio at 1.164 s against the reference's",
         "free-surface strain": "top-row strain norm against the reference's (1 - S / S_ref)"}
MEASURES = ("head_wave", "focus_ratio", "top_strain")  # the measure behind each case, in CASES' order
SCALARS = ("rise_lag", "focus_ratio", "top_strain")  # per run in the result
ZETAS = (0.05, 0.1, 0.15)  # lsmps hyperviscosities run beside the scene's own at the finest spacing


def reference_jobs(mode: str) -> list[Job]:
    """The reference ladder, coarse to fine (the finest is the reference other studies read)."""
    return [Job("fdm", SCENE, {**REFERENCE_CONFIG, "spacing": h}, half=True) for h in REFERENCE[mode]]


def method_jobs(mode: str) -> dict[tuple[str, float], Job]:
    return {(name, h): Job(solver, SCENE, {**cfg, "spacing": h}, half=True)
            for name, (solver, cfg) in METHODS.items() for h in SPACINGS[mode]}


def zeta_jobs(mode: str) -> dict[float, Job]:
    """lsmps at the finest spacing with each of ZETAS (the scene's own zeta is the ladder's run)."""
    return {z: Job("mps", SCENE, {"scheme": "lsmps", "hyperviscosity": z, "spacing": SPACINGS[mode][-1]}, half=True)
            for z in ZETAS}


ATTRS = {
    "pick_error": ("s", "mean |curl pick - head-wave time| on the line"), "shows_head_wave": ("1", "1: the run shows the head wave"),
    "line_rise_lag": ("s", "median time from the curl pick to the first lobe's peak on the line"),
    "amplitude_ratio": ("1", "head wave's size over the direct P wave's on the line"), "error": ("1", "error against the reference"),
    "rise_lag": ("s", "head-wave rise lag on top_5"), "focus_ratio": ("1", "mid-plane / face peak |u| at 1.164 s, x >= 0.7 m"),
    "top_strain": ("1", "strain norm on the top row over the paper grid's nodes and snapshots"), "cpu_time_s": ("s", "cost of the run"),
    "reference_value": ("1", "the measure on each reference level (the norm of an array's)"),
    "reference_order": ("1", "observed order of the measure on the reference ladder (finest three levels)"),
    "reference_band": ("1", "the reference's relative uncertainty (Xing & Stern band of its finest level)"),
    "reference_gci": ("1", "Roache's GCI of the reference's finest level (Fs 1.25)"),
    "reference_field_order": ("1", "observed order of u on the paper grid's nodes over the ten snapshots, reference ladder"),
    "scheme": (None, "method: solver, scheme and layout"), "line": (None, "receiver line"), "case": (None, "claim"),
    "measure": (None, "measure"), "claim": (None, "the paper's claim"), "level": ("m", "reference spacing"), "spacing": ("m", "spacing"),
    "energy_kept": ("1", "E(1.164 s) / E(drive's end)"), "zeta": ("1", "lsmps hyperviscosity"), "zeta_claim_holds": ("1", "1: holds"),
    "zeta_error": ("1", "lsmps error per case at the finest spacing"), "zeta_energy_kept": ("1", "E(1.164 s) / E(drive's end), lsmps"),
}


def _reference(files: dict, mode: str) -> tuple[dict, xr.Dataset]:
    """The reference's measures on its finest level, and the ladder's values, orders and bands."""
    runs = [open_result(files[j]) for j in reference_jobs(mode)]
    values, out = reference_ladder(runs, MEASURES + ("pick_error", "line_rise_lag"), formal_order=4.0)
    return {m: values[-1][m] for m in MEASURES}, out.assign_coords(level=list(REFERENCE[mode]))


def _zeta_sweep(files: dict, mode: str, ref: dict[str, np.ndarray]) -> xr.Dataset:
    """The lsmps runs of ZETAS at the finest spacing: each case's error, whether each claim holds,
    and the energy kept by the focusing time."""
    out = {"zeta_error": [], "zeta_claim_holds": [], "zeta_energy_kept": []}
    for job in zeta_jobs(mode).values():
        if job not in files:
            out["zeta_error"].append(np.full(len(CASES), np.nan))
            out["zeta_claim_holds"].append(np.full(3, np.nan))
            out["zeta_energy_kept"].append(np.nan)
            continue
        run = open_result(files[job])
        v = claim_measures(run)
        out["zeta_error"].append(case_errors(v, ref))
        out["zeta_claim_holds"].append([float(x) for x in claims_of(v["shows_head_wave"].min(), v["focus_ratio"],
                                                                    v["top_strain"], ref).values()])
        out["zeta_energy_kept"].append(energy_kept(run))
    return xr.Dataset({"zeta_error": (("zeta", "case"), np.array(out["zeta_error"])),
                       "zeta_claim_holds": (("zeta", "claim"), np.array(out["zeta_claim_holds"])),
                       "zeta_energy_kept": (("zeta",), np.array(out["zeta_energy_kept"]))},
                      coords={"zeta": list(ZETAS), "claim": list(CLAIMS), "case": list(CASES)})


def runs(mode: str) -> list[Job]:
    return list(method_jobs(mode).values()) + reference_jobs(mode) + list(zeta_jobs(mode).values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    files = run_jobs(outdir, runs(mode), scheduler)
    ref, ref_ds = _reference(files, mode)
    names, hs = list(METHODS), list(SPACINGS[mode])
    shape = (len(names), len(hs))
    per_line = {v: np.full(shape + (len(LINES),), np.nan) for v in ("pick_error", "line_rise_lag", "amplitude_ratio")}
    shows = np.zeros(shape + (len(LINES),), "int8")
    scalars = {v: np.full(shape, np.nan) for v in SCALARS}
    error, cpu, kept = np.full(shape + (len(CASES),), np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    for (name, h), job in method_jobs(mode).items():
        if job not in files:
            continue
        run = open_result(files[job])
        i, k = names.index(name), hs.index(h)
        values = claim_measures(run)
        for v in per_line:
            per_line[v][i, k] = values[v]
        shows[i, k] = values["shows_head_wave"]
        for v in SCALARS:
            scalars[v][i, k] = float(values[v])
        error[i, k] = case_errors(values, ref)
        cpu[i, k] = scene_cost(run)
        kept[i, k] = energy_kept(run)
    dims = ("scheme", "spacing")
    ds = xr.Dataset({**{v: (dims + ("line",), a) for v, a in per_line.items()}, "shows_head_wave": (dims + ("line",), shows),
                     **{v: (dims, a) for v, a in scalars.items()}, "error": (dims + ("case",), error),
                     "cpu_time_s": (dims, cpu), "energy_kept": (dims, kept)},
                    coords={"scheme": names, "spacing": hs, "line": list(LINES), "case": list(CASES),
                            "solver": ("scheme", [METHODS[n][0] for n in names])})
    ds = xr.merge([ds, ref_ds, _zeta_sweep(files, mode, ref)])
    ds.shows_head_wave.attrs["method"] = HEAD_WAVE_RULE
    ds.error.attrs["method"] = "; ".join(f"{c}: {m}" for c, m in CASES.items())
    ds.cpu_time_s.attrs["method"] = COST_MEASURE + "; runs at h <= 0.005 m are the upper half (scene.symmetry), priced twice"
    ds.attrs.update(mode=mode, scene=SCENE, reference=f"FDM o4, courant 0.5, h = {REFERENCE[mode][-1]:g} m (upper half)",
                    reference_margin=REFERENCE_MARGIN, lsmps_zeta=corner_mode_zeta(load_scene(SCENE).material, "node", 2.1))
    return describe(ds, ATTRS)


def plot(ds: xr.Dataset) -> Figure:
    """Each claim's error against spacing for every method, with the reference's uncertainty."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(CASES), figsize=(15, 4.6))
    bases = list(dict.fromkeys(str(n).removesuffix(" cell") for n in ds.scheme.values))  # one colour per scheme
    for ax, case, measure in zip(axes, CASES, MEASURES):
        band = float(ds.reference_band.sel(measure=measure))
        for name in map(str, ds.scheme.values):
            e = np.abs(ds.error.sel(scheme=name, case=case).values)
            ax.loglog(ds.spacing, np.where(e > 0, e, np.nan), "--" if name.endswith("cell") else "-", marker="o", ms=3,
                      label=name, color=f"C{bases.index(name.removesuffix(' cell'))}", lw=2.2 if name.startswith("FDM") else 1.2)
        ax.set_xticks(ds.spacing.values, [f"{1e3 * h:g}" for h in ds.spacing.values], minor=False)
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        if np.isfinite(band):
            ax.axhline(REFERENCE_MARGIN * band, color="k", ls=":", lw=1, label=f"{REFERENCE_MARGIN:g} x the reference's band")
        ax.set_xlabel("spacing h [mm]")
        ax.set_title(case, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|error| against the reference")
    axes[-1].legend(fontsize=7, ncol=2)
    fig.suptitle(f"The paper's claims on ladders ({ds.attrs['reference']}; dashed: cell layout)", fontsize=10)
    fig.tight_layout()
    return fig


# --- the study's report text: the claims per spacing, its section and its matrix cells ---

MATRIX = ("FDM o2", "FDM o4", "MPS paper", "MPS corrected", "MPS tlsph", "MPS lsmps")  # the node layout's columns


def claim_holds(ds: xr.Dataset, method: str) -> dict[str, np.ndarray]:
    """Per claim, per spacing, whether the paper's claim holds for the method's runs (claims_of;
    NaN where a run is missing)."""
    at = ds.sel(scheme=method)
    ok = np.isfinite(at.cpu_time_s.values)
    ref = {m: float(ds.reference_value.sel(measure=m).isel(level=-1)) for m in ("focus_ratio", "top_strain")}  # scalars: their values
    holds = claims_of(at.shows_head_wave.values.min(axis=-1), at.focus_ratio.values, at.top_strain.values, ref)
    return {k: np.where(ok, v.astype(float), np.nan) for k, v in holds.items()}


def claims_text(ds: xr.Dataset, method: str) -> str:
    hs = ds.spacing.values
    parts = []
    for claim, holds in claim_holds(ds, method).items():
        first = "holds" if holds[0] == 1 else "does not hold"
        end = no_longer_from(hs, holds)
        parts.append(f"'{claim}' {first} at h = {hs[0]:g} m" + ("" if holds[0] != 1 else
                     (f", no longer from h = {end:g} m" if end is not None else ", and still at the finest spacing run")))
    return f"{method}: " + "; ".join(parts)


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    margin = float(ds.attrs["reference_margin"])
    for m in ("MPS paper", "MPS lsmps"):
        findings.append("Headline: the paper's claims on a spacing ladder, " + claims_text(ds, m) + ".")
    ref_rows = [[str(m)] + list(ds.reference_value.sel(measure=m).values)
                + [float(ds[v].sel(measure=m)) for v in ("reference_order", "reference_gci", "reference_band")] for m in ds.measure.values]
    rows = []
    for m in ds.scheme.values:
        for h in ds.spacing.values:
            at = ds.sel(scheme=m, spacing=h)
            if not np.isfinite(float(at.cpu_time_s)):
                continue
            rows.append([m, float(h), "/".join("yes" if v else "no" for v in at.shows_head_wave.values),
                         float(at.pick_error.sel(line="top_5")), float(at.rise_lag), float(at.error.sel(case="head waves")),
                         float(at.focus_ratio), float(at.error.sel(case="late-time focusing")),
                         float(at.error.sel(case="free-surface strain")), float(at.energy_kept), float(at.cpu_time_s)])
    order = float(ds.reference_field_order)
    text = (__doc__.split("\n\n")[1] + f" Errors below {margin:g} times the reference's band are not resolved by it. "
            f"Observed order of the reference's displacement field (the paper grid's nodes, ten snapshots): {order:.2f}"
            + (" (below its formal 4: the paper's drive, one sine cycle of displacement, starts and stops with a jump of "
               "velocity, which no scheme resolves at a higher order)" if order < 3.7 else "") + ". "
            + ds.shows_head_wave.attrs["method"] + ".")
    zeta_rows, zeta_text = _zeta_rows(ds)
    findings.append(zeta_text)
    sections.append(dict(id="claims", title="The paper's claims on ladders: head waves, focusing and surface strain for every method",
                         text=text, images=figures_of(studies / "claims"),
                         tables=[table(["measure (norm of the lines' values)"] + [f"h = {h:g} m" for h in ds.level.values]
                                       + ["observed order", "GCI", "band"],
                                       ref_rows),
                                 table(["method", "h [m]", "head wave shown (top_1/3/5)", "pick error top_5 [s]",
                                        "rise lag top_5 [s]", "head-wave error", "focusing ratio", "focusing error",
                                        "strain deficit (1 - S/S_ref)", "energy kept at 1.164 s", "CPU [s]"], rows),
                                 table(["lsmps zeta", "head-wave error", "focusing error", "strain deficit", "misses head waves",
                                        "too little focusing", "underestimated strain", "energy kept at 1.164 s"], zeta_rows)]))


def _zeta_rows(ds: xr.Dataset) -> tuple[list[list], str]:
    """The hyperviscosity sweep's rows (the scene's own zeta first: the ladder's lsmps run at the
    finest spacing) and a finding on whether the claims' verdicts move with it."""
    h = float(ds.spacing[-1])
    own = ds.sel(scheme="MPS lsmps", spacing=h)
    holds = {k: v[-1] for k, v in claim_holds(ds, "MPS lsmps").items()}
    rows = [[f"{ds.attrs['lsmps_zeta']:.3g} (the scene's rule)"] + list(own.error.values)
            + ["yes" if holds[c] == 1 else "no" for c in holds] + [float(own.energy_kept)]]
    for z in ds.zeta.values:
        at = ds.sel(zeta=z)
        rows.append([f"{z:g}"] + list(at.zeta_error.values) + ["yes" if v == 1 else "no" for v in at.zeta_claim_holds.values]
                    + [float(at.zeta_energy_kept)])
    same = all(r[4:7] == rows[0][4:7] for r in rows)
    moved = np.ptp([[abs(v) for v in r[1:4]] for r in rows], axis=0)
    text = (f"lsmps hyperviscosity at h = {h:g} m, the scene's own zeta against {', '.join(f'{z:g}' for z in ds.zeta.values)}: "
            f"energy kept by 1.164 s {min(r[-1] for r in rows):.4f}-{max(r[-1] for r in rows):.4f}; the three claims' verdicts "
            + ("do not change" if same else "change") + " with the damping; the errors move by "
            + ", ".join(f"{d:.2g} ({c})" for d, c in zip(moved, ds.case.values)) + ".")
    return rows, text


def matrix(ds: xr.Dataset) -> list[Cell]:
    """The three claims' cells for every method, each from its ladder's levels that the reference
    resolves (errors at least REFERENCE_MARGIN times its band)."""
    mode, margin = ds.attrs.get("mode", "?"), float(ds.attrs["reference_margin"])
    wavelength = load_scene(SCENE).shortest_wavelength()
    hs, out = ds.spacing.values, []
    for (case, measure_text), measure in zip(CASES.items(), MEASURES):
        band = float(ds.reference_band.sel(measure=measure))
        err = np.abs(ds.error.sel(case=case).values)
        resolved = err >= margin * band if np.isfinite(band) else np.zeros_like(err, bool)
        cpu = np.where(resolved, ds.cpu_time_s.values, np.nan)
        fdm = [time_to_target(np.where(resolved[i], err[i], np.nan), cpu[i], TARGETS[0])[0]
               for i, m in enumerate(ds.scheme.values) if str(m).startswith("FDM")]
        fdm_cost = float(np.nanmin(fdm)) if np.isfinite(fdm).any() else np.nan
        for m in MATRIX:
            i = list(ds.scheme.values).index(m)
            n = int(resolved[i].sum())
            if n < 2 and (mode == "full" or n == 0):
                why = (f"the reference's band ({band:.2%}) exceeds a tenth of this method's errors at {len(hs) - n} of its "
                       f"{len(hs)} spacings" if np.isfinite(band) else "the reference ladder does not converge monotonically")
                out.append(empty_cell(case, m, why, "claims"))
                continue
            keep = resolved[i]
            out.append(ladder_cell(case, m, hs[keep], err[i][keep], cpu[i][keep], wavelength, fdm_cost,
                                   f"{measure_text}; reference band {band:.2g}", case, "claims", mode))
    return out
