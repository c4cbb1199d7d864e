"""python -m studies STUDY --mode quick|full --out build/studies: compute, save, and plot one study."""
import argparse
import importlib
import os
import sys
import time
from pathlib import Path

from .common import MODES, STUDY_VARIABLE, plot_functions, save_result
from .registry import NAMES
from .sweep import requests_path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies")
    p.add_argument("study", choices=NAMES)
    p.add_argument("--mode", choices=MODES, default="full")
    p.add_argument("--out", default="build/studies")
    p.add_argument("--scheduler", default=None,
                   help="dask scheduler address, or 'serial' (default: MPSFDM_SCHEDULER, else a LocalCluster)")
    args = p.parse_args(argv)
    out = Path(args.out)
    mod = importlib.import_module(f"studies.{args.study}")
    start, cpu = time.monotonic(), time.process_time()
    print(f"study {args.study} ({args.mode}) ...", flush=True)
    os.environ[STUDY_VARIABLE] = args.study
    requests_path(out, args.study).unlink(missing_ok=True)  # this run's list, not a stale one
    ds = mod.compute(out, args.mode, args.scheduler)
    ds.attrs.update(study_wall_s=time.monotonic() - start, study_process_cpu_s=time.process_time() - cpu)
    save_result(ds, out, args.study)
    import matplotlib
    matplotlib.use("Agg")
    for name in plot_functions(mod):
        fig = getattr(mod, name)(ds)
        fig.savefig(out / args.study / f"{name}.png", dpi=90, bbox_inches="tight")  # no title cut at an edge
    print(f"study {args.study}: done in {time.monotonic() - start:.0f} s -> {out / args.study}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
