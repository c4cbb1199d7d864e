"""The FDM's time loops, registered by name, each taking many steps per call, and the constant
arguments each packs once per run: the temporally blocked 2D stepper (fdm/_blocked.py), the 3D
wavefront (fdm/_wavefront.py) and the two-pass loop (fdm/_sweeps.py) that takes every scene.
A stepper is built on a `fdm.model.Model`; `applies(model, config)` says whether it can step it,
and `advance(model, k, n0)` takes k steps from step n0. `choose` picks the first registered
stepper that applies (the registry's order is the order of preference); the tests run every
registered stepper against the numpy reference step (tests/fdm/test_steppers.py)."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from mpsfdm.shared.machine import caches
from mpsfdm.shared.registry import registrar

from . import _blocked, _edges, _sweeps, _wavefront
from ._cracks import META_COLUMNS
from .conditions import edge_conditions
from .config import FDMConfig
from .edges import as_4d, edge_axes
from .grid import G, Grid
from .loads import force_increments, load_slots, load_tractions
from .model import Model

# the share of the shared last-level cache (read from the machine, mpsfdm.shared.machine) that the 3D
# wavefront's planes may fill; the rest holds the coefficient tables, the edge rules' rows and the OS's
WAVEFRONT_CACHE_SHARE = 0.75


# the 2D blocked stepper's tile, in L2 caches of one core (read from the machine); 2 reproduces the
# fixed 1 MiB of earlier rounds on a 512 KiB-L2 core, and was not re-tuned
TILE_L2_MULTIPLE = 2


def tile_budget(config: FDMConfig) -> int:
    """Bytes of rows per tile of the blocked stepper: config.tile_bytes, or TILE_L2_MULTIPLE L2 caches."""
    return config.tile_bytes or TILE_L2_MULTIPLE * caches().l2


def wavefront_time_block(plane_bytes: int, cache_bytes: float, most: int) -> int:
    """Steps per sweep T (1 ... most) of the 3D wavefront: the largest whose planes between the
    wavefront's ends, LAG (2T - 1) + 5 of them, fit in `cache_bytes`; 1 when none does."""
    planes = lambda T: _wavefront.LAG * (2 * T - 1) + 5
    return max([1] + [T for T in range(1, most + 1) if planes(T) * plane_bytes <= cache_bytes])


