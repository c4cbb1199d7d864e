"""The report's sections: each reads one study's stored result (or the bench's JSON) and adds its
findings and a section (title, text, tables, images) for the page."""
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import figures_of, order_text, orders_text


def _fmt(x):
    return f"{x:.4g}" if isinstance(x, (float, np.floating)) else str(x)


def _table(header, rows):
    return [list(header)] + [[_fmt(c) for c in r] for r in rows]


def paper_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    ref, mps_, o2 = (ds.attrs[f"role_{r}"] for r in ("reference", "mps", "paper_fdm"))
    at = lambda run, line="top_5": {"run": run, "line": line}
    findings.append(f"Paper plate, MPS vs FDM (same 20 x 101 points): relative L2 error of ux {float(ds.l2_ux.min()):.3f}-"
                    f"{float(ds.l2_ux.max()):.3f}, of uz {float(ds.l2_uz.min()):.3f}-{float(ds.l2_uz.max()):.3f} over the snapshots; "
                    f"against the order-4 FDM at h/2 the MPS run is off by {float(ds.window_error_vs_reference.sel(run=mps_)):.3f} "
                    f"and the paper's order-2 FDM by {float(ds.window_error_vs_reference.sel(run=o2)):.3f}.")
    findings.append(f"Von Schmidt (head) waves: MPS shows them on time (curl picks 5 rows below the top within "
                    f"{float(ds.pick_error.sel(at(mps_))):.4f} s of x/cp + d cos(theta_c)/cs; head-wave/P amplitude in windows "
                    f"around each arrival {float(ds.amplitude_ratio.sel(at(mps_))):.2f} against the reference FDM's "
                    f"{float(ds.amplitude_ratio.sel(at(ref))):.2f}), but smeared: the rise from the pick to the first lobe's "
                    f"peak takes {1e3 * float(ds.head_rise_lag.sel(at(mps_))):.0f} ms against the reference's "
                    f"{1e3 * float(ds.head_rise_lag.sel(at(ref))):.0f} ms (the paper's order-2 FDM "
                    f"{1e3 * float(ds.head_rise_lag.sel(at(o2))):.0f} ms). The paper's finding that MPS misses them is not "
                    "reproduced as stated; what MPS loses is their sharpness.")
    verdict = "reproduced" if int(ds.too_little_focusing.sel(run=mps_)) else "not reproduced"
    findings.append(f"Wave focusing at 1.164 s (x >= 0.7 m): the mid-plane/face peak |u| ratio is "
                    f"{float(ds.focus_ratio.sel(run=mps_)):.2f} for MPS, {float(ds.focus_ratio.sel(run=o2)):.2f} for the paper's "
                    f"FDM and {float(ds.focus_ratio.sel(run=ref)):.2f} for the reference "
                    f"(peak |u| {float(ds.focus_peak.sel(run=mps_)):.3g}, "
                    f"{float(ds.focus_peak.sel(run=o2)):.3g}, {float(ds.focus_peak.sel(run=ref)):.3g} m): MPS falls "
                    f"{float(ds.focus_shortfall.sel(run=mps_)):.0%} short, the paper's FDM "
                    f"{float(ds.focus_shortfall.sel(run=o2)):.0%}; the paper's claim of too little focusing in MPS is {verdict}.")
    findings.append(f"Free-surface strain: the MPS displacement gradient on the top row exceeds the FDM's "
                    f"(deficit {float(ds.strain_deficit.sel(face='top', row=0)):+.3f}; interior {float(ds.interior_deficit):+.3f}), "
                    f"while the particle model's own strain measure sees only {float(ds.static_edge_ratio):.2f} of a uniform strain "
                    f"on an edge and {float(ds.static_corner_ratio):.2f} at a corner (static check): the paper's 'underestimated "
                    "strain' is the model's internal measure; the surface it produces is too soft.")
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
                         tables=[_table(["method", "line", "shows head wave", "first pick [s]", "mean |pick - theory| [s]",
                                         "head/P amplitude (windowed)", "rise to first lobe [s]"], rows),
                                 _table(["method", "peak |u| x>=0.7 [m]", "mid-plane peak [m]", "face peak [m]", "mid/face",
                                         "shortfall vs reference", "too little focusing"], focus_rows),
                                 _table(["time [s]", "L2 ux", "L2 uz", "max |u|"],
                                        zip(ds.time.values, ds.l2_ux.values, ds.l2_uz.values, ds.max_magnitude.values)),
                                 _table(["method", "error vs reference", "time loop CPU [s]"],
                                        zip(ds.run.values, ds.window_error_vs_reference.values, ds.cpu_time_s.values))],
                         images=figures_of(studies / "paper")))


