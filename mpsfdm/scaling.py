"""How cost and memory grow with size, for `make bench`: each size runs in a fresh process, so
that its peak resident memory is its own. Sizes start near START_POINTS points or particles and
grow GROWTH-fold up to the largest whose work estimate (the solver's own `work_estimate`, the
figure the work guard refuses by) fits in MEMORY_SHARE of the memory available here; a case stops
earlier when its next size would take more than TIME_CAP_S, and says so. The rise of peak RSS
over the process before the run is the run's memory, set beside the estimate. Also: what float32
costs in accuracy against float64 (`float32_cost`)."""
from __future__ import annotations

import math
import multiprocessing
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import fdm
import mps
from fdm import FDMConfig
from fdm import solve as fdm_solve
from mps import MPSConfig
from mps import solve as mps_solve
from mpsfdm.shared.jit import on_threads
from mpsfdm.shared.timeloop import MEMORY_SHARE, available_memory
from scene import load_scene

from .bench import _square_scene

CASES = (("fdm", 2, {"order": 2}), ("fdm", 3, {"order": 2}), ("mps", 2, {"scheme": "paper"}),
         ("mps", 2, {"scheme": "lsmps"}), ("mps", 3, {"scheme": "paper"}), ("mps", 3, {"scheme": "lsmps"}))
START_POINTS = 1e4
GROWTH = 4.0
TIME_CAP_S = 300.0      # the longest a single size may be predicted to take (set-up and timed steps)
TIMED_S = 0.5           # wall time of the timed steps at each size (at least MIN_STEPS of them)
MIN_STEPS = 3
SPACING = 0.01
SOLVERS = {"fdm": fdm, "mps": mps}


def _config(solver: str, config: dict) -> object:
    return SOLVERS[solver].Config(spacing=SPACING, courant=0.3, **config)


def rss_now() -> int:
    """This process's resident memory now [bytes] (/proc/self/statm)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()


def peak_rss() -> int:
    """This process's peak resident memory [bytes]: VmHWM of /proc/self/status, the high-water mark of
    its own address space (getrusage's ru_maxrss is not used: Linux carries it over from the parent
    through fork and exec, so a child would report its parent's peak)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise OSError("no VmHWM in /proc/self/status")


def reset_peak_rss() -> None:
    """Set the high-water mark to the resident memory now (Linux >= 4.0: '5' into
    /proc/self/clear_refs); where that is refused the mark keeps the earlier peak."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def estimate(solver: str, dim: int, n: int, config: dict) -> float:
    """The work guard's memory estimate [bytes] of the size-n run (nothing is allocated)."""
    return SOLVERS[solver].work_estimate(_square_scene(n, dim, SPACING), _config(solver, config))[0]


@on_threads
def measure(solver: str, dim: int, n: int, config: dict, threads: int) -> dict:
    """In this process: kernels compiled on a tiny run first (their memory is the baseline), then
    the size-n run built and stepped for TIMED_S; rate per point (particle) step, peak RSS, its
    rise over the baseline, and the work estimate."""
    module = SOLVERS[solver]
    tiny = module.make_run(_square_scene(16, dim, SPACING), _config(solver, config))
    tiny.warm_up()
    tiny.advance(2)
    del tiny
    reset_peak_rss()  # the compile's transient peak is not the run's
    base = rss_now()
    t0 = time.perf_counter()
    run = module.make_run(_square_scene(n, dim, SPACING), _config(solver, config))
    run.warm_up()
    run.advance(1)
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    run.advance(1)
    one = time.perf_counter() - t0
    steps = max(MIN_STEPS, min(1000, math.ceil(TIMED_S / max(one, 1e-9))))
    t0 = time.perf_counter()
    run.advance(steps)
    wall = time.perf_counter() - t0
    peak = peak_rss()
    units = n ** dim
    return {"solver": solver, "dim": dim, **config, "threads": threads, "n": n, "size": units, "steps": steps,
            "wall_s": wall, "setup_s": setup, "rate_per_s": units * steps / wall, "peak_rss_bytes": peak,
            "baseline_rss_bytes": base, "run_rss_bytes": peak - base, "estimate_bytes": estimate(solver, dim, n, config)}


def measure_in_child(solver: str, dim: int, n: int, config: dict, threads: int) -> dict:
    """`measure` in a fresh spawned process: a peak RSS of this run alone."""
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(measure, solver, dim, n, config, threads).result()


def sizes(solver: str, dim: int, config: dict, limit: float) -> list[int]:
    """Points per side from about START_POINTS in total, GROWTH-fold in total each step, while the
    work estimate stays within `limit` bytes."""
    out, k = [], 0
    while True:
        n = max(4, round((START_POINTS * GROWTH ** k) ** (1 / dim)))
        if out and n <= out[-1]:
            n = out[-1] + 1
        if estimate(solver, dim, n, config) > limit:
            return out
        out.append(n)
        k += 1


def scaling_table(threads: int, quick: bool = False) -> list[dict]:
    """Every case of CASES at every size that fits (quick: the first two sizes)."""
    limit = MEMORY_SHARE * available_memory()
    rows = []
    for solver, dim, config in CASES:
        ns = sizes(solver, dim, config, limit)
        ns = ns[:2] if quick else ns
        for i, n in enumerate(ns):
            r = measure_in_child(solver, dim, n, config, threads)
            r["largest_that_fits"] = i == len(ns) - 1 and not quick
            rows.append(r)
            print(f"  scaling {solver} {dim}D {config}: n = {n} ({r['size']:.3g}), {r['rate_per_s'] / 1e6:.3g} M/s, "
                  f"run memory {r['run_rss_bytes'] / 2**20:.0f} MiB (estimate {r['estimate_bytes'] / 2**20:.0f})", flush=True)
            predicted = GROWTH * (r["setup_s"] + r["wall_s"])
            if i + 1 < len(ns) and predicted > TIME_CAP_S:
                r["stopped"] = (f"the next size, {ns[i + 1]} per side, would take about {predicted:.0f} s "
                                f"(over the {TIME_CAP_S:.0f} s cap); {ns[-1]} per side would still fit in memory")
                break
    return rows


def float32_cost(scene_name: str = "uenishi2009_smooth", spacing: float = 0.005) -> list[dict]:
    """Relative L2 difference of the float32 run's displacement snapshots from the float64 run's,
    for each solver on the same scene and spacing, and each run's wall time."""
    scene = load_scene(scene_name)
    rows = []
    for solver, solve, config in (("fdm", fdm_solve, FDMConfig), ("mps", mps_solve, MPSConfig)):
        out, wall = {}, {}
        for dtype in ("float64", "float32"):
            solve(scene, config(spacing=spacing, dtype=dtype))  # compile or load first
            t0 = time.perf_counter()
            out[dtype] = solve(scene, config(spacing=spacing, dtype=dtype))
            wall[dtype] = time.perf_counter() - t0
        diff = {v: float(np.linalg.norm(out["float32"][v].values - out["float64"][v].values)
                         / np.linalg.norm(out["float64"][v].values)) for v in ("ux", "uz")}
        rows.append({"solver": solver, "scene": scene_name, "spacing": spacing, "rel_l2_diff": diff,
                     "wall_s": wall})
    return rows
