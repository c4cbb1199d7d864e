"""The fixed `make bench` suite: every row of the performance targets in one process, side by side,
into build/bench/bench.json (shown by the report's performance section).

    python -m mpsfdm.suite --out build/bench/bench.json [--quick]
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .bench import bench_devito, bench_fdm, bench_mps, loop_calls, stream_triad
from .ceiling import bench_rows_in_cache
from .scaling import float32_cost, scaling_table
from .shared import machine
from .shared.schema import git_revision
from .shared.timeloop import MEMORY_SHARE, available_memory

GUARDED_BYTES = 64 << 20


def library_versions() -> dict[str, str]:
    """Python's and each library's version the bench ran with ("not installed" for an absent peer)."""
    out = {"python": sys.version.split()[0]}
    for pkg in ("numpy", "numba", "scipy", "xarray", "devito"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


# ---- suite -----------------------------------------------------------------------------------------
def _devito_pair(res: dict, add, size: int, steps: int, threads: int, dtype: str, order: int, dim: int) -> dict | None:
    """Devito's default and autotuned runs on this case; the faster one, or None without Devito."""
    runs = []
    for autotune in (False, True):
        try:
            # in a child process: OpenMP's worker threads keep spinning after a parallel region and
            # would slow the numba runs that follow in this process
            with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
                r = pool.submit(bench_devito, size, steps, threads, dtype, order, autotune=autotune, dim=dim).result()
            runs.append(add(r))
        except ImportError as err:
            res.setdefault("skipped", []).append(f"devito: {err} (pip install -e '.[bench]')")
            return None
    return max(runs, key=lambda r: r["mpts_per_s"])


def _ratio(ours: dict, theirs: dict) -> dict:
    """Our best rate over Devito's best, and the range from the two runs' repeat ranges (worst
    against best, best against worst)."""
    lo, hi = ours["mpts_per_s_range"]
    dlo, dhi = theirs["mpts_per_s_range"]
    return {"ratio": ours["mpts_per_s"] / theirs["mpts_per_s"], "range": [lo / dhi, hi / dlo]}


