"""The paper's Figs. 4 (MPS) and 5 (FDM) on the paper plate, with difference maps, head-wave
picks, boundary-strain deficits and a verdict table (Uenishi 2009, sec. 3)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import HEAD_WAVE_RULE, boundary_deficit, error_norms, head_wave_picks, shows_head_wave, window_error
from compare.focusing import PAPER_TIME, RIGHT_PART_X, focusing
from mps import MPSConfig
from mps.patch import surface_ratios, uniform_strain_response
from scene import load_scene

from .claims import reference_jobs
from .common import COST_MEASURE, describe, open_result
from .sweep import Job, run_jobs
from .text import figures_of, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

ROLES = {"mps": "MPS", "lsmps": "MPS lsmps", "paper_fdm": "FDM o2", "reference": "FDM o4 (reference)"}  # stored as attrs role_*


def methods(mode: str) -> dict[str, Job]:
    """The paper's two methods and lsmps at the paper's spacing, and the claims study's reference
    (the finest level of its FDM o4 ladder, studies.claims: one run for both studies)."""
    return {"MPS": Job("mps", "uenishi2009", {}), "MPS lsmps": Job("mps", "uenishi2009", {"scheme": "lsmps"}),
            "FDM o2": Job("fdm", "uenishi2009", {"order": 2}), ROLES["reference"]: reference_jobs(mode)[-1]}
LINES = ("top_1", "top_3", "top_5")


FOCUS_SHORTFALL = 0.15  # a method's mid/surface ratio this far below the reference's is "too little focusing"
FOCUS_RULE = (f"focusing at t = {PAPER_TIME:.3f} s for x >= {RIGHT_PART_X} m: ratio of the peak |u| on the mid-plane row to "
              f"that on the faces (compare.focusing); too little when the ratio falls more than "
              f"{FOCUS_SHORTFALL:.0%} below the reference FDM's")


ATTRS = {  # what each result variable is (units, long_name)
    "strain_deficit": ("1", "1 - |eps_MPS| / |eps_FDM| in a row next to a face"),
    "interior_deficit": ("1", "the same deficit inside the plate"),
    "corner_deficit": ("1", "the same deficit at the corners"),
    "pick_error": ("s", "mean |curl pick - head-wave time| on the line"),
    "amplitude_ratio": ("1", "head wave's size over the direct P wave's on the line"),
    "shows_head_wave": ("1", "1: the run shows the head wave on the line (see method)"),
    "first_pick": ("s", "curl pick at the line's first receiver"),
    "head_rise_lag": ("s", "median time from the curl pick to the first lobe's peak"),
    "too_little_focusing": ("1", "1: the run focuses too little (see method)"),
    "window_error_vs_reference": ("1", "relative L2 of u over all snapshots against the reference FDM"),
    "cpu_time_s": ("s", "cost of the run"),
    "static_edge_ratio": ("1", "MPS volumetric strain seen / imposed on the top edge, uniform strain (mps.patch)"),
    "static_corner_ratio": ("1", "the same at a corner"),
    "head_wave_pick_mps": ("s", "MPS curl pick on the line top_5"),
    "head_wave_pick_fdm": ("s", "FDM o2 curl pick on the line top_5"),
    "head_wave_theory": ("s", "head-wave time x/cp + d cos(theta_c)/cs on the line top_5"),
    "hw_x": ("m", "x of the head-wave receivers"),
    "face": (None, "face of the plate"), "row": ("1", "row counted from the face"), "corner": (None, "corner of the plate"),
    "run": (None, "run"), "line": (None, "receiver line"), "shown": (None, "run shown in the paper figures"),
    "snapshot_time": ("s", "snapshot time"), "x": ("m", "reference x coordinate"), "z": ("m", "reference z coordinate"),
}


def runs(mode: str) -> list[Job]:
    return list(methods(mode).values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    jobs = methods(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    loaded = {name: open_result(files[job]) for name, job in jobs.items()}
    mps_run, fdm_run, ref = loaded[ROLES["mps"]], loaded[ROLES["paper_fdm"]], loaded[ROLES["reference"]]
    norms = error_norms(mps_run, fdm_run)
    dfc = boundary_deficit(mps_run, fdm_run)
    scene = load_scene("uenishi2009")
    mat = scene.material
    names = list(jobs)
    pick_err = np.full((len(names), len(LINES)), np.nan)
    amp = np.full_like(pick_err, np.nan)
    shows = np.zeros_like(pick_err, dtype="int8")
    first_pick = np.full_like(pick_err, np.nan)
    rise = np.full_like(pick_err, np.nan)
    picks = {}
    for m, name in enumerate(names):
        for k, line in enumerate(LINES):
            hw = picks[(name, line)] = head_wave_picks(loaded[name], line)
            pick_err[m, k] = float(hw.mean_abs_error)
            amp[m, k] = float(hw.amplitude_ratio)
            first_pick[m, k] = float(hw.pick[0])
            rise[m, k] = float(hw.median_rise_lag)
            shows[m, k] = int(shows_head_wave(hw, mat.cp(2), mat.cs()))
    # the particle model's own strain at the free surface, statically (mps.patch)
    patch = uniform_strain_response(scene, MPSConfig(), 1e-4 * np.eye(2))
    ds = xr.merge([norms, dfc.rename({"deficit": "strain_deficit"})])
    ds["pick_error"] = (("run", "line"), pick_err, {"units": "s", "method": "mean |curl pick - head-wave time|"})
    ds["amplitude_ratio"] = (("run", "line"), amp, {"units": "1", "method": "max|curl| / max|du_x/dx| on the line"})
    ds["shows_head_wave"] = (("run", "line"), shows, {"method": HEAD_WAVE_RULE})
    ds["first_pick"] = (("run", "line"), first_pick, {"units": "s"})
    ds["head_rise_lag"] = (("run", "line"), rise, {"units": "s", "method": "median time from the curl pick to the "
                                                   "first lobe's peak (compare.picks.first_lobe_lag)"})
    focus = {n: focusing(loaded[n]) for n in names}
    ref_ratio = float(focus[ROLES["reference"]].ratio)
    for v in ("peak", "mid_peak", "surface_peak", "ratio"):
        ds[f"focus_{v}"] = (("run",), np.array([float(focus[n][v]) for n in names]), dict(focus[names[0]][v].attrs))
    ds["focus_shortfall"] = (("run",), 1 - ds.focus_ratio.values / ref_ratio,
                             {"units": "1", "long_name": "1 - focus_ratio / the reference's"})
    ds["too_little_focusing"] = (("run",), (ds.focus_shortfall.values > FOCUS_SHORTFALL).astype("int8"),
                                 {"method": FOCUS_RULE})
    ds["window_error_vs_reference"] = (("run",), np.array([window_error(loaded[n], ref) for n in names]))
    ds["cpu_time_s"] = (("run",), np.array([float(loaded[n].attrs["cpu_time_s"]) for n in names]), {"units": "s", "method": COST_MEASURE})
    edge, corner = surface_ratios(patch)
    ds["static_edge_ratio"] = ((), edge)
    ds["static_corner_ratio"] = ((), corner)
    hw_mps, hw_fdm = picks[(ROLES["mps"], "top_5")], picks[(ROLES["paper_fdm"], "top_5")]
    ds = ds.assign_coords(run=names, line=list(LINES), hw_x=hw_mps.receiver_x.values)
    ds["head_wave_pick_mps"] = ("hw_x", hw_mps.pick.values)
    ds["head_wave_pick_fdm"] = ("hw_x", hw_fdm.pick.values)
    ds["head_wave_theory"] = ("hw_x", hw_mps.theory.values)
    # the paper's figures 4 and 5: the methods' snapshots and the reference's on the paper grid's
    # nodes (its finer grid holds them), so that plot() needs no run file
    shown = [ROLES[r] for r in ("mps", "lsmps", "paper_fdm", "reference")]
    on_grid = lambda run: run.sel(x=mps_run.x, z=mps_run.z, method="nearest")
    for c in ("ux", "uz"):
        ds[f"snapshot_{c}"] = (("shown", "snapshot_time", "z", "x"), np.stack([on_grid(loaded[n])[c].values for n in shown]),
                               {"units": "m", "long_name": f"{c} of the paper figures"})
    ds = ds.assign_coords(shown=shown, snapshot_time=("snapshot_time", mps_run.time.values, {"units": "s"}),
                          x=mps_run.x, z=mps_run.z)
    ref_job = jobs[ROLES["reference"]]
    ds.attrs.update({f"role_{r}": name for r, name in ROLES.items()}, mode=mode,
                    reference=f"FDM o4 at h = {ref_job.config['spacing']:g} m, the claims study's finest level")
    return describe(ds, ATTRS)


def _snapshot_grid(ds: xr.Dataset, c: str) -> Figure:
    """The paper's snapshots of one component (its figs. 3-4): the paper's MPS, lsmps and the
    paper's FDM at the paper's spacing and the reference on the same nodes, then each method minus
    the reference on one symmetric scale shared by the difference columns; one colour bar per
    column, the plate at its true aspect ratio."""
    import matplotlib.pyplot as plt
    roles = ("mps", "lsmps", "paper_fdm", "reference")
    fields = {r: ds[f"snapshot_{c}"].sel(shown=ds.attrs[f"role_{r}"]) for r in roles}
    ref = fields["reference"]
    nt = ds.sizes["snapshot_time"]
    lim = float(max(np.abs(f).max() for f in fields.values()))
    diff_lim = float(max(np.abs(fields[r] - ref).max() for r in roles[:3])) or 1.0
    columns = [(fields[r], ds.attrs[f"role_{r}"], False) for r in roles]
    columns += [(fields[r] - ref, f"{ds.attrs[f'role_{r}']} - reference", True) for r in roles[:3]]
    fig, axes = plt.subplots(nt, len(columns), figsize=(20, 0.62 * nt + 1.6), sharex=True, sharey=True)
    bars = []
    for col, (field, title, is_diff) in enumerate(columns):
        scale = diff_lim if is_diff else lim
        for k in range(nt):
            ax = axes[k, col]
            im = ax.pcolormesh(ds.x, ds.z, 1e6 * field.isel(snapshot_time=k), cmap="PuOr_r" if is_diff else "RdBu_r",
                               vmin=-1e6 * scale, vmax=1e6 * scale, shading="auto")
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            if col == 0:
                ax.set_ylabel(f"t = {float(ds.snapshot_time[k]):.3f} s\nz [m]", fontsize=7)
        axes[0, col].set_title(title, fontsize=8)
        axes[-1, col].set_xlabel("x [m]", fontsize=7)
        bars.append((im, col, f"{c} {'difference ' if is_diff else ''}[um], +/-{1e6 * scale:.3g}"))
    fig.subplots_adjust(left=0.04, right=0.995, top=0.95, bottom=0.13, wspace=0.1, hspace=0.1)
    for im, col, label in bars:  # one bar under each column, placed once the panels are laid out
        box = axes[-1, col].get_position()
        cax = fig.add_axes([box.x0, 0.045, box.width, 0.012])
        fig.colorbar(im, cax=cax, orientation="horizontal").set_label(label, fontsize=7)
        cax.tick_params(labelsize=6)
    fig.suptitle(f"Paper plate (Uenishi 2009, figs. 3-4), {c} at h = 0.01 m against the reference "
                 f"({ds.attrs.get('reference', 'FDM o4')}); the difference columns share one scale", fontsize=10, y=0.995)
    return fig


def plot(ds: xr.Dataset) -> Figure:
    """ux snapshots of the three methods and the reference, and their differences (_snapshot_grid)."""
    return _snapshot_grid(ds, "ux")


def plot_uz(ds: xr.Dataset) -> Figure:
    """uz snapshots of the three methods and the reference, and their differences (_snapshot_grid)."""
    return _snapshot_grid(ds, "uz")


def plot_picks(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(ds.hw_x, ds.head_wave_theory, "k-", label="head wave x/cp + d cos(theta_c)/cs")
    ax.plot(ds.hw_x, ds.hw_x / load_scene("uenishi2009").material.cp(2), "k:", label="direct P x/cp")
    ax.plot(ds.hw_x, ds.head_wave_pick_fdm, "o", ms=3, label="FDM pick (curl)")
    ax.plot(ds.hw_x, ds.head_wave_pick_mps, "x", ms=3, label="MPS pick (curl)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("arrival 5 rows below the top face [s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    ref, mps_, o2 = (ds.attrs[f"role_{r}"] for r in ("reference", "mps", "paper_fdm"))
    at = lambda run, line="top_5": {"run": run, "line": line}
    ref_h = ds.attrs.get("reference", "the reference")
    findings.append(f"Paper plate, MPS vs FDM (same 20 x 101 points): relative L2 error of ux {float(ds.l2_ux.min()):.3f}-"
                    f"{float(ds.l2_ux.max()):.3f}, of uz {float(ds.l2_uz.min()):.3f}-{float(ds.l2_uz.max()):.3f} over the snapshots; "
                    f"against {ref_h} the MPS run is off by {float(ds.window_error_vs_reference.sel(run=mps_)):.3f}, "
                    f"lsmps by {float(ds.window_error_vs_reference.sel(run=ds.attrs['role_lsmps'])):.3f} "
                    f"and the paper's order-2 FDM by {float(ds.window_error_vs_reference.sel(run=o2)):.3f}.")
    shown = {m: bool(ds.shows_head_wave.sel(run=m).min()) for m in (mps_, o2)}
    lag = {m: 1e3 * float(ds.head_rise_lag.sel(at(m))) for m in (mps_, o2, ref)}
    findings.append("Von Schmidt (head) waves at the paper's spacing: MPS " + ("shows them on every line" if shown[mps_] else
                    "misses them on at least one line") + f" (curl picks 5 rows below the top within "
                    f"{float(ds.pick_error.sel(at(mps_))):.4f} s of x/cp + d cos(theta_c)/cs; head-wave/P amplitude in windows "
                    f"around each arrival {float(ds.amplitude_ratio.sel(at(mps_))):.2f} against the reference's "
                    f"{float(ds.amplitude_ratio.sel(at(ref))):.2f}); the rise from the pick to the first lobe's peak takes "
                    f"{lag[mps_]:.0f} ms against the reference's {lag[ref]:.0f} ms (the paper's order-2 FDM {lag[o2]:.0f} ms, "
                    + ("which shows them" if shown[o2] else "which misses them on a line") + "). The paper's finding that MPS "
                    "misses them is " + ("not reproduced at this spacing" if shown[mps_] else "reproduced at this spacing")
                    + " (the claims study follows it down the ladder).")
    verdict = "reproduced" if int(ds.too_little_focusing.sel(run=mps_)) else "not reproduced"
    findings.append(f"Wave focusing at {PAPER_TIME:.3f} s (x >= 0.7 m): the mid-plane/face peak |u| ratio is "
                    f"{float(ds.focus_ratio.sel(run=mps_)):.2f} for MPS, {float(ds.focus_ratio.sel(run=o2)):.2f} for the paper's "
                    f"FDM and {float(ds.focus_ratio.sel(run=ref)):.2f} for the reference "
                    f"(peak |u| {float(ds.focus_peak.sel(run=mps_)):.3g}, "
                    f"{float(ds.focus_peak.sel(run=o2)):.3g}, {float(ds.focus_peak.sel(run=ref)):.3g} m): MPS falls "
                    f"{float(ds.focus_shortfall.sel(run=mps_)):.0%} short, the paper's FDM "
                    f"{float(ds.focus_shortfall.sel(run=o2)):.0%}; the paper's claim of too little focusing in MPS is {verdict} "
                    "at this spacing.")
    deficit = float(ds.strain_deficit.sel(face="top", row=0))
    findings.append("Free-surface strain: the MPS displacement gradient on the top row is "
                    + ("below" if deficit > 0 else "above") + f" the FDM's at the same spacing (deficit {deficit:+.3f}; interior "
                    f"{float(ds.interior_deficit):+.3f}), while the particle model's own strain measure sees "
                    f"{float(ds.static_edge_ratio):.2f} of a uniform strain on an edge and {float(ds.static_corner_ratio):.2f} at a "
                    "corner (static check, mps.patch): the paper's 'underestimated strain' is "
                    + ("the displacement field's too" if deficit > 0 else "not the displacement field's; it is the model's "
                       "internal measure where that ratio is below 1") + ".")
    rows = []
    for m in ds.run.values:
        for ln in ds.line.values:
            rows.append([m, ln, "yes" if int(ds.shows_head_wave.sel(at(m, ln))) else "no", float(ds.first_pick.sel(at(m, ln))),
                         float(ds.pick_error.sel(at(m, ln))), float(ds.amplitude_ratio.sel(at(m, ln))),
                         float(ds.head_rise_lag.sel(at(m, ln)))])
    focus_rows = [[m, float(ds.focus_peak.sel(run=m)), float(ds.focus_mid_peak.sel(run=m)), float(ds.focus_surface_peak.sel(run=m)),
                   float(ds.focus_ratio.sel(run=m)), float(ds.focus_shortfall.sel(run=m)),
                   "yes" if int(ds.too_little_focusing.sel(run=m)) else "no"] for m in ds.run.values]
    sections.append(dict(id="paper", title="Paper figures 4 and 5, difference maps, head-wave and focusing verdicts",
                         text=ds.shows_head_wave.attrs.get("method", "") + ". " + ds.too_little_focusing.attrs.get("method", ""),
                         tables=[table(["method", "line", "shows head wave", "first pick [s]", "mean |pick - theory| [s]",
                                         "head/P amplitude (windowed)", "rise to first lobe [s]"], rows),
                                 table(["method", "peak |u| x>=0.7 [m]", "mid-plane peak [m]", "face peak [m]", "mid/face",
                                         "shortfall vs reference", "too little focusing"], focus_rows),
                                 table(["time [s]", "L2 ux", "L2 uz", "max |u|"],
                                        zip(ds.time.values, ds.l2_ux.values, ds.l2_uz.values, ds.max_magnitude.values)),
                                 table(["method", "error vs reference", "time loop CPU [s]"],
                                        zip(ds.run.values, ds.window_error_vs_reference.values, ds.cpu_time_s.values))],
                         images=figures_of(studies / "paper", snapshot_captions(ds))))


def snapshot_captions(ds: xr.Dataset) -> dict[str, str]:
    """The snapshot figures' captions, from the snapshots they show: each method's largest
    difference from the reference against the largest displacement."""
    out = {}
    for name, c in (("plot", "ux"), ("plot_uz", "uz")):
        ref = ds[f"snapshot_{c}"].sel(shown=ds.attrs["role_reference"])
        peak = float(np.abs(ref).max())
        shown = {ds.attrs[f"role_{r}"]: ds[f"snapshot_{c}"].sel(shown=ds.attrs[f"role_{r}"]) for r in ("mps", "lsmps", "paper_fdm")}
        diffs = ", ".join(f"{m} {float(np.abs(f - ref).max()) / peak:.0%}" for m, f in shown.items())
        out[name] = (f"The paper's {c} snapshots at h = 0.01 m beside the reference ({ds.attrs.get('reference', '')}), "
                     f"and each method minus the reference on one scale: the largest difference over the ten snapshots, "
                     f"against the reference's peak |{c}|, is {diffs}.")
    return out
