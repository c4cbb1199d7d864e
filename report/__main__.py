"""python -m report --studies build/studies --out build/report/index.html: one self-contained page
built only from study outputs (result.nc and the PNG figures beside them)."""
import argparse
import base64
import datetime
import json
import platform
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import xarray as xr
from jinja2 import Environment, FileSystemLoader

from mpsfdm.schema import git_revision, write_atomic  # noqa: F401  (provenance helper)


def _images(folder: Path):
    return [base64.b64encode(p.read_bytes()).decode() for p in sorted(folder.glob("*.png"))]


def _fmt(x):
    return f"{x:.4g}" if isinstance(x, (float, np.floating)) else str(x)


def _table(header, rows):
    return [list(header)] + [[_fmt(c) for c in r] for r in rows]


def _paper(ds, findings, sections, studies):
    findings.append(f"Paper plate, MPS vs FDM (same 20 x 101 points): relative L2 error of ux {float(ds.l2_ux.min()):.3f}-"
                    f"{float(ds.l2_ux.max()):.3f}, of uz {float(ds.l2_uz.min()):.3f}-{float(ds.l2_uz.max()):.3f} over the snapshots; "
                    f"against the order-4 FDM at h/2 the MPS run is off by {float(ds.window_error_vs_reference.sel(run='MPS')):.3f} "
                    f"and the paper's order-2 FDM by {float(ds.window_error_vs_reference.sel(run='FDM o2')):.3f}.")
    findings.append(f"Von Schmidt (head) waves: MPS shows them (curl picks 5 rows below the top within "
                    f"{float(ds.pick_error.sel(run='MPS', line='top_5')):.4f} s of x/cp + d cos(theta_c)/cs, head-wave/P amplitude "
                    f"{float(ds.amplitude_ratio.sel(run='MPS', line='top_5')):.2f} against the reference FDM's "
                    f"{float(ds.amplitude_ratio.sel(run='FDM o4 h/2 (reference)', line='top_5')):.2f}). This does not reproduce "
                    "the paper's finding that MPS misses them.")
    findings.append(f"Free-surface strain: the MPS displacement gradient on the top row exceeds the FDM's "
                    f"(deficit {float(ds.strain_deficit.sel(face='top', row=0)):+.3f}; interior {float(ds.interior_deficit):+.3f}), "
                    f"while the particle model's own strain measure sees only {float(ds.static_edge_ratio):.2f} of a uniform strain "
                    f"on an edge and {float(ds.static_corner_ratio):.2f} at a corner (static check): the paper's 'underestimated "
                    "strain' is the model's internal measure; the surface it produces is too soft.")
    rows = []
    for m in ds.run.values:
        for ln in ds.line.values:
            at = {"run": m, "line": ln}
            rows.append([m, ln, "yes" if int(ds.shows_head_wave.sel(at)) else "no",
                         float(ds.first_pick.sel(at)), float(ds.pick_error.sel(at)), float(ds.amplitude_ratio.sel(at))])
    sections.append(dict(id="paper", title="Paper figures 4 and 5, difference maps, head-wave verdict",
                         text=ds.shows_head_wave.attrs.get("method", ""),
                         tables=[_table(["method", "line", "shows head wave", "first pick [s]", "mean |pick - theory| [s]",
                                         "head/P amplitude"], rows),
                                 _table(["time [s]", "L2 ux", "L2 uz", "max |u|"],
                                        zip(ds.time.values, ds.l2_ux.values, ds.l2_uz.values, ds.max_magnitude.values)),
                                 _table(["method", "error vs reference", "time loop CPU [s]"],
                                        zip(ds.run.values, ds.window_error_vs_reference.values, ds.cpu_time_s.values))],
                         images=_images(studies / "paper")))


def _measured(ds):
    """(scene, scheme, selector) for the combinations a convergence-like result has numbers for."""
    for sc in ds.scene.values:
        for m in ds.scheme.values:
            at = {"scene": sc, "scheme": m}
            if np.isfinite(ds.error.sel(at)).any():
                yield sc, m, at


