"""The cost ratios to the finest target re-timed side by side. A sweep prices each run once, at
whatever moment its worker reached it, and a shared machine's speed drifts over minutes (other
tenants, the memory traffic beside the run): two clean builds of the same commit priced Lamb's
lsmps run at 3.125 mm 4.13 and 9.45 s of loop CPU, the FDM o2's at that spacing 3.18 and 2.65 s.
Here the runs a ratio is read from (the cheapest FDM's and the cheapest particle scheme's, the
one or two each that bracket the target, studies.verdicts.target_runs) are computed again in
turn, REPEATS rounds of each in the same order, so that each round's ratio sets runs timed within
seconds of each other against each other; the ratio is the median over the rounds and its range
their lowest and highest."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .common import PerMode, cached_path, cached_run_ok, scene_cost, solve_run
from .sweep import Job
from .verdicts import target_runs, time_to_target

REPEATS = PerMode(quick=2, full=5)  # the smoke mode takes the quick mode's


def reached_by(ds: xr.Dataset, sc: str, solver: str) -> tuple[list[str], np.ndarray]:
    """The schemes of one solver that reach some target on scene sc, and their costs to each
    target [scheme, target] (NaN where not reached)."""
    cost = {str(m): ds.time_to_target_s.sel(scene=sc, scheme=m).values for m in ds.scheme.values
            if str(ds.solver.sel(scheme=m).values) == solver}
    names = [m for m, c in cost.items() if np.isfinite(c).any()]
    return names, np.stack([cost[m] for m in names]) if names else np.zeros((0, ds.sizes["target"]))


def cheapest(ds: xr.Dataset, sc: str, solver: str, k: int) -> str | None:
    """The scheme of `solver` cheapest to target k on scene sc, or None when none reaches it."""
    names, costs = reached_by(ds, sc, solver)
    if not names or not np.isfinite(costs[:, k]).any():
        return None
    return names[int(np.nanargmin(costs[:, k]))]


def paired_ratios(ds: xr.Dataset, scenes: tuple[str, ...], jobs: dict[tuple, Job], outdir: Path,
                  mode: str) -> xr.Dataset | None:
    """paired_ratio [paired_scene, repeat]: the cheapest particle scheme's cost to the finest
    target over the cheapest FDM's, each round's runs re-timed one after the other (solve_run),
    priced as the sweep prices them (scene_cost: a mirror model's loop counts for the whole
    scene); paired_fdm and paired_mps name the two schemes, paired_runs the runs. Only where
    every run it needs was computed by the sweep into `outdir` (jobs[(scene, scheme, spacing)]
    names them): nothing is re-timed that the sweep did not price."""
    k, target = ds.sizes["target"] - 1, float(ds.target.values[-1])
    rows = []
    for sc in (s for s in scenes if s in ds.scene.values):
        names = [cheapest(ds, sc, solver, k) for solver in ("fdm", "mps")]
        if None in names:
            continue
        err = {m: ds.error.sel(scene=sc, scheme=m).values for m in names}
        cost = {m: ds.cpu_time_s.sel(scene=sc, scheme=m).values for m in names}
        runs = {m: target_runs(err[m], cost[m], target)[0] for m in names}
        todo = [(m, i, jobs.get((sc, m, float(ds.spacing.values[i])))) for m in names for i in runs[m]]
        if any(j is None or not cached_run_ok(cached_path(outdir, j.solver, j.scene, j.config, j.overrides, j.half))
               for _, _, j in todo):
            continue
        ratios = []
        for _ in range(REPEATS[mode]):
            again = {m: cost[m].copy() for m in names}
            for m, i, j in todo:
                again[m][i] = scene_cost(solve_run(j.solver, j.scene, j.config, j.overrides, j.half))
            fdm_cost, mps_cost = (time_to_target(err[m], again[m], target)[0] for m in names)
            ratios.append(mps_cost / fdm_cost)
        said = "; ".join(f"{m} at " + ", ".join(f"{float(ds.spacing.values[i]) * 1e3:g}" for i in runs[m]) + " mm"
                         for m in names)
        rows.append((sc, *names, said, ratios))
    if not rows:
        return None
    out = xr.Dataset({"paired_ratio": (("paired_scene", "repeat"), np.array([r[4] for r in rows])),
                      "paired_fdm": ("paired_scene", [r[1] for r in rows]),
                      "paired_mps": ("paired_scene", [r[2] for r in rows]),
                      "paired_runs": ("paired_scene", [r[3] for r in rows])},
                     coords={"paired_scene": [r[0] for r in rows], "repeat": np.arange(1, REPEATS[mode] + 1)})
    out.paired_ratio.attrs.update(units="1", long_name=f"cost to {target:.0%} error of paired_mps over paired_fdm's, "
                                  "its runs re-timed side by side, one round per repeat")
    out.paired_fdm.attrs.update(long_name="the FDM scheme cheapest to the finest target")
    out.paired_mps.attrs.update(long_name="the particle scheme cheapest to the finest target")
    out.paired_runs.attrs.update(long_name="the runs each round re-times (those the cost to the target is read from)")
    out.paired_scene.attrs.update(long_name="scene whose cost ratio is re-timed side by side")
    out.repeat.attrs.update(long_name="round of the side-by-side re-timing", units="1")
    return out


def paired_value(ds: xr.Dataset, sc: str, m: str) -> tuple[float, float, float, int] | None:
    """(median, lowest, highest, rounds) of the re-timed ratio of scheme m on scene sc, or None
    where it was not re-timed (another scheme was the cheapest, or the sweep lacked a run)."""
    if "paired_ratio" not in ds or sc not in ds.paired_scene.values or str(ds.paired_mps.sel(paired_scene=sc).values) != m:
        return None
    r = ds.paired_ratio.sel(paired_scene=sc).values
    return float(np.median(r)), float(r.min()), float(r.max()), int(r.size)


def paired_text(ds: xr.Dataset) -> str:
    """The speed section's sentence on the re-timing ('' where none was made)."""
    if "paired_ratio" not in ds:
        return ""
    runs = "; ".join(f"{sc}: {r}" for sc, r in zip(ds.paired_scene.values, ds.paired_runs.values))
    return (f" The cost-ratio targets are judged on a side-by-side re-timing made after the sweep, beside no other "
            f"study: {ds.sizes['repeat']} rounds, each computing again in turn the runs the ratio to "
            f"{float(ds.target.values[-1]):.0%} is read from ({runs}); the ratio is the median of the rounds' ratios, "
            "its range their lowest and highest, as a shared machine's speed drifts over minutes between the moments "
            "a sweep reaches two runs.")
