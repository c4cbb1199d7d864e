"""Benchmarks (not tests): solver throughput against the machine's memory bandwidth and Devito.

    python -m mpsfdm.suite --out build/bench/bench.json      (make bench; mpsfdm/suite.py)
    mpsfdm bench fdm|mps --size N --steps K --threads T --dtype D [--order O] [--dim 2|3] --json

FDM figure: million grid-point updates per second (one full time step at one grid point, the
boundary images included), for the solver's own stepper (2D: fdm/_blocked.py, 3D: fdm/_wavefront.py)
and the two-pass loop beside it; best of three repeats. MPS: million particle-steps per second and
bond evaluations per second (two per bond per step: pressure and force pass). Each run reports the JIT
time apart from the timed steps, the peak resident memory, the STREAM triad bandwidth of the same
process (32 bytes per element, write-allocate counted; the 24-byte McCalpin figure beside it), and
the throughput as a fraction of the bound bandwidth / (bytes moved per point per step).
"""
from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time
import warnings
from dataclasses import replace

import numba as nb
import numpy as np

from fdm import FDMConfig, FDMRun
from mps import MPSConfig, MPSRun
from mps.bonds import lattice_bonds
from mps.build import scheme_of
from scene import Boundaries, Boundary, Crack, Geometry, Layer, Output, PointForce, Receivers, Scene, load_scene

from .shared import machine
from .shared.jit import kernel, on_threads


# ---- machine ------------------------------------------------------------------------------------
@kernel(parallel=True)
def _triad(a, b, c, s):
    for i in nb.prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


def stream_triad(n: int = 1 << 25, repeats: int = 5, write_allocate: bool = True) -> float:
    """Best-of STREAM triad a = b + s c over float64 arrays of n elements [GB/s]. McCalpin's
    convention counts 24 bytes per element; the memory actually moves 32 (the store's cache line
    is read first: write-allocate), which is the bound a stencil whose every written array is also
    read can approach, so that is the default here."""
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    _triad(a, b, c, 3.0)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        _triad(a, b, c, 3.0)
        best = min(best, time.perf_counter() - t0)
    return (32.0 if write_allocate else 24.0) * n / best / 1e9


def _timed_steps(run, steps: int, repeats: int = 1) -> tuple[float, list[float]]:
    """(first-step time, i.e. JIT compile or cache load; wall times of `repeats` runs of `steps`
    further steps), the steps taken the way the solver's time loop takes them (FDM: `advance`,
    one call)."""
    advance = getattr(run, "advance", None)
    one = run.step if advance is None else (lambda: advance(1))
    t0 = time.perf_counter()
    one()
    jit = time.perf_counter() - t0
    one()
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        if advance is None:
            for _ in range(steps):
                run.step()
        else:
            advance(steps)
        walls.append(time.perf_counter() - t0)
    return jit, walls