def _convergence(ds, findings, sections, studies):
    rows = []
    for sc, m, at in _measured(ds):
        e = ds.error.sel(at).values
        rows.append([sc, m] + list(e) + [float(ds.slope.sel(at))])
        if m == "MPS":
            findings.append(f"MPS converges at order {float(ds.slope.sel(at)):.2f} on {sc} "
                            f"(finest error {e[np.isfinite(e)][-1]:.3g}).")
    sections.append(dict(id="convergence", title="Convergence", text=ds.error.attrs.get("method", ""),
                         tables=[_table(["scene", "scheme"] + [f"h={h:g}" for h in ds.spacing.values] + ["slope"], rows)],
                         images=_images(studies / "convergence")))


def _speed(ds, findings, sections, studies):
    rows = [[sc, m] + [("~" + _fmt(x) + " (extrapolated)") if flag else _fmt(x)
                       for x, flag in zip(ds.time_to_target_s.sel(at).values, ds.time_to_target_extrapolated.sel(at).values)]
            for sc, m, at in _measured(ds)]
    text = (f"Cost: {ds.attrs.get('cost_measure', '?')}; machine: {ds.attrs.get('machine', '?')}, "
            f"{ds.attrs.get('threads', '?')} thread. " + ds.time_to_target_s.attrs.get("method", ""))
    sections.append(dict(id="speed", title="Speed against error (Pareto)", text=text,
                         tables=[[["scene", "scheme"] + [f"CPU time to {t:.0%} [s]" for t in ds.target.values]] + rows],
                         images=_images(studies / "speed_error")))


def _stability(ds, findings, sections, studies):
    fails = []
    for sv in ds.solver.values:
        for nu in ds.nu.values:
            for f in ds.dt_factor.values:
                r = float(ds.growth_rate.sel(solver=sv, nu=nu, dt_factor=f))
                if not r < 1.0 and f < 1.0:
                    fails.append(f"{sv}: nu={nu:g}, dt={f:g} x limit grows (rate {r:.3g}/s)")
    findings.append("Stability failures below the documented limit: " + ("; ".join(fails) if fails else "none") + ".")
    rows = [[sv, c, "yes" if int(ds.case_completed.sel(solver=sv, case=c)) else "NO", float(ds.case_metric.sel(solver=sv, case=c))]
            for sv in ds.solver.values for c in ds.case.values]
    sections.append(dict(id="stability", title="Stability map and hard cases",
                         text=ds.case_metric.attrs.get("method", "")
                         + ("" if ds.attrs.get("not_run", "none") == "none" else ". Not run: " + ds.attrs["not_run"]),
                         tables=[_table(["solver", "case", "completed", "metric"], rows)], images=_images(studies / "stability")))


def _variants(ds, findings, sections, studies):
    cols = [c for c in ds.data_vars]
    rows = [[v] + [float(ds[c].sel(variant=v)) for c in cols] for v in ds.variant.values]
    best = str(ds.variant.values[int(np.nanargmin(ds.error.values))])
    paper = "paper p_ij, n0"
    findings.append(f"MPS schemes: lowest error against the FDM reference with '{best}' ({float(ds.error.min()):.3f}; the paper's "
                    f"scheme {float(ds.error.sel(variant=paper)):.3f}); S0 speed error {float(ds.s0_error.sel(variant=best)):+.4f} "
                    f"against the paper scheme's {float(ds.s0_error.sel(variant=paper)):+.4f}; the printed p_j is "
                    f"{float(ds.error.sel(variant='printed p_j, n0')):.3f} off.")
    for v in ds.variant.values:
        if v == paper:
            continue
        better = [c for c in ("error", "top_deficit", "s0_error", "pick_error_top_5")
                  if abs(float(ds[c].sel(variant=v))) < abs(float(ds[c].sel(variant=paper)))]
        findings.append(f"'{v}' against the paper scheme: improves {', '.join(better) if better else 'nothing'} "
                        f"(error {float(ds.error.sel(variant=v)):.3f}, top deficit {float(ds.top_deficit.sel(variant=v)):+.3f}, "
                        f"S0 {float(ds.s0_error.sel(variant=v)):+.4f}, pick {float(ds.pick_error_top_5.sel(variant=v)):.4f} s, "
                        f"stable Courant {float(ds.stable_courant.sel(variant=v)):.3f}).")
    sections.append(dict(id="variants", title="MPS schemes and remedies",
                         text="; ".join(f"{c}: {ds[c].attrs['method']}" for c in cols if "method" in ds[c].attrs),
                         tables=[_table(["variant"] + cols, rows)], images=_images(studies / "mps_variants")))