def _measured(ds):
    """(scene, scheme, selector) for the combinations a convergence-like result has numbers for."""
    for sc in ds.scene.values:
        for m in ds.scheme.values:
            at = {"scene": sc, "scheme": m}
            if np.isfinite(ds.error.sel(at)).any():
                yield sc, m, at


def convergence_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for sc, m, at in _measured(ds):
        e = ds.error.sel(at).values
        rows.append([sc, m] + list(e) + [float(ds.slope.sel(at))])
        if str(ds.solver.sel(scheme=m).values) == "mps":
            findings.append(f"{m} converges at order {order_text(float(ds.slope.sel(at)))} on {sc} "
                            f"(finest error {e[np.isfinite(e)][-1]:.3g}).")
        if sc == "lamb":
            h = ds.spacing.values[np.isfinite(e)][-1]
            findings.append(f"Lamb's problem ({m}; line load as a surface traction, CPML 0.2 m thick): the worst surface-trace "
                            f"misfit against the exact solution falls at order {order_text(float(ds.slope.sel(at)))}; "
                            f"{e[np.isfinite(e)][-1]:.2%} at h = {h:g} m.")
    scene = "uenishi2009_smooth" if "uenishi2009_smooth" in ds.scene.values else str(ds.scene.values[0])
    caption = (f"Error against spacing with slope-1 and slope-2 guides. Observed orders on {scene}: "
               + orders_text({str(m): float(ds.slope.sel(scene=scene, scheme=m)) for m in ds.scheme.values
                              if np.isfinite(ds.error.sel(scene=scene, scheme=m)).any()}) + ".")
    sections.append(dict(id="convergence", title="Convergence", text=ds.error.attrs.get("method", ""),
                         tables=[_table(["scene", "scheme"] + [f"h={h:g}" for h in ds.spacing.values] + ["slope"], rows)],
                         images=figures_of(studies / "convergence", {"plot": caption})))


def lamb_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    surface = ds.surface.values.astype(bool)
    for m in ds.scheme.values:
        for h, ppw in zip(ds.spacing.values, ds.points_per_wavelength.values):
            at = {"scheme": m, "spacing": h}
            worst = float(ds.worst_surface_misfit.sel(at))
            if not np.isfinite(worst):
                continue
            dt = ds.rayleigh_time_error.sel(at).values[surface]
            amp = ds.rayleigh_amplitude_ratio.sel(at).values[surface]
            l2 = float(np.nanmax(ds.misfit_l2.sel(at).values[surface]))
            buried = float(np.nanmax(ds.misfit_peak.sel(at).values[~surface])) if (~surface).any() else np.nan
            rows.append([m, f"{ppw:.1f}", f"{worst:.2%}", f"{l2:.2%}", f"{buried:.2%}",
                         f"{1e3 * np.nanmin(dt):+.1f} .. {1e3 * np.nanmax(dt):+.1f}",
                         f"{np.nanmin(amp):.3f} .. {np.nanmax(amp):.3f}", _fmt(float(ds.cpu_time_s.sel(at)))])
        order = float(ds.order.sel(scheme=m))
        e = ds.worst_surface_misfit.sel(scheme=m).values
        ok = np.isfinite(e)
        if ok.any():
            findings.append(f"Lamb's problem ({ds.attrs.get('scene', 'lamb')}), {m}: worst surface misfit (peak-normalised) "
                            + ", ".join(f"{100 * x:.3g} %" for x in e[ok]) + " at "
                            + ", ".join(f"{p:.0f}" for p in ds.points_per_wavelength.values[ok])
                            + f" points per wavelength (order {order_text(order)}).")
    if "symmetry_check" in ds:
        checks = {str(m): float(ds.symmetry_check.sel(scheme=m)) for m in ds.scheme.values}
        findings.append(f"Lamb's problem, symmetry check: the half block ({ds.attrs.get('scene')}) and the whole block differ "
                        "in their misfits by at most " + ", ".join(f"{v:.1e} ({m})" for m, v in checks.items()
                                                                   if np.isfinite(v)) + " at the coarsest spacing.")
    text = (ds.attrs.get("method", "") + f" Rayleigh speed {float(ds.attrs.get('rayleigh_speed', np.nan)):.4f} m/s. "
            f"The MPS is run up to h = {float(ds.attrs.get('mps_finest_spacing', np.nan)):g} m.")
    sections.append(dict(id="lamb", title="Lamb's problem: near-surface waves in both solvers", text=text,
                         tables=[_table(["method", "points/wavelength", "worst surface misfit (peak)", "worst surface L2",
                                         "buried misfit (peak)", "Rayleigh peak time error [ms]", "Rayleigh amplitude ratio",
                                         "CPU [s]"], rows)],
                         images=figures_of(studies / "lamb", {"plot": "Lamb's problem: worst surface misfit against the exact "
                                           "solution against points per wavelength. Observed orders: "
                                           + orders_text({str(m): float(ds.order.sel(scheme=m)) for m in ds.scheme.values})
                                           + "."})))


