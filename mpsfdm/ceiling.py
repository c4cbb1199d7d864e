"""The ceiling of the 3D wavefront's row work, measured by make bench beside it (mpsfdm.suite):
the wavefront's row kernels swept over a box whose fields all stay in this machine's last-level
cache. Temporal blocking can at best remove the memory traffic between the cache and DRAM, so no
stepper built on these rows runs faster; the bench states both rates against Devito's."""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from fdm import FDMConfig, FDMRun
from fdm._kernels import stress_3d, velocity_3d
from fdm.grid import G
from fdm.steppers import WAVEFRONT_CACHE_SHARE

from .bench import _square_scene, _timed_steps
from .shared import machine
from .shared.jit import kernel, on_threads


@kernel()
def _row_sweeps(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, n_steps, coef, real, order2, G):
    """n_steps of the 3D row sweeps alone (fdm/_kernels.py: velocity_3d, then stress_3d), no edge
    rules; coef and real as packed by fdm.steppers.TwoPassStepper."""
    Nz, Ny, Nx = vx.shape[0] - 2 * G, vx.shape[1] - 2 * G, vx.shape[2] - 2 * G
    cx, cy, cz = coef[0], coef[1], coef[2]
    for n in range(n_steps):
        velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, real[0], real[6], real[4], real[5], G, Nz, Ny, Nx, order2)
        stress_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, real[1], real[2], real[6],
                  cx[0, :Nx], cx[1, :Nx], cy[0, :Ny], cy[1, :Ny], cz[0, :Nz], cz[1, :Nz],
                  cx[2, :Nx - 1], cx[3, :Nx - 1], cy[2, :Ny - 1], cy[3, :Ny - 1], cz[2, :Nz - 1], cz[3, :Nz - 1],
                  G, Nz, Ny, Nx, order2)


@on_threads
def bench_rows_in_cache(size: int, steps: int, threads: int, dtype: str = "float64", order: int = 2,
                        repeats: int = 5) -> dict:
    """The ceiling of the 3D wavefront's row work: its row kernels (velocity_3d, stress_3d, one
    plane per thread task) swept over a box of size x size planes, as many planes as fill the
    wavefront's share of this machine's last-level cache (fdm.steppers.WAVEFRONT_CACHE_SHARE), so
    that no field leaves the cache; no edge rules. No temporal blocking of these rows can step
    faster than this; best of `repeats`, and the range."""
    h = 0.01
    plane = 9 * (size + 2 * G) ** 2 * np.dtype(dtype).itemsize
    nz = max(2 * threads, int(WAVEFRONT_CACHE_SHARE * machine.caches().l3 // plane) - 2 * G)
    cube = _square_scene(size, 3, h)
    box = replace(cube, geometry=replace(cube.geometry, Lz=(nz - 1) * h))
    run = FDMRun(box, FDMConfig(spacing=h, order=order, dtype=dtype, courant=0.3), displacement=False)
    run.use_stepper("two-pass")
    fields = [run.S[i] for i in run.loop.fidx[:9]]
    sweeps = lambda k: _row_sweeps(*fields, k, run.loop.coef, run.loop.real, order == 2, G)
    points = size * size * nz
    reps = max(1, round(steps * size / nz))  # as many point updates as `steps` steps of the size^3 cube
    jit, walls = _timed_steps(SimpleNamespace(advance=sweeps), reps, repeats)
    rates = [points * reps / w / 1e6 for w in walls]
    return {"solver": "fdm", "stepper": "rows in cache", "dim": 3, "order": order, "dtype": dtype, "threads": threads,
            "points": points, "planes": nz, "steps": reps, "jit_s": jit, "field_bytes": sum(f.nbytes for f in fields),
            "mpts_per_s": max(rates), "mpts_per_s_range": [min(rates), max(rates)]}
