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


def build(studies: Path):
    findings, sections = [], []
    mode = "?"
    p = studies / "paper" / "result.nc"
    if p.exists():
        ds = xr.load_dataset(p)
        mode = ds.attrs["mode"]
        hw = json.loads(ds.attrs["head_wave"])
        findings.append(f"Paper plate, MPS vs FDM (same 20 x 101 points): relative L2 error of ux {float(ds.l2_ux.min()):.3f}-{float(ds.l2_ux.max()):.3f}, "
                        f"of uz {float(ds.l2_uz.min()):.3f}-{float(ds.l2_uz.max()):.3f} over the snapshots.")
        findings.append(f"Top-surface strain deficit of MPS against FDM: {float(ds.strain_deficit.sel(face='top', row=0)):+.3f} "
                        f"(interior {float(ds.interior_deficit):+.3f}); negative means MPS strains exceed the FDM's.")
        findings.append(f"Head-wave (rotation) picks one row below the top: mean |pick - theory| MPS {hw['mps']['mean_abs_error_s']:.4f} s, "
                        f"FDM {hw['fdm']['mean_abs_error_s']:.4f} s; max|rotation|/max|du_x/dx| MPS {hw['mps']['amplitude_ratio']:.3f}, FDM {hw['fdm']['amplitude_ratio']:.3f}.")
        table = [["time [s]", "L2 ux", "L2 uz", "max |u|"]] + [[_fmt(float(t)), _fmt(float(a)), _fmt(float(b)), _fmt(float(c))]
                                                             for t, a, b, c in zip(ds.time.values, ds.l2_ux.values, ds.l2_uz.values, ds.max_magnitude.values)]
        sections.append(dict(id="paper", title="Paper figures 4 and 5, difference maps and picks", table=table, images=_images(studies / "paper")))
    p = studies / "convergence" / "result.nc"
    if p.exists():
        ds = xr.load_dataset(p)
        table = [["scene", "scheme"] + [f"h={h:g}" for h in ds.spacing.values] + ["slope"]]
        for sc in ds.scene.values:
            for m in ds.scheme.values:
                e = ds.error.sel({"scene": sc, "scheme": m}).values
                table.append([sc, m] + [_fmt(x) for x in e] + [_fmt(float(ds.slope.sel({"scene": sc, "scheme": m})))])
                if m == "MPS":
                    findings.append(f"MPS converges at order {float(ds.slope.sel({'scene': sc, 'scheme': m})):.2f} on {sc} "
                                    f"(finest error {e[-1]:.3f}); the reference's own error is {float(ds.reference_self_error.sel(scene=sc)):.4f}.")
        sections.append(dict(id="convergence", title="Convergence", table=table, images=_images(studies / "convergence")))
    p = studies / "speed_error" / "result.nc"
    if p.exists():
        ds = xr.load_dataset(p)
        table = [["scene", "scheme"] + [f"time to {t:.0%} [s]" for t in ds.target.values]]
        for sc in ds.scene.values:
            for m in ds.scheme.values:
                v = ds.time_to_target_s.sel({"scene": sc, "scheme": m}).values
                table.append([sc, m] + [("~" + _fmt(-x) + " (extrapolated)") if x < 0 else _fmt(x) for x in v])
        sections.append(dict(id="speed", title="Speed against error (Pareto)", table=table, images=_images(studies / "speed_error")))
    p = studies / "stability" / "result.nc"
    if p.exists():
        ds = xr.load_dataset(p)
        fails = []
        for s in ds.solver.values:
            for nu in ds.nu.values:
                for f in ds.dt_factor.values:
                    r = float(ds.growth_rate.sel(solver=s, nu=nu, dt_factor=f))
                    if not r < 1.0 and f < 1.0:
                        fails.append(f"{s}: nu={nu:g}, dt={f:g} x limit grows (rate {r:.3g}/s)")
        findings.append("Stability failures below the documented limit: " + ("; ".join(fails) if fails else "none"))
        sections.append(dict(id="stability", title="Stability map", table=None, images=_images(studies / "stability")))
    p = studies / "mps_variants" / "result.nc"
    if p.exists():
        ds = xr.load_dataset(p)
        cols = ["error", "pick_error", "top_deficit", "interior_deficit", "cp_ratio", "cs_ratio", "wall"]
        table = [["variant"] + cols] + [[v] + [_fmt(float(ds[c].sel(variant=v))) for c in cols] for v in ds.variant.values]
        best = str(ds.variant.values[int(np.argmin(ds.error.values))])
        findings.append(f"MPS variants: lowest error against FDM with {best} ({float(ds.error.min()):.3f}); the printed p_j gives cp x {float(ds.cp_ratio.max()):.3f}.")
        sections.append(dict(id="variants", title="MPS variants", table=table, images=_images(studies / "mps_variants")))
    return mode, findings, sections


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m report")
    ap.add_argument("--studies", default="build/studies")
    ap.add_argument("--out", default="build/report/index.html")
    args = ap.parse_args(argv)
    mode, findings, sections = build(Path(args.studies))
    env = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True)
    prov = {"python": platform.python_version(), "machine": platform.platform(), "processor": platform.machine()}
    for pkg in ("numpy", "numba", "scipy", "xarray", "netCDF4", "matplotlib"):
        prov[pkg] = version(pkg)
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