def budget_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    pct = lambda x: "n/a" if not np.isfinite(x) else f"{100 * x:+.3f} %"
    orders = []
    for v in ds.variant.values:
        o_scene = ds.order_vs_scene_thickness.sel(variant=v).values
        o_filled = ds.order_vs_filled_thickness.sel(variant=v).values
        orders.append([v] + [f"{x:.2f}" for x in o_scene] + [f"{x:.2f}" for x in o_filled])
    fine = ds.spacing.values <= ds.attrs["paper_spacing"] * (1 + 1e-9)
    worst_filled = lambda v: float(np.nanmax(np.abs(ds.error_vs_filled_thickness.sel(variant=v).values[fine])))
    tiny = [str(v) for v in ds.variant.values if worst_filled(v) < 2e-4]
    second = [str(v) for v in ds.variant.values
              if str(v) not in tiny and np.nanmin(ds.order_vs_filled_thickness.sel(variant=v).values) >= 1.8]
    first = [str(v) for v in ds.variant.values
             if str(v) not in tiny and 0.8 <= np.nanmin(ds.order_vs_filled_thickness.sel(variant=v).values) < 1.3]
    second_scene = [str(v) for v in ds.variant.values if np.nanmin(ds.order_vs_scene_thickness.sel(variant=v).values) >= 1.8]
    caption = ("S0 speed error of the particle strip against Rayleigh-Lamb for the scene's and the filled thickness. "
               + (f"Second order against the filled thickness: {', '.join(second)}; " if second else "")
               + (f"within 2e-4 at every spacing: {', '.join(tiny)}; " if tiny else "")
               + f"first order: {', '.join(first) or 'none'}.")
    if second or tiny:
        findings.insert(0, "Once the geometry matches (against the thickness each scheme's body spans), "
                           + (f"{', '.join(second)} converge(s) at second order in the S0 speed (strip eigenproblem); " if second else "")
                           + (f"{', '.join(tiny)} stay(s) within {max(worst_filled(v) for v in tiny):.1e} of it at every "
                              f"l0 <= {ds.attrs['paper_spacing']:g} m; " if tiny else "")
                           + f"{', '.join(first) or 'none of the others'} stay first order: their first-order term is the "
                           "surface operator. Against the scene's 0.19 m "
                           + (f"{', '.join(second_scene)} converge(s) at second order; every other variant is first order "
                              "(the geometry)." if second_scene else "every variant is first order (the geometry)."))
    else:
        findings.insert(0, "No MPS variant converges at second order in the S0 speed even against the thickness its "
                           "particles fill; the first-order term lives in the surface operator.")
    rows = []
    for v in ds.variant.values:
        for f in ds.frequency.values:
            b = ds.budget.sel(variant=v, frequency=f).values
            total = float(ds.error_vs_scene_thickness.sel(variant=v, frequency=f, spacing=ds.attrs["paper_spacing"]))
            rows.append([v, f"{f:g}", pct(total)] + [pct(x) for x in b] + [pct(float(ds.line_error.sel(variant=v, frequency=f)))])
    paper = ds.budget.sel(variant=ds.variant.values[0])
    findings.append(f"S0 error budget of the paper's scheme at l0 = {ds.attrs['paper_spacing']:g} m (1.6/1.8/2.0 Hz): geometry "
                    + "/".join(pct(x) for x in paper.sel(part="geometry").values) + ", bulk operator "
                    + "/".join(pct(x) for x in paper.sel(part="bulk_operator").values) + ", surface operator "
                    + "/".join(pct(x) for x in paper.sel(part="surface_operator").values) + "; drive and estimator "
                    + "/".join(pct(x) for x in paper.sel(part="drive_and_estimator").values) + ".")
    f_hdr = [f"{f:g} Hz" for f in ds.frequency.values]
    sections.append(dict(id="budget", title="Why MPS converges at first order: the S0 error budget", text=ds.attrs.get("method", ""),
                         tables=[_table(["variant"] + [f"order vs 0.19 m, {h}" for h in f_hdr]
                                        + [f"order vs 0.19 m + l0, {h}" for h in f_hdr], orders),
                                 _table(["variant", "f [Hz]", "eigen error vs 0.19 m", "geometry", "bulk operator",
                                         "surface operator", "drive and estimator", "line-measured error"], rows)],
                         text_after=ds.budget.attrs.get("method", ""),
                         images=figures_of(studies / "error_budget", {"plot": caption})))


