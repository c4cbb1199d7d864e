"""python -m report --studies build/studies --out build/report/index.html: one self-contained page
built only from study outputs (result.nc and the PNG figures beside them)."""
import argparse
import datetime
import platform
import sys
from importlib.metadata import version
from pathlib import Path

import xarray as xr
from jinja2 import Environment, FileSystemLoader

from mpsfdm.shared.schema import git_revision, write_atomic  # noqa: F401  (provenance helper)

from .edges import absorbing_section
from .mps_sections import crack_section, layouts_section
from .performance import bench_section
from .pickers import pickers_section
from .sections import (
    budget_section,
    convergence_section,
    lamb_section,
    paper_section,
    stability_section,
    variants_section,
)
from .speed import speed_section


def build(studies: Path, bench_file: Path | None = None) -> tuple[str, list, list]:
    findings, sections = [], []
    steps = (("paper", paper_section), ("pickers", pickers_section), ("convergence", convergence_section), ("lamb", lamb_section),
             ("crack", crack_section), ("layouts", layouts_section),
             ("speed_error", speed_section),
             ("stability", stability_section), ("mps_variants", variants_section), ("error_budget", budget_section),
             ("absorbing", absorbing_section))
    results = {name: xr.load_dataset(studies / name / "result.nc") for name, _ in steps
               if (studies / name / "result.nc").exists()}
    modes = {name: ds.attrs.get("mode", "?") for name, ds in results.items()}
    if len(set(modes.values())) > 1:
        raise SystemExit(f"error: {studies}: the study results mix modes ({modes}); rerun them in one mode "
                         "(make report REPORT=quick|full keeps each mode under build/studies/<mode>/)")
    for name, fn in steps:
        if name in results:
            fn(results[name], findings, sections, studies)
    findings.sort(key=lambda f: not f.startswith("Headline:"))  # the headline first, the rest in section order
    mode = next(iter(modes.values()), "?")
    if bench_file is not None and bench_file.exists():
        bench_section(bench_file, findings, sections)
    return mode, findings, sections


def render(mode: str, findings: list[str], sections: list[dict]) -> str:
    """The page: findings, sections (title, text, tables, captioned figures) and provenance."""
    env = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True)
    prov = {"python": platform.python_version(), "machine": platform.platform(), "processor": platform.machine()}
    for pkg in ("numpy", "numba", "scipy", "xarray", "netCDF4", "matplotlib", "dask", "distributed", "obspy", "meshio"):
        try:
            prov[pkg] = version(pkg)
        except Exception:  # an optional peer that is not installed
            prov[pkg] = "not installed"
    return env.get_template("index.html").render(
        mode=mode, created=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        git=git_revision(), findings=findings, sections=sections, provenance=prov)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m report")
    ap.add_argument("--studies", default="build/studies")
    ap.add_argument("--out", default="build/report/index.html")
    ap.add_argument("--bench", default="build/bench/bench.json", help="make bench's output, shown when present")
    args = ap.parse_args(argv)
    html = render(*build(Path(args.studies), Path(args.bench)))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html)
    print(f"report -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