def _bench(bench_file: Path, findings, sections):
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    res = json.loads(bench_file.read_text())
    runs = [r for r in res["runs"] if not r.get("scaling")]
    rows = []
    for r in runs:
        size = r.get("points", r.get("particles"))
        rate = r.get("mpts_per_s", r.get("mparticle_steps_per_s"))
        label = f'{r.get("order", r.get("scheme", ""))} {r.get("stepper", "")}'.strip()
        rows.append([r["solver"], r.get("dim", 2), label, r["dtype"], size, rate,
                     r.get("bandwidth_fraction", float("nan")), r.get("jit_s"), r.get("peak_rss_mb", float("nan"))])
    fig, ax = plt.subplots(figsize=(6, 4))
    for solver, key, n_key in (("fdm", "mpts_per_s", "points"), ("mps", "mparticle_steps_per_s", "particles")):
        sc = [r for r in res["runs"] if r.get("scaling") and r["solver"] == solver]
        if sc:
            n = np.array([r[n_key] for r in sc])
            ax.loglog(n, [r["wall_s"] / r["steps"] for r in sc], "o-", label=f"{solver} (2 threads)")
    ax.loglog([1e3, 1e7], [1e-5, 1e-1], "k:", label="linear")
    ax.set_xlabel("grid points / particles")
    ax.set_ylabel("wall time per step [s]")
    ax.legend()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    findings.append(f"Throughput (2 threads, STREAM triad {res['machine']['stream_triad_gb_s']:.1f} GB/s): "
                    + "; ".join(f"{r[0]} {r[1]}D {r[2]} {r[3]}: {r[5]:.1f} M/s" for r in rows) + "."
                    + "".join(f" FDM 2D order 2 {d} against Devito's faster setting: {x:.2f}x." for d, x in
                              res.get("devito_ratio", {}).items()))
    sections.append(dict(id="performance", title="Performance (make bench)",
                         text="M/s: million grid-point updates (FDM, Devito) or particle-steps (MPS) per second; bandwidth "
                              "fraction: achieved traffic (bytes per point and step stated in bench.json) over the triad bandwidth.",
                         tables=[_table(["solver", "dim", "order/scheme", "dtype", "size", "M/s", "bandwidth fraction",
                                         "JIT [s]", "peak RSS [MB]"], rows)],
                         images=[base64.b64encode(buf.getvalue()).decode()]))


def build(studies: Path, bench_file: Path | None = None):
    findings, sections = [], []
    modes = {}
    for name, fn in (("paper", _paper), ("convergence", _convergence), ("speed_error", _speed),
                     ("stability", _stability), ("mps_variants", _variants)):
        p = studies / name / "result.nc"
        if p.exists():
            ds = xr.load_dataset(p)
            modes[name] = ds.attrs.get("mode", "?")
            fn(ds, findings, sections, studies)
    if len(set(modes.values())) > 1:
        raise SystemExit(f"error: {studies}: the study results mix modes ({modes}); rerun them in one mode "
                         "(make report REPORT=quick|full keeps each mode under build/studies/<mode>/)")
    mode = next(iter(modes.values()), "?")
    if bench_file is not None and bench_file.exists():
        _bench(bench_file, findings, sections)
    return mode, findings, sections


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m report")
    ap.add_argument("--studies", default="build/studies")
    ap.add_argument("--out", default="build/report/index.html")
    ap.add_argument("--bench", default="build/bench/bench.json", help="make bench's output, shown when present")
    args = ap.parse_args(argv)
    mode, findings, sections = build(Path(args.studies), Path(args.bench))
    env = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True)
    prov = {"python": platform.python_version(), "machine": platform.platform(), "processor": platform.machine()}
    for pkg in ("numpy", "numba", "scipy", "xarray", "netCDF4", "matplotlib", "dask", "distributed"):
        try:
            prov[pkg] = version(pkg)
        except Exception:  # an optional peer that is not installed
            prov[pkg] = "not installed"
    html = env.get_template("index.html").render(
        mode=mode, created=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        git=git_revision(), findings=findings, sections=sections, provenance=prov)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html)
    print(f"report -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