def stability_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    for sv in ds.solver.values:
        lim = ds.measured_limit.sel(solver=sv).values
        findings.append(f"Stability ({sv}): measured limit / documented limit "
                        + ", ".join(f"{x:.3f} at nu = {nu:g}" for x, nu in zip(lim, ds.nu.values))
                        + f" ({ds.measured_limit.attrs.get('method', '')}); runs unstable below the documented limit: "
                        + (", ".join(f"nu = {nu:g}" for nu in ds.nu.values[ds.unstable_below_limit.sel(solver=sv).values == 1])
                           or "none")
                        + ".")
    completed = {1: "yes", 0: "NO", -1: "not modelled by this scheme"}
    rows = [[sv, c, completed[int(ds.case_completed.sel(solver=sv, case=c))], float(ds.case_metric.sel(solver=sv, case=c))]
            for sv in ds.solver.values for c in ds.case.values]
    limits = [[sv, nu, float(ds.measured_limit.sel(solver=sv, nu=nu))] for sv in ds.solver.values for nu in ds.nu.values]
    lims = ds.measured_limit.values
    caption = (f"Growth of seeded noise against the time step over the documented limit: the measured limits are "
               f"{np.nanmin(lims):.3f}-{np.nanmax(lims):.3f} of the documented ones (bisection resolution in the table's method).")
    sections.append(dict(id="stability", title="Stability map, measured limits and hard cases",
                         text=ds.stable.attrs.get("method", "") + ". " + ds.case_metric.attrs.get("method", "")
                         + ("" if ds.attrs.get("not_run", "none") == "none" else ". Not run: " + ds.attrs["not_run"]),
                         tables=[_table(["solver", "nu", "measured limit / documented"], limits),
                                 _table(["solver", "case", "completed", "metric"], rows)],
                         images=figures_of(studies / "stability", {"plot": caption})))