def tiling(Nz: int, row_bytes: int, config: FDMConfig) -> tuple[int, np.ndarray | None]:
    """(steps per block T, tile seams) for the blocked stepper; seams None: one tile, one thread.

    A tile holds at most about tile_budget(config) bytes of rows; it must outlast 2T half-steps of shrinking by
    L = order/2 rows per side with the seam trapezoids disjoint: inner tiles >= (4T + 3) L rows,
    edge tiles >= (2T + 2) L + G + 2 (the z edges' images reach G rows in)."""
    T, L = max(1, config.time_block), config.order // 2
    shortest = max((4 * T + 3) * L, (2 * T + 2) * L + G + 2)
    # as many tiles as the cache budget asks, and at least two per thread where they fit
    n_tiles = max(Nz // max(shortest, tile_budget(config) // row_bytes), min(Nz // shortest, 2 * nb.get_num_threads()))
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


STEPPERS: dict[str, type["Stepper"]] = {}


register = registrar(STEPPERS)


def choose(model: Model, config: FDMConfig) -> "Stepper":
    """The first registered stepper that applies to the model."""
    return next(cls for cls in STEPPERS.values() if cls.applies(model, config))(model, config)


class Stepper:
    """A numba time loop over a Model: `advance(model, k, n0)` takes steps n0 ... n0+k-1."""

    name = ""
    time_block, tiles = 1, None

    @staticmethod
    def applies(model: Model, config: FDMConfig) -> bool:
        raise NotImplementedError

    def __init__(self, model: Model, config: FDMConfig):
        self.config = config

    def advance(self, model: Model, k: int, n0: int) -> None:
        modes, vals = model.conditions(n0, k)
        famp = force_increments(model.forces, model.cp, model.dt, n0, k, model.grid.dtype)
        self._advance(model, k, n0, modes, vals, famp)

    def _advance(self, model: Model, k: int, n0: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        raise NotImplementedError


@register("blocked")
class BlockedStepper(Stepper):
    """Uniform 2D bodies without CPML, surface loads or cracks: cache tiles advanced T steps."""

    @staticmethod
    def applies(model: Model, config: FDMConfig) -> bool:
        return model.dim == 2 and model.uniform

    def __init__(self, model: Model, config: FDMConfig):
        super().__init__(model, config)
        g, r, dt, med = model.grid, model.real, model.dt, model.medium
        c1, c2 = model.stencil
        Nx, Nz = g.n["x"], g.n["z"]
        bands = stencil_bands(g)
        self.cx, self.cz = bands[0, :, :Nx].copy(), bands[1, :, :Nz].copy()
        self.rp = np.array([r(dt / med.rho) * r(1.0 / model.h), c1, c2, dt * med.lam, dt * med.mu,
                            1.0 / model.h, dt], dtype=g.dtype)
        self.fp = np.array([model.h, dt])
        assert model.edges.edges == [("x", 0), ("x", 1), ("z", 0), ("z", 1)]  # the stepper's edge slots
        comp = {"vx": 0, "vz": 1}
        self.fcomp = np.array([comp[name] for name, *_ in model.forces], dtype=np.int64)
        self.frow = np.array([idx[0] for _, idx, *_ in model.forces], dtype=np.int64)
        self.fcol = np.array([idx[1] for _, idx, *_ in model.forces], dtype=np.int64)
        S = model.fields.S
        self.time_block, self.tiles = tiling(Nz, S[0].nbytes // g.shape[0] * len(S), config)

    def _advance(self, model: Model, k: int, n0: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        g, rules = model.grid, model.edges
        args = (modes, vals, rules.table, rules.plane, self.fcomp, self.frow, self.fcol, famp, self.cx, self.cz,
                self.rp, self.fp, model.order == 2, G, g.n["z"], g.n["x"])
        S, has_u = model.fields.S, model.fields.has_displacement
        if self.tiles is None:
            _blocked.advance_whole_2d(S, has_u, k, *args)
        else:
            _blocked.advance_tiles_2d(S, has_u, k, self.time_block, self.tiles, model.order // 2, *args)


class TwoPassStepper(Stepper):
    """The two-pass step in numba, k steps per call: every scene (CPML, layered 2D bodies, cracks,
    surface loads, 3D)."""

    @staticmethod
    def applies(model: Model, config: FDMConfig) -> bool:
        return True

    def __init__(self, model: Model, config: FDMConfig):
        super().__init__(model, config)
        g, r, dt, rules, med = model.grid, model.real, model.dt, model.edges, model.medium
        c1, c2 = model.stencil
        index = model.fields.index()
        self.fidx = np.array([index.get(name, -1) for name in _sweeps.ROLES], dtype=np.int64)
        self.perms = np.array([edge_axes(model.dim, a)[0] for a, _ in rules.edges], dtype=np.int64)
        self.lines = np.array(rules.lines, dtype=np.int64)
        self.body = np.array(rules.body_lines, dtype=np.int64)
        longest = max(c.shape[1] for pair in rules.coeffs for c in pair)
        self.cjk = np.zeros((len(rules.edges), 2, 2, longest), dtype=g.dtype)
        for e, pair in enumerate(rules.coeffs):
            for t, c in enumerate(pair):
                self.cjk[e, t, :, :c.shape[1]] = c
        self.coef = stencil_bands(g)
        names = ("bx", "bz", "lam", "mu_n", "mu_s")
        self.media = (tuple(med.coef[k] for k in names) if med.layered
                      else tuple(np.zeros((1, 1), dtype=g.dtype) for _ in names))
        dl, dm = (0.0, 0.0) if med.layered else (dt * med.lam, dt * med.mu)
        self.real = np.array([r(dt / med.rho), r(dl), r(dm), r(dl + 2 * dm), r(c1), r(c2), r(1.0 / model.h),
                              r(dt)], dtype=g.dtype)
        self.pml = (model.pml.pack(index) if model.pml is not None else
                    (np.zeros((0, _sweeps.PML_COLUMNS), np.int64), np.zeros((4, 0), g.dtype), np.zeros(0, g.dtype),
                     np.zeros((0, 2), np.int64)))
        self.fp = np.array([model.h, dt])
        self.fflat = np.array([index[name] * math.prod(g.shape) + np.ravel_multi_index(idx, g.shape)
                               for name, idx, *_ in model.forces], dtype=np.int64)
        self.load_slots = load_slots(model.loads)
        cr = model.cracks
        self.cracks = ((cr.pack(index), cr.minus_all, cr.saved_all, cr.scalars(dt)) if cr is not None else
                       (np.zeros((0, len(META_COLUMNS)), np.int64), np.zeros((0, 3, 1), g.dtype), np.zeros((0, 1), g.dtype),
                        np.zeros(6, g.dtype)))

    def impose_loads(self, model: Model) -> None:
        """The surface loads' tractions at t = 0 on the edge planes (rates zero) and the stress images
        they set, as a step with dt = 0 leaves them before the first step."""
        rules, S = model.edges, model.fields.S
        _edges.surface_loads(rules.plane, 0, self.load_slots, load_tractions(model.loads, model.cp, 0.0, 0, 1), 0.0)
        modes, _ = edge_conditions(model.scene, 0.0, 0, 1)
        _sweeps.stress_edges(as_4d(S, model.dim), 0, modes, rules.table, rules.plane, self.perms, self.lines, G)

    def _advance(self, model: Model, k: int, n0: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        rules = model.edges
        T = load_tractions(model.loads, model.cp, model.dt, n0, k)
        args = (model.fields.S, k, self.fidx, modes, vals, rules.table, rules.plane, self.perms, self.lines, self.body,
                self.cjk, famp, self.fflat, *self.pml, self.coef, self.load_slots, T)
        if model.dim == 2:
            _sweeps.advance_sweeps_2d(*args, *self.cracks, self.media, model.medium.layered, self.real, self.fp,
                                      model.order == 2, G)
        else:
            _sweeps.advance_sweeps_3d(*args, self.real, self.fp, model.order == 2, G)


@register("wavefront")
class WavefrontStepper(TwoPassStepper):
    """Uniform 3D bodies without CPML, surface loads or cracks: T steps per sweep through the planes."""

    @staticmethod
    def applies(model: Model, config: FDMConfig) -> bool:
        g = model.grid
        return model.dim == 3 and model.uniform and g.n["z"] >= 6 and g.n["y"] >= 3 * nb.get_num_threads()

    def __init__(self, model: Model, config: FDMConfig):
        super().__init__(model, config)
        g, F = model.grid, model.fields.F
        self.axes = np.array(["xyz".index(a) for a, _ in model.edges.edges], dtype=np.int64)
        # per force: velocity component, data plane, row, column
        at = [("xyz".index(name[1]), *(i - G for i in idx)) for name, idx, *_ in model.forces]
        self.force_at = tuple(np.array(c, dtype=np.int64).reshape(-1) for c in (zip(*at) if at else [(), (), (), ()]))
        no_field = np.zeros((0, 0, 0), dtype=g.dtype)  # u where no displacement is kept
        self.fields = tuple(F.get(name, no_field) for name in _sweeps.ROLES)
        # as many steps per sweep as keep the planes between the wavefront's ends in this machine's cache
        self.cache_bytes = WAVEFRONT_CACHE_SHARE * caches().l3
        self.time_block = wavefront_time_block(model.fields.S[:, 0].nbytes, self.cache_bytes, config.time_block)

    def _advance(self, model: Model, k: int, n0: int, modes: np.ndarray, vals: np.ndarray, famp: np.ndarray) -> None:
        rules = model.edges
        _wavefront.advance_wavefront_3d(model.fields.S, *self.fields, k, self.time_block, nb.get_num_threads(), modes,
                                        vals, rules.table, rules.plane, self.perms, self.lines, self.body, self.cjk,
                                        self.axes, famp, *self.force_at, self.coef, self.real, self.fp,
                                        model.order == 2, G)


register("two-pass")(TwoPassStepper)  # last: the loop that takes every scene