def peak_rss_mb() -> float:
    """This process's peak resident memory so far [MiB] (the bench's runs share it)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _square_scene(n: int, dim: int, h: float):
    mat = load_scene("uenishi2009").material
    L = (n - 1) * h
    faces = {"front": Boundary(), "back": Boundary()} if dim == 3 else {}
    return Scene(name=f"bench_{dim}d_{n}", material=mat, duration=1.0,
                 geometry=Geometry(Lx=L, Lz=L, Ly=L if dim == 3 else None),
                 boundaries=Boundaries(left=Boundary("fixed"), **faces), receivers=Receivers(), output=Output())


# ---- FDM ------------------------------------------------------------------------------------------
def fdm_bytes_per_point(dim: int, order: int, itemsize: int) -> int:
    """Compulsory traffic of one two-pass step per grid point with perfect stencil reuse in cache,
    without displacement (no outputs): the velocity pass reads the stresses and reads+writes v, the
    stress pass reads v and reads+writes the stresses. 2D: 3 + 2*2 + 2 + 2*3 = 15 arrays; 3D: 6 +
    2*3 + 3 + 2*6 = 27."""
    arrays = 15 if dim == 2 else 27
    return arrays * itemsize


def fdm_blocked_bytes_per_point(run: FDMRun) -> float:
    """Traffic per point and step of the blocked stepper (fdm/_blocked.py): per block of T steps
    every state array is read and written once by the tile sweep, and the rows within (2T + 1) L
    of each seam a second time by the seam sweep; divided by T."""
    T, L = run.time_block, run.config.order // 2
    Nz = run.grid.n["z"]
    seams = 0 if run.tiles is None else len(run.tiles) - 2
    per_block = 2 * len(run.S) * run.S.itemsize * (1.0 + seams * (4 * T + 2) * L / Nz)
    return per_block / T


@on_threads
def bench_fdm(size: int, steps: int, threads: int, dtype: str = "float64", order: int = 2, dim: int = 2,
              two_pass: bool = False, repeats: int = 3, **config: object) -> dict:
    """The solver's stepper (2D: blocked; 3D: the wavefront; two_pass: the two-pass loop instead),
    best of `repeats`. Wavefront traffic: each state array read and written once per block."""
    h = 0.01
    t0 = time.perf_counter()
    # no outputs are asked for, so no displacement is kept: v and sigma only, as in Devito's operator
    run = FDMRun(_square_scene(size, dim, h), FDMConfig(spacing=h, order=order, dtype=dtype, courant=0.3, **config),
                 displacement=False)
    if two_pass:
        run.use_stepper("two-pass")
    setup = time.perf_counter() - t0
    jit, walls = _timed_steps(run, steps, repeats)
    wall = min(walls)
    points = size ** dim
    itemsize = np.dtype(dtype).itemsize
    fields = sum(a.nbytes for a in run.F.values())
    per_point = (fdm_blocked_bytes_per_point(run) if run.blocked else
                 2 * len(run.S) * itemsize / run.time_block if run.stepper == "wavefront" else fdm_bytes_per_point(dim, order, itemsize))
    return {"solver": "fdm", "stepper": run.stepper, "dim": dim, "order": order,
            "dtype": dtype, "threads": threads, "points": points, "steps": steps, "wall_s": wall,
            "mpts_per_s": points * steps / wall / 1e6, "mpts_per_s_median": points * steps / float(np.median(walls)) / 1e6,
            "mpts_per_s_range": [points * steps / max(walls) / 1e6, points * steps / wall / 1e6],
            "jit_s": jit, "setup_s": setup, "bytes_per_point_step": per_point,
            "time_block": run.time_block if run.blocked or run.stepper == "wavefront" else 1,
            "tiles": 0 if not run.blocked or run.tiles is None else len(run.tiles) - 1,
            "cache_budget_bytes": getattr(run.loop, "cache_bytes", None), "caches": machine.caches().as_dict(),
            "field_bytes": fields, "peak_rss_mb": peak_rss_mb()}


# ---- MPS ------------------------------------------------------------------------------------------
@on_threads
def bench_mps(size: int, steps: int, threads: int, dtype: str = "float64", dim: int = 2, scheme: str = "paper",
              repeats: int = 3) -> dict:
    """size = particles per side; best of `repeats` runs of `steps` steps (and their range), each pass
    timed apart, and the neighbour build (mps.bonds.lattice_bonds, best of three) apart from the rest
    of the set-up."""
    l0 = 0.01
    t0 = time.perf_counter()
    run = MPSRun(_square_scene(size, dim, l0), MPSConfig(spacing=l0, dtype=dtype, scheme=scheme))
    setup = time.perf_counter() - t0
    counts = {a: size for a in run.axes}
    builds = []
    for _ in range(3):
        t0 = time.perf_counter()
        lattice_bonds(counts, l0, run.axes, run.config.re)
        builds.append(time.perf_counter() - t0)
    assembly = math.inf
    for _ in range(repeats if run.scheme.stencil_rows else 0):  # the lsmps operator's assembly, best of repeats
        t0 = time.perf_counter()
        scheme_of(run.particles, run.config, run.zeta)
        assembly = min(assembly, time.perf_counter() - t0)
    jit, walls = _timed_steps(run, steps, repeats)
    wall = min(walls)
    parts = {}
    for name, fn in (("pressure", run.pressures), ("force", run.force_pass), ("update", lambda: run.update(0.0))):
        fn()  # where the time goes, pass by pass (update with dt = 0 leaves the state as it is)
        best = math.inf
        for _ in range(repeats):
            t1 = time.perf_counter()
            for _ in range(steps):
                fn()
            best = min(best, (time.perf_counter() - t1) / steps)
        parts[name + "_s_per_step"] = best
    n, nbonds = len(run.x0), run.bonds.n_bonds
    itemsize = np.dtype(dtype).itemsize
    if run.scheme.stencil_rows:  # lsmps: K v (vel read, w written), y = u - zeta w (pos, x0, w read, y written),
        # K y (y read, acc written), the update (acc, vel, pos, theta, omega, alpha read; vel, pos, theta, omega written)
        bytes_step = n * (4 + 8 + 4 + 15) * itemsize
    elif run.stencil is not None:  # lattice passes: the frame rows and p read, acc/alpha (and p) written
        frame = run.scheme.frame.shape[0]
        per_particle = (2 * frame + 2 * dim + 2 + (2 * dim + 2 if dim == 3 else 4)) * itemsize
        bytes_step = n * per_particle
    else:  # per bond and pass: index (8 B) + r0 (d items) + dist + w; per particle: pos, vel, theta/omega...
        bytes_step = 2 * nbonds * (8 + (dim + 2) * itemsize) + n * (4 * dim + 6) * itemsize
    return {"solver": "mps", "dim": dim, "scheme": scheme, "dtype": dtype, "threads": threads, "particles": n,
            "bonds": nbonds, "steps": steps, "wall_s": wall, "mparticle_steps_per_s": n * steps / wall / 1e6,
            "mparticle_steps_per_s_range": [n * steps / max(walls) / 1e6, n * steps / wall / 1e6],
            "passes": "lattice" if run.stencil is not None else "bond list",
            "bond_evals_per_s": 2 * nbonds * steps / wall, "jit_s": jit, "neighbour_build_s": min(builds),
            "setup_s": setup, "assembly_s": assembly if run.scheme.stencil_rows else None, "bytes_per_particle_step": bytes_step / n,
            "bond_bytes_per_particle": run.bonds.nbytes() / n, "peak_rss_mb": peak_rss_mb(), **parts}


def python_calls_per_step(run: FDMRun, steps: int) -> float:
    """Python-level function calls per step while `run.advance(steps)` runs (sys.setprofile's call
    events: the time loop's own Python, not the numba kernels it enters)."""
    run.advance(1)
    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        calls += event == "call"
    sys.setprofile(count)
    try:
        run.advance(steps)
    finally:
        sys.setprofile(None)
    return calls / steps


def loop_calls(steps: int = 20) -> list[dict]:
    """Python calls per step for the FDM's kinds of scene: each takes one numba call per stretch."""
    base = _square_scene(101, 2, 0.01)
    cases = {"2D uniform": base,
             "2D CPML": replace(base, boundaries=replace(base.boundaries, right=Boundary("absorbing"))),
             "2D layered": replace(base, layers=(Layer("z", 0.0, 0.5, replace(base.material, E=2 * base.material.E)),)),
             "2D cracked": replace(base, cracks=(Crack((0.3, 0.2), (0.3, 0.8)),)), "2D surface load": replace(
                 base, forces=(PointForce(0.5, 1.0, load_scene("lamb").forces[0].wavelet, fz=-1.0),)),
             "3D": _square_scene(31, 3, 0.01)}
    rows = []
    for name, scene in cases.items():
        run = FDMRun(scene, FDMConfig(spacing=0.01, courant=0.3), displacement=False)
        rows.append({"case": name, "stepper": run.stepper,
                     "python_calls_per_step": python_calls_per_step(run, steps)})
    return rows


# ---- Devito -----------------------------------------------------------------------------------------
def bench_devito(size: int, steps: int, threads: int, dtype: str = "float64", order: int = 2,
                 autotune: bool = False, repeats: int = 3, dim: int = 2) -> dict:
    """Devito's elastic velocity-stress operator (staggered grid, the form of its elastic tutorial)
    on the same grid, order, dtype and thread count; OpenMP, default optimisation ('advanced'),
    best of `repeats`; autotune: one aggressive autotuning apply first (not timed)."""
    os.environ.setdefault("DEVITO_LANGUAGE", "openmp")
    os.environ["OMP_NUM_THREADS"] = str(threads)
    os.environ.setdefault("DEVITO_LOGGING", "ERROR")
    from devito import Eq, Grid, Operator, TensorTimeFunction, VectorTimeFunction, diag, div, grad, solve
    warnings.simplefilter("ignore")  # after the import, which adds sympy's deprecation filters
    mat = load_scene("uenishi2009").material
    h = 0.01
    grid = Grid(shape=(size,) * dim, extent=((size - 1) * h,) * dim, dtype=np.dtype(dtype).type)
    v = VectorTimeFunction(name="v", grid=grid, space_order=order, time_order=1)
    tau = TensorTimeFunction(name="t", grid=grid, space_order=order, time_order=1)
    lam, mu, b = mat.lam(dim), mat.mu, 1.0 / mat.rho
    u_v = Eq(v.forward, solve(v.dt - b * div(tau), v.forward))
    u_t = Eq(tau.forward, solve(tau.dt - lam * diag(div(v.forward)) - mu * (grad(v.forward) + grad(v.forward).transpose(inner=False)),
                                tau.forward))
    op = Operator([u_v, u_t])
    dt = 0.3 * h / mat.cp(dim)
    t0 = time.perf_counter()
    op.apply(time_m=0, time_M=1, dt=dt)  # JIT compile
    jit = time.perf_counter() - t0
    if autotune:
        op.apply(time_m=0, time_M=steps - 1, dt=dt, autotune="aggressive")
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        summary = op.apply(time_m=0, time_M=steps - 1, dt=dt)
        walls.append(time.perf_counter() - t0)
    wall = min(walls)
    gpts = None
    try:
        gpts = float(summary.globals["fdlike"].gpointss)
    except (KeyError, AttributeError, TypeError):
        pass
    points = size ** dim
    return {"solver": "devito", "stepper": "autotuned" if autotune else "default", "dim": dim, "order": order,
            "dtype": dtype, "threads": threads, "points": points, "steps": steps, "wall_s": wall,
            "mpts_per_s": points * steps / wall / 1e6,
            "mpts_per_s_range": [points * steps / max(walls) / 1e6, points * steps / wall / 1e6], "jit_s": jit,
            "devito_gpts_per_s": gpts}


def run_bench(args: argparse.Namespace) -> dict:
    """One `mpsfdm bench` run from parsed CLI arguments."""
    if args.solver == "fdm":
        r = bench_fdm(args.size, args.steps, args.threads, args.dtype, args.order, args.dim,
                      two_pass=getattr(args, "two_pass", False))
        r["bandwidth_fraction"] = r["mpts_per_s"] * 1e6 * r["bytes_per_point_step"] / (stream_triad() * 1e9)
    else:
        r = bench_mps(args.size, args.steps, args.threads, args.dtype, args.dim, getattr(args, "scheme", "paper"))
        r["bandwidth_fraction"] = r["mparticle_steps_per_s"] * 1e6 * r["bytes_per_particle_step"] / (stream_triad() * 1e9)
    return r