def variants_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    cols = [c for c in ds.data_vars if ds[c].dims == ("variant",)]
    rows = [[v] + [float(ds[c].sel(variant=v)) for c in cols] for v in ds.variant.values]
    best = str(ds.variant.values[int(np.nanargmin(ds.error.values))])
    paper, printed = ds.attrs["paper_variant"], ds.attrs["printed_variant"]
    s0 = lambda v: ", ".join(f"{x:+.4f}" for x in ds.s0_error.sel(variant=v).values)
    freqs = "/".join(f"{f:g}" for f in ds.frequency.values)
    findings.append(f"MPS schemes: lowest error against the FDM reference with '{best}' ({float(ds.error.min()):.3f}; the paper's "
                    f"scheme {float(ds.error.sel(variant=paper)):.3f}); S0 speed error at {freqs} Hz {s0(best)} (worst "
                    f"{float(ds.s0_worst_error.sel(variant=best)):.4f}) against the paper scheme's {s0(paper)} (worst "
                    f"{float(ds.s0_worst_error.sel(variant=paper)):.4f}); the printed p_j is "
                    f"{float(ds.error.sel(variant=printed)):.3f} off.")
    for v in ds.variant.values:
        if v == paper:
            continue
        better = [c for c in ("error", "top_deficit", "s0_worst_error", "pick_error_top_5", "focus_shortfall")
                  if abs(float(ds[c].sel(variant=v))) < abs(float(ds[c].sel(variant=paper)))]
        findings.append(f"'{v}' against the paper scheme: improves {', '.join(better) if better else 'nothing'} "
                        f"(error {float(ds.error.sel(variant=v)):.3f}, top deficit {float(ds.top_deficit.sel(variant=v)):+.3f}, "
                        f"worst |S0| {float(ds.s0_worst_error.sel(variant=v)):.4f}, "
                        f"pick {float(ds.pick_error_top_5.sel(variant=v)):.4f} s, "
                        f"focusing shortfall {float(ds.focus_shortfall.sel(variant=v)):+.2f}, "
                        f"stable Courant {float(ds.stable_courant.sel(variant=v)):.3f}).")
    s0_rows = [[v] + list(ds.s0_error.sel(variant=v).values) + [float(ds.s0_worst_error.sel(variant=v))] for v in ds.variant.values]
    tables = [_table(["variant"] + cols, rows),
              _table(["variant"] + [f"S0 c/c-1 at {f:g} Hz" for f in ds.frequency.values] + ["worst |error|"], s0_rows)]
    if "zeta_error" in ds:
        tables.append(_zeta_table(ds, findings))
    sections.append(dict(id="variants", title="MPS schemes and remedies",
                         text="; ".join(f"{c}: {ds[c].attrs['method']}" for c in ds.data_vars if "method" in ds[c].attrs),
                         tables=tables, images=figures_of(studies / "mps_variants")))


def _drift_text(drift: float) -> str:
    """An energy drift as a signed percentage, a growth beyond 10x as a factor, or 'blew up'."""
    if not np.isfinite(drift):
        return "blew up"
    return f"grew {1 + drift:.3g}x" if drift > 9 else f"{drift:+.1%}"


def _zeta_table(ds: xr.Dataset, findings: list[str]) -> list[list[str]]:
    """The lsmps hyperviscosity sweep: its table, and a finding on how far the error and the order move."""
    err, order = ds.zeta_error.values, ds.zeta_order.values
    hs = ds.zeta_spacing.values
    spread = lambda a: f"{np.nanmin(a):.3g}-{np.nanmax(a):.3g}"
    findings.append(f"lsmps hyperviscosity zeta = {', '.join(f'{z:g}' for z in ds.zeta.values)}: smooth-plate error "
                    + "; ".join(f"{spread(err[:, k])} at h = {h:g} m" for k, h in enumerate(hs))
                    + f"; order {order_text(np.nanmin(order))}-{order_text(np.nanmax(order))}; stable Courant number "
                    f"{np.nanmax(ds.zeta_stable_courant.values):.3f} down to {np.nanmin(ds.zeta_stable_courant.values):.3f}"
                    + ("; long-run energy drift of the closed plate " + ", ".join(
                        _drift_text(d) for d in ds.zeta_energy_drift.values)
                       if "zeta_energy_drift" in ds else "") + ".")
    drift = ds.zeta_energy_drift.values if "zeta_energy_drift" in ds else np.full(len(ds.zeta), np.nan)
    return _table(["zeta"] + [f"error at h={h:g}" for h in hs] + ["order", "stable cp dt / l0", "long-run energy drift"],
                  [[f"{z:g}"] + list(err[i]) + [order_text(order[i]), float(ds.zeta_stable_courant.values[i]),
                                                _drift_text(drift[i])]
                   for i, z in enumerate(ds.zeta.values)])
