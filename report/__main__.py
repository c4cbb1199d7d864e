"""python -m report --studies build/studies --out build/report/index.html: one self-contained page
built only from study outputs (result.nc and the PNG figures beside them), opening with the
verdict matrix; `--readme README.md` rewrites the README's block of generated numbers."""
import argparse
import importlib
import json
import sys
from pathlib import Path

import xarray as xr

from studies import costs
from studies.registry import NAMES

from .matrix import matrix_section
from .page import render
from .performance import bench_section
from .readme import write_readme_block

HEADING = "mpsfdm: MPS against a staggered-grid FDM on the Uenishi (2009) plate"


def load_results(studies: Path) -> dict[str, xr.Dataset]:
    results = {name: xr.load_dataset(studies / name / "result.nc") for name in NAMES
               if (studies / name / "result.nc").exists()}
    modes = {name: ds.attrs.get("mode", "?") for name, ds in results.items()}
    if len(set(modes.values())) > 1:
        raise SystemExit(f"error: {studies}: the study results mix modes ({modes}); rerun them in one mode "
                         "(make report REPORT=quick|full keeps each mode under build/studies/<mode>/)")
    return results


def build(results: dict[str, xr.Dataset], studies: Path, bench_file: Path | None = None) -> tuple[str, list, list, list]:
    """(mode, findings, sections, cells): each study's own section and findings (its `section`, in
    the registry's order), every study's verdict-matrix cells (its `matrix`), the bench."""
    findings, sections, cells = [], [], []
    for name, ds in results.items():
        study = importlib.import_module(f"studies.{name}")
        study.section(ds, findings, sections, studies)
        if hasattr(study, "matrix"):
            cells += study.matrix(ds)
    findings.sort(key=lambda f: not f.startswith("Headline:"))  # the headline first, the rest in section order
    mode = next((ds.attrs.get("mode", "?") for ds in results.values()), "?")
    costs.section(studies, sections)
    if bench_file is not None and bench_file.exists():
        bench_section(bench_file, findings, sections)
    return mode, findings, sections, cells


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m report")
    ap.add_argument("--studies", default="build/studies")
    ap.add_argument("--out", default="build/report/index.html")
    ap.add_argument("--bench", default="build/bench/bench.json", help="make bench's output, shown when present")
    ap.add_argument("--readme", default=None, help="also rewrite the generated block of this README from the results")
    args = ap.parse_args(argv)
    results = load_results(Path(args.studies))
    mode, findings, sections, cells = build(results, Path(args.studies), Path(args.bench))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render(HEADING, mode, findings, sections, [matrix_section(cells, mode)] if cells else []))
    print(f"report -> {out}")
    if args.readme:
        bench = json.loads(Path(args.bench).read_text()) if Path(args.bench).exists() else None
        write_readme_block(Path(args.readme), results, cells, findings, bench)
        print(f"readme numbers -> {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
