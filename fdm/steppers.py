"""The time loops that take many steps per call, and the constant arguments each packs once per run:
the temporally blocked 2D stepper (fdm/_blocked.py), the 3D wavefront (fdm/_wavefront.py) and the
two-pass loop of every other scene without cracks or surface loads (fdm/_sweeps.py). Each
`advance(run, k, modes, vals, famp)` takes the k steps' edge codes and force increments from
`fdm.run.FDMRun.advance`."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba as nb
import numpy as np

from . import _blocked, _sweeps, _wavefront
from .config import FDMConfig
from .edges import edge_axes
from .grid import G, Grid

if TYPE_CHECKING:  # annotations only: fdm.run imports this module
    from .run import FDMRun

# the state the 3D wavefront may keep in the shared cache (32 MiB of L3 on the machine it was tuned on)
WAVEFRONT_CACHE_BYTES = 24 << 20


def tiling(Nz: int, row_bytes: int, config: FDMConfig) -> tuple[int, np.ndarray | None]:
    """(steps per block T, tile seams) for the blocked stepper; seams None: one tile, one thread.

    A tile holds at most about config.tile_bytes of rows; it must outlast 2T half-steps of shrinking by
    L = order/2 rows per side with the seam trapezoids disjoint: inner tiles >= (4T + 3) L rows,
    edge tiles >= (2T + 2) L + G + 2 (the z edges' images reach G rows in)."""
    T, L = max(1, config.time_block), config.order // 2
    shortest = max((4 * T + 3) * L, (2 * T + 2) * L + G + 2)
    # as many tiles as the cache budget asks, and at least two per thread where they fit
    n_tiles = max(Nz // max(shortest, config.tile_bytes // row_bytes), min(Nz // shortest, 2 * nb.get_num_threads()))
    if n_tiles < 2:
        return T, None
    return T, np.linspace(0, Nz, n_tiles + 1).round().astype(np.int64)


def stencil_bands(g: Grid) -> np.ndarray:
    """The stress update's (c1, c2) per axis (x[, y], z), at integer nodes (rows 0-1) and half nodes
    (rows 2-3, one shorter), shaped (axis, 4, longest axis) (fdm.grid.Grid.coeffs)."""
    bands = np.zeros((g.dim, 4, max(g.n.values())), dtype=g.dtype)
    for c, a in zip(bands, [a for a in "xyz" if a in g.axes]):
        N = g.n[a]
        c[0, :N], c[1, :N] = g.coeffs[a]["int"]
        c[2, :N - 1], c[3, :N - 1] = g.coeffs[a]["half"]
    return bands


class BlockedStepper:
    """Uniform 2D bodies without CPML, surface loads or cracks: cache tiles advanced T steps."""

    def __init__(self, run: FDMRun):
        g, r, dt = run.grid, run.real, run.dt
        Nx, Nz = g.n["x"], g.n["z"]
        bands = stencil_bands(g)
        self.cx, self.cz = bands[0, :, :Nx].copy(), bands[1, :, :Nz].copy()
        self.rp = np.array([r(dt / run.rho) * r(1.0 / run.h), run.c1, run.c2, dt * run.lam, dt * run.mu,
                            1.0 / run.h, dt], dtype=g.dtype)
        self.fp = np.array([run.h, dt])
        assert run.edge_rules.edges == [("x", 0), ("x", 1), ("z", 0), ("z", 1)]  # the stepper's edge slots
        comp = {"vx": 0, "vz": 1}
        self.fcomp = np.array([comp[name] for name, *_ in run.forces], dtype=np.int64)
        self.frow = np.array([idx[0] for _, idx, *_ in run.forces], dtype=np.int64)
        self.fcol = np.array([idx[1] for _, idx, *_ in run.forces], dtype=np.int64)
        self.time_block, self.tiles = tiling(Nz, run.S[0].nbytes // g.shape[0] * len(run.S), run.config)

    def advance(self, run: FDMRun, k: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        g, rules = run.grid, run.edge_rules
        args = (modes, vals, rules.layout, rules.plane, self.fcomp, self.frow, self.fcol, famp, self.cx, self.cz,
                self.rp, self.fp, run.order2, G, g.n["z"], g.n["x"])
        has_u = "ux" in run.F
        if self.tiles is None:
            _blocked.advance_whole_2d(run.S, has_u, k, *args)
        else:
            _blocked.advance_tiles_2d(run.S, has_u, k, self.time_block, self.tiles, run.config.order // 2, *args)


class TwoPassStepper:
    """The two-pass step in numba, k steps per call: CPML, layered 2D bodies, 3D."""
    time_block, tiles = 1, None

    def __init__(self, run: FDMRun):
        g, r, dt, rules = run.grid, run.real, run.dt, run.edge_rules
        index = {name: i for i, name in enumerate(run.F)}
        self.fidx = np.array([index.get(name, -1) for name in _sweeps.ROLES], dtype=np.int64)
        self.perms = np.array([edge_axes(run.dim, a)[0] for a, _ in rules.edges], dtype=np.int64)
        self.lines = np.array(rules.lines, dtype=np.int64)
        self.body = np.array(rules.body_lines, dtype=np.int64)
        longest = max(c.shape[1] for pair in rules.coeffs for c in pair)
        self.cjk = np.zeros((len(rules.edges), 2, 2, longest), dtype=g.dtype)
        for e, pair in enumerate(rules.coeffs):
            for t, c in enumerate(pair):
                self.cjk[e, t, :, :c.shape[1]] = c
        self.coef = stencil_bands(g)
        names = ("bx", "bz", "lam", "mu_n", "mu_s")
        self.media = (tuple(run.coef[k] for k in names) if run.layered
                      else tuple(np.zeros((1, 1), dtype=g.dtype) for _ in names))
        dl, dm = (0.0, 0.0) if run.layered else (dt * run.lam, dt * run.mu)
        self.real = np.array([r(dt / run.rho), r(dl), r(dm), r(dl + 2 * dm), r(run.c1), r(run.c2), r(1.0 / run.h),
                              r(dt)], dtype=g.dtype)
        self.pml = (run.pml.pack(index) if run.pml is not None else
                    (np.zeros((0, _sweeps.PML_COLUMNS), np.int64), np.zeros((4, 0), g.dtype), np.zeros(0, g.dtype),
                     np.zeros((0, 2), np.int64)))
        self.fp = np.array([run.h, dt])
        self.fflat = np.array([index[name] * math.prod(g.shape) + np.ravel_multi_index(idx, g.shape)
                               for name, idx, *_ in run.forces], dtype=np.int64)

    def advance(self, run: FDMRun, k: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        rules = run.edge_rules
        args = (run.S, k, self.fidx, modes, vals, rules.layout, rules.plane, self.perms, self.lines, self.body,
                self.cjk, famp, self.fflat, *self.pml, self.coef)
        if run.dim == 2:
            _sweeps.advance_sweeps_2d(*args, self.media, run.layered, self.real, self.fp, run.order2, G)
        else:
            _sweeps.advance_sweeps_3d(*args, self.real, self.fp, run.order2, G)


class WavefrontStepper(TwoPassStepper):
    """Uniform 3D bodies without CPML, surface loads or cracks: T steps per sweep through the planes."""

    def __init__(self, run: FDMRun):
        super().__init__(run)
        g = run.grid
        self.axes = np.array(["xyz".index(a) for a, _ in run.edge_rules.edges], dtype=np.int64)
        # per force: velocity component, data plane, row, column
        at = [("xyz".index(name[1]), *(i - G for i in idx)) for name, idx, *_ in run.forces]
        self.force_at = tuple(np.array(c, dtype=np.int64).reshape(-1) for c in (zip(*at) if at else [(), (), (), ()]))
        no_field = np.zeros((0, 0, 0), dtype=g.dtype)  # u where no displacement is kept
        self.fields = tuple(run.F.get(name, no_field) for name in _sweeps.ROLES)
        # as many steps per sweep as keep the planes between the wavefront's ends in cache
        planes = lambda T: _wavefront.LAG * (2 * T - 1) + 5
        plane_bytes = run.S[:, 0].nbytes
        self.time_block = max([1] + [T for T in range(1, run.config.time_block + 1)
                                     if planes(T) * plane_bytes <= WAVEFRONT_CACHE_BYTES])

    def advance(self, run: FDMRun, k: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        rules = run.edge_rules
        _wavefront.advance_wavefront_3d(run.S, *self.fields, k, self.time_block, nb.get_num_threads(), modes, vals,
                                        rules.layout, rules.plane, self.perms, self.lines, self.body, self.cjk,
                                        self.axes, famp, *self.force_at, self.coef, self.real, self.fp, run.order2, G)
