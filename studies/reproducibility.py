"""python -m studies.reproducibility DIR_A DIR_B: do two full study runs agree?

Compares the results of two `python -m studies ... --out DIR` runs (for example build/studies/full
and a second sweep made into another folder): the cost of every convergence run and every time to
a target error (ratios B/A), and every verdict the report states (head waves, focusing,
stability marks and measured limits), which must be equal."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr

VERDICTS = {"paper": ("shows_head_wave", "too_little_focusing"), "stability": ("stable", "measured_limit"),
            "mps_variants": ("focus_shortfall", "s0_worst_error")}


def compare_results(a: Path, b: Path) -> dict:
    """{'cost_ratio': (min, median, max) over runs > 0.3 s, 'target_ratio': (min, max),
    'verdicts_equal': {study.variable: bool}} for two result folders."""
    out = {}
    sa, sb = (xr.load_dataset(Path(d) / "speed_error" / "result.nc") for d in (a, b))
    cost = (sb.cpu_time_s / sa.cpu_time_s).values
    long = np.isfinite(cost) & (sa.cpu_time_s.values > 0.3)
    out["cost_ratio"] = tuple(float(f(cost[long])) for f in (np.min, np.median, np.max))
    target = (sb.time_to_target_s / sa.time_to_target_s).values
    out["target_ratio"] = (float(np.nanmin(target)), float(np.nanmax(target)))
    if "paired_ratio" in sa and "paired_ratio" in sb:  # the side-by-side re-timed ratios (studies.paired), median B/A
        both = [s for s in sa.paired_scene.values if s in sb.paired_scene.values]
        out["paired_ratio"] = {str(s): float(sb.paired_ratio.sel(paired_scene=s).median() / sa.paired_ratio.sel(paired_scene=s).median())
                               for s in both}
    out["verdicts_equal"] = {}
    for study, names in VERDICTS.items():
        ra, rb = (xr.load_dataset(Path(d) / study / "result.nc") for d in (a, b))
        for name in names:
            out["verdicts_equal"][f"{study}.{name}"] = bool(np.array_equal(ra[name].values, rb[name].values,
                                                                            equal_nan=True))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies.reproducibility", description=__doc__.split("\n\n")[0])
    p.add_argument("a")
    p.add_argument("b")
    args = p.parse_args(argv)
    r = compare_results(Path(args.a), Path(args.b))
    lo, med, hi = r["cost_ratio"]
    print(f"cost B/A of the convergence runs over 0.3 s: {lo:.3f} - {hi:.3f} (median {med:.3f})")
    print(f"time to target B/A: {r['target_ratio'][0]:.3f} - {r['target_ratio'][1]:.3f}")
    for sc, ratio in r.get("paired_ratio", {}).items():
        print(f"re-timed cost ratio B/A, {sc}: {ratio:.3f}")
    for name, same in r["verdicts_equal"].items():
        print(f"{name}: {'equal' if same else 'DIFFERENT'}")
    return 0 if all(r["verdicts_equal"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