def suite(out: Path, quick: bool = False) -> dict:
    """The fixed `make bench` suite (quick: small sizes, for a smoke check), with the performance
    issue's target table in res["targets"]."""
    T = 2
    n_triad = 1 << (22 if quick else 25)
    res = {"git": git_revision(), "machine": {**machine.describe(), "threads": T, "versions": library_versions(),
                       "stream_triad_gb_s": stream_triad(n_triad),
                       "stream_triad_gb_s_mccalpin_24B": stream_triad(n_triad, write_allocate=False)}, "runs": []}
    bw = res["machine"]["stream_triad_gb_s"] * 1e9
    big = 400 if quick else 2000
    # the same triad over three arrays as large as the 2D float64 state (5 fields of big^2): where the
    # host's last-level cache holds that much, this is the bound the 2D kernels actually face
    res["machine"]["stream_triad_gb_s_at_2d_state_size"] = stream_triad(5 * (big + 4) ** 2 // 3)
    bw_state = res["machine"]["stream_triad_gb_s_at_2d_state_size"] * 1e9

    def add(r):
        if "bytes_per_point_step" in r:
            r["bandwidth_fraction"] = r["mpts_per_s"] * 1e6 * r["bytes_per_point_step"] / bw
            if r["dim"] == 2 and r["points"] == big ** 2:
                r["bandwidth_fraction_at_state_size"] = r["mpts_per_s"] * 1e6 * r["bytes_per_point_step"] / bw_state
        if r["solver"] == "mps":
            r["bandwidth_fraction"] = r["mparticle_steps_per_s"] * 1e6 * r["bytes_per_particle_step"] / bw
        res["runs"].append(r)
        print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()}), flush=True)
        return r

    targets = res["targets"] = []

    def target(figure, measured, goal, met):
        """met: None for a figure that is measured, not aimed at."""
        targets.append({"figure": figure, "measured": measured, "target": goal, "met": None if met is None else bool(met)})

    steps2d = 24 if quick else 96  # a multiple of the default time_block
    for dtype in ("float32", "float64"):
        ours = add(bench_fdm(big, steps2d, T, dtype, 2, 2))
        add(bench_fdm(big, steps2d, T, dtype, 2, 2, two_pass=True))
        devito = _devito_pair(res, add, big, steps2d, T, dtype, 2, 2)
        if devito:
            res.setdefault("devito_ratio", {})[dtype] = _ratio(ours, devito)["ratio"]
            r = _ratio(ours, devito)
            target(f"FDM 2D {big}^2 order 2 {dtype} / Devito", f"{r['ratio']:.2f}x ({r['range'][0]:.2f}-{r['range'][1]:.2f})",
                   "ahead", r["ratio"] > 1)
    add(bench_fdm(big, steps2d, T, "float64", 4, 2))
    n3, steps3 = (64, 10) if quick else (200, 50)
    for order, dtypes in ((2, ("float32", "float64")), (4, ("float32", "float64"))):
        for dtype in dtypes:
            ours = add(bench_fdm(n3, steps3, T, dtype, order, 3))
            if order == 2:  # what the wavefront gains over the two-pass loop
                add(bench_fdm(n3, steps3, T, dtype, order, 3, two_pass=True))
            rows = add(bench_rows_in_cache(n3, steps3, T, dtype, order))
            devito = _devito_pair(res, add, n3, steps3, T, dtype, order, 3)
            if devito:
                r = _ratio(ours, devito)
                target(f"FDM 3D {n3}^3 order {order} {dtype} / Devito", f"{r['ratio']:.2f}x ({r['range'][0]:.2f}-{r['range'][1]:.2f})",
                       ">= 2.5x", r["ratio"] >= 2.5)
                # what bounds the ratio: the same row kernels with every field in cache, against Devito
                c = _ratio(rows, devito)
                target(f"FDM 3D order {order} {dtype}: its row kernels with the fields in cache / Devito",
                       f"{c['ratio']:.2f}x ({c['range'][0]:.2f}-{c['range'][1]:.2f}); the wavefront reaches "
                       f"{ours['mpts_per_s'] / rows['mpts_per_s']:.2f} of it", "measured", None)
    res["loop_calls"] = loop_calls()
    for row in res["loop_calls"]:
        target(f"FDM {row['case']}: Python calls per step in the time loop", f"{row['python_calls_per_step']:.1f} ({row['stepper']})",
               "one per output stretch", row["stepper"] != "per step")
    n2, s2 = (100, 20) if quick else (448, 100)  # 448^2 = 200,704 particles
    mps2 = {dtype: add(bench_mps(n2, s2, T, dtype, 2)) for dtype in ("float32", "float64")}
    best = max(mps2.values(), key=lambda r: r["mparticle_steps_per_s"])
    rng = best["mparticle_steps_per_s_range"]
    target(f"MPS 2D {best['particles']:,} particles, paper scheme, best of float32/float64",
           f"{best['mparticle_steps_per_s']:.1f} M ({rng[0]:.1f}-{rng[1]:.1f}, {best['dtype']})", ">= 30 M",
           best["mparticle_steps_per_s"] >= 30)
    f32, f64 = mps2["float32"]["mparticle_steps_per_s"], mps2["float64"]["mparticle_steps_per_s"]
    target("MPS float32 against float64 (2D paper scheme)", f"{f32 / f64:.2f}x", "faster", f32 > f64)
    n3m, s3m = (22, 10) if quick else (47, 30)  # 47^3 = 103,823 particles
    mps3 = [add(bench_mps(n3m, s3m, T, dtype, 3)) for dtype in ("float32", "float64")]
    b3 = max(mps3, key=lambda r: r["mparticle_steps_per_s"])
    target(f"MPS 3D {b3['particles']:,} particles", f"{b3['mparticle_steps_per_s']:.1f} M ({b3['dtype']})", ">= 8 M",
           b3["mparticle_steps_per_s"] >= 8)
    for scheme in ("corrected", "tlsph"):
        rs = [add(bench_mps(n2, s2, T, dtype, 2, scheme)) for dtype in ("float32", "float64")]
        b = max(rs, key=lambda r: r["mparticle_steps_per_s"])
        target(f"MPS {scheme} 2D, best of float32/float64", f"{b['mparticle_steps_per_s']:.1f} M ({b['dtype']})", ">= 20 M",
               b["mparticle_steps_per_s"] >= 20)
    # the second-order scheme against the paper scheme, both in float32, measured in this run
    ls = add(bench_mps(n2, s2, T, "float32", 2, "lsmps"))
    add(bench_mps(n2, s2, T, "float64", 2, "lsmps"))
    share = ls["mparticle_steps_per_s"] / f32
    lo, hi = ls["mparticle_steps_per_s_range"]
    plo, phi = mps2["float32"]["mparticle_steps_per_s_range"]
    target("MPS lsmps 2D float32 against the paper scheme's float32", f"{share:.2f}x ({lo / phi:.2f}-{hi / plo:.2f}; "
           f"{ls['mparticle_steps_per_s']:.1f} M)", ">= 1.5x", share >= 1.5)
    assembly = ls["assembly_s"] / (1000 * ls["wall_s"] / ls["steps"])
    target(f"MPS lsmps 2D {ls['particles']:,} particles: the operator's assembly / a 1,000-step run (float32)",
           f"{100 * assembly:.1f} %", "<= 10 %", assembly <= 0.1)
    # lsmps in 3D beside the paper scheme's 3D rows above, both in float32
    ls3 = add(bench_mps(n3m, s3m, T, "float32", 3, "lsmps"))
    add(bench_mps(n3m, s3m, T, "float64", 3, "lsmps"))
    p3 = next(r for r in mps3 if r["dtype"] == "float32")
    lo, hi = ls3["mparticle_steps_per_s_range"]
    plo, phi = p3["mparticle_steps_per_s_range"]
    share3 = ls3["mparticle_steps_per_s"] / p3["mparticle_steps_per_s"]
    target("MPS lsmps 3D float32 against the paper scheme's 3D float32", f"{share3:.2f}x ({lo / phi:.2f}-{hi / plo:.2f}; "
           f"{ls3['mparticle_steps_per_s']:.1f} M)", "measured", None)
    assembly3 = ls3["assembly_s"] / (1000 * ls3["wall_s"] / ls3["steps"])
    target(f"MPS lsmps 3D {ls3['particles']:,} particles: the operator's assembly / a 1,000-step run (float32)",
           f"{100 * assembly3:.1f} %", "measured", None)
    target(f"neighbour build 2D {mps2['float64']['particles']:,} particles", f"{mps2['float64']['neighbour_build_s']:.3f} s",
           "<= 0.2 s", mps2["float64"]["neighbour_build_s"] <= 0.2)
    target(f"neighbour build 3D {mps3[1]['particles']:,} particles", f"{mps3[1]['neighbour_build_s']:.3f} s", "<= 1 s",
           mps3[1]["neighbour_build_s"] <= 1.0)
    res["float32_cost"] = float32_cost(spacing=0.01 if quick else 0.005)
    for row in res["float32_cost"]:
        d = max(row["rel_l2_diff"].values())
        target(f"{row['solver'].upper()} float32 accuracy cost ({row['scene']}, h = {row['spacing']:g} m)",
               f"{100 * d:.3g} % of the float64 field (L2)", "measured", None)
    # scaling: rate and peak memory from about 1e4 points or particles to the largest run that fits
    res["scaling"] = scaling_table(T, quick)
    lsmps_rows = [r for r in res["scaling"] if r.get("scheme") == "lsmps" and r["dim"] == 2]
    at_1e6 = min(lsmps_rows, key=lambda r: abs(math.log(r["size"] / 1e6)))
    per = at_1e6["run_rss_bytes"] / at_1e6["size"]
    target(f"MPS lsmps 2D run memory per particle at {at_1e6['size']:.3g} particles (the scaling row nearest 1e6)",
           f"{per:.0f} B", "<= 600 B", per <= 600)
    largest = max(r["size"] for r in lsmps_rows)
    fits = MEMORY_SHARE * available_memory() / (at_1e6["estimate_bytes"] / at_1e6["size"])
    target("MPS lsmps 2D: the largest run that fits in the memory share (by its work estimate)",
           f"{fits:.3g} particles (largest run measured {largest:.3g})", ">= 1e7", fits >= 1e7)
    rows3 = [r for r in res["scaling"] if r.get("scheme") == "lsmps" and r["dim"] == 3]
    if rows3:
        big = max(rows3, key=lambda r: r["size"])
        fits3 = MEMORY_SHARE * available_memory() / (big["estimate_bytes"] / big["size"])
        target("MPS lsmps 3D: run memory per particle at its largest scaling row, and the largest run that fits",
               f"{big['run_rss_bytes'] / big['size']:.0f} B at {big['size']:.3g}; about {fits3:.3g} particles fit", "measured", None)
    # the guard's estimate is a target where the guard matters: runs of 64 MiB and more (below, a few
    # MiB of fixed per-run overhead, thread pools and small tables, dominate; the table shows them all)
    for r in (r for r in res["scaling"] if r["run_rss_bytes"] >= GUARDED_BYTES):
        share = r["estimate_bytes"] / r["run_rss_bytes"]
        target(f"work estimate / run memory, {r['solver']} {r['dim']}D {r.get('scheme', '')} n = {r['n']}".replace("  ", " "),
               f"{share:.2f}", "0.8-1.2", 0.8 <= share <= 1.2)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mpsfdm.suite", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (a smoke run)")
    ap.add_argument("--out", default="build/bench/bench.json")
    args = ap.parse_args(argv)
    suite(Path(args.out), quick=args.quick)
    print(f"bench -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
