"""One FDM run's state and stepping: the padded staggered grid, its fields and coefficients, the
CPML, and `advance(k)` through the temporally blocked stepper or the two-pass sweeps."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from mpsfdm.shared.lattice import lattice_interpolator, node_counts
from mpsfdm.shared.timeloop import check_work, output_bytes
from scene import EDGES, Scene, SceneError

from . import _blocked, _kernels, _reference, _sweeps, _wavefront
from .conditions import edge_conditions, source_frequency
from .config import STENCILS, FDMConfig, time_step
from .cracks import CrackFaces
from .edges import EdgeRules, edge_axes
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, Grid, layered_coefficients
from .loads import force_terms, surface_loads
from .pml import CPML, as_3d

BLOCK_ORDER = ("vx", "vz", "sxx", "szz", "sxz", "ux", "uz")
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


def work_bytes(scene: Scene, config: FDMConfig, n: dict, absorbing: list, displacement: bool, dt: float) -> float:
    """Memory a run will allocate [bytes]: the padded fields, the CPML memory variables on their
    strips (two per field, an upper bound), layered coefficients, and the outputs."""
    points = math.prod(n[a] + 2 * G for a in n)
    fields = (5 if scene.dim == 2 else 9) + (scene.dim if displacement else 0)
    strips = sum(config.pml_width * points / (n[a] + 2 * G) for a, _ in absorbing)
    itemsize = np.dtype(config.dtype).itemsize
    body = math.prod(n.values())
    return (itemsize * (fields * points + 2 * fields * strips + 5 * points * bool(scene.layers))
            + output_bytes(scene, dt, body, math.ceil(scene.duration / dt)))


class FDMRun:
    """State of one FDM run: grid, fields, coefficients; `advance(k)` takes k steps in one call of
    the blocked stepper (uniform 2D bodies without CPML) or of `step`, the two-pass sweeps."""

    def __init__(self, scene: Scene, config: FDMConfig, backend: str = "numba", displacement: bool = True):
        """displacement: keep u (needed for displacement snapshots and receiver traces); without it
        only v and sigma are stored and stepped."""
        self.scene, self.config = scene, config
        self.dim = scene.dim
        self.h = config.spacing
        self.dt = time_step(scene, config)
        mat = scene.material
        self.lam, self.mu, self.rho = mat.lam(self.dim), mat.mu, mat.rho
        mirror, absorbing = {}, []
        for name, b in scene.edges():
            axis, side = EDGES[name]
            mirror[(axis, side)] = b.kind == "symmetry"
            if b.kind == "absorbing":
                absorbing.append((axis, side))
        self.body_n = node_counts(scene, self.h)  # the MPS lattice's points too
        # the grid is the body plus config.pml_width cells beyond every absorbing edge;
        # origin[a] is the array node (before ghosts) of the body's first node
        self.origin = {a: config.pml_width * ((a, 0) in absorbing) for a in self.body_n}
        n = {a: self.body_n[a] + config.pml_width * (((a, 0) in absorbing) + ((a, 1) in absorbing))
             for a in self.body_n}
        dtype = np.dtype(config.dtype)
        check_work("fdm", work_bytes(scene, config, n, absorbing, displacement, self.dt),
                   math.ceil(scene.duration / self.dt), config.force)
        self.real = dtype.type  # scalars passed to the kernels in the fields' precision
        self.grid = Grid(self.dim, n, self.h, config.order, mirror, dtype)
        names = [name for name in self.grid.stagger if displacement or not name.startswith("u")]
        if self.dim == 2:  # one block, in the order the blocked stepper indexes it (fdm/_blocked.py)
            names = [n for n in BLOCK_ORDER if n in names]
        self.S = np.zeros((len(names),) + self.grid.shape, dtype=dtype)
        self.F = dict(zip(names, self.S))
        self.kern = _kernels if backend == "numba" else _reference
        self.c1, self.c2 = STENCILS[config.order]
        self.order2 = config.order == 2
        self.layered = bool(scene.layers)
        if self.layered:
            if self.dim != 2:
                raise SceneError("layers", "layered media are 2D only in the FDM", "use a 2D scene or drop the layers")
            if absorbing:
                raise SceneError("layers", "layered media with absorbing edges are not supported",
                                 "use free, fixed, driven or symmetry edges with layers")
            self.coef = layered_coefficients(scene, self.grid, dtype)
            self.lam, self.mu = self.coef["lam"], self.coef["mu_n"]  # the traction ghosts use them pointwise
        self.edge_rules = EdgeRules(scene, self.grid, self.S, names, self.lam, self.mu)
        self.cracks = (CrackFaces(scene, self.grid, self.F, self.origin, self.body_n, self.lam, self.mu, self.rho)
                       if scene.cracks else None)
        self.pml = None
        if absorbing:
            self.pml = CPML(self.grid, self.origin, self.body_n, absorbing, config.pml_width, mat.cp(self.dim),
                            source_frequency(scene), self.dt, config.pml_reflection, dtype, (self.c1, self.c2))
        self.n = 0
        self._init_plane_waves()
        self._forces, self.loads = force_terms(self)
        # uniform 2D bodies without CPML, surface loads or cracks take the temporally blocked stepper
        self.blocked = (self.dim == 2 and not self.layered and self.pml is None and not self.loads
                        and self.cracks is None and backend == "numba")
        # every other scene without cracks or surface loads steps in numba too (fdm/_sweeps.py)
        self.sweeps = not self.blocked and not self.loads and self.cracks is None and backend == "numba"
        # uniform 3D bodies without CPML take the temporally blocked wavefront (fdm/_wavefront.py)
        self.wavefront = (self.sweeps and self.dim == 3 and self.pml is None and self.grid.n["z"] >= 6
                          and self.grid.n["y"] >= 3 * nb.get_num_threads())
        if self.blocked:
            self._init_blocked()
        elif self.sweeps:
            self._init_sweeps()

    # ---- set-up --------------------------------------------------------------------------------
    def coords(self, name: str | None = None) -> dict[str, np.ndarray]:
        """Node coordinates per axis; with `name`, that field's own (possibly staggered) points."""
        out = {}
        for a in self.grid.axes:
            shift = 0.5 if name is not None and a in self.grid.stagger[name] else 0.0
            out[a] = (np.arange(-G, self.grid.n[a] + G) - self.origin[a] + shift) * self.h
        return out

    def _mesh(self, name):
        c = self.coords(name)
        return dict(zip(self.grid.axes, np.meshgrid(*(c[a] for a in self.grid.axes), indexing="ij")))

    def _init_plane_waves(self):
        """Exact leapfrog start: u^0, sigma^0 at t = 0 and v^{-1/2} at t = -dt/2."""
        mat = self.scene.material
        for pw in self.scene.plane_waves:
            c = pw.speed(mat, self.dim)
            f = lambda x, t: pw.profile(x, t, mat, self.dim)[0]
            df = lambda x, t: pw.profile(x, t, mat, self.dim)[1]
            comp = pw.component
            if DISPLACEMENT_NAME[comp] in self.F:
                self.F[DISPLACEMENT_NAME[comp]] += f(self._mesh(DISPLACEMENT_NAME[comp])["x"], 0.0)
            self.F[VELOCITY_NAME[comp]] -= c * df(self._mesh(VELOCITY_NAME[comp])["x"], -0.5 * self.dt)
            if comp == "x":
                self.F["sxx"] += (self.lam + 2 * self.mu) * df(self._mesh("sxx")["x"], 0.0)
                for a in self.grid.axes:
                    if a != "x":
                        self.F["s" + a + a] += self.lam * df(self._mesh("s" + a + a)["x"], 0.0)
            else:
                s = "s" + "".join(sorted(("x", comp), key="xyz".index))
                self.F[s] += self.mu * df(self._mesh(s)["x"], 0.0)

    def _init_blocked(self):
        """Constant arguments of the blocked stepper and its tiling (fdm/_blocked.py)."""
        g, r, dt = self.grid, self.real, self.dt
        C = g.coeffs
        Nx, Nz = g.n["x"], g.n["z"]
        self._cx = np.zeros((4, Nx), dtype=g.dtype)
        self._cz = np.zeros((4, Nz), dtype=g.dtype)
        for c, a, N in ((self._cx, "x", Nx), (self._cz, "z", Nz)):
            c[0], c[1] = C[a]["int"]
            c[2, :N - 1], c[3, :N - 1] = C[a]["half"]
        self._rp = np.array([r(dt / self.rho) * r(1.0 / self.h), self.c1, self.c2, dt * self.lam, dt * self.mu,
                             1.0 / self.h, dt], dtype=g.dtype)
        self._fp = np.array([self.h, dt])
        assert self.edge_rules.edges == [("x", 0), ("x", 1), ("z", 0), ("z", 1)]  # the stepper's edge slots
        comp = {"vx": 0, "vz": 1}
        self._fcomp = np.array([comp[name] for name, *_ in self._forces], dtype=np.int64)
        self._frow = np.array([idx[0] for _, idx, *_ in self._forces], dtype=np.int64)
        self._fcol = np.array([idx[1] for _, idx, *_ in self._forces], dtype=np.int64)
        self.time_block, self.tiles = tiling(Nz, self.S[0].nbytes // g.shape[0] * len(self.S), self.config)

    def _init_sweeps(self):
        """Constant arguments of the two-pass loop in numba (fdm/_sweeps.py)."""
        g, r, dt, rules = self.grid, self.real, self.dt, self.edge_rules
        index = {name: i for i, name in enumerate(self.F)}
        self._fidx = np.array([index.get(name, -1) for name in _sweeps.ROLES], dtype=np.int64)
        self._perms = np.array([edge_axes(self.dim, a)[0] for a, _ in rules.edges], dtype=np.int64)
        self._lines = np.array(rules.lines, dtype=np.int64)
        self._body = np.array(rules.body_lines, dtype=np.int64)
        longest = max(c.shape[1] for pair in rules.coeffs for c in pair)
        self._cjk = np.zeros((len(rules.edges), 2, 2, longest), dtype=g.dtype)
        for e, pair in enumerate(rules.coeffs):
            for t, c in enumerate(pair):
                self._cjk[e, t, :, :c.shape[1]] = c
        C = g.coeffs
        self._coef = np.zeros((self.dim, 4, max(g.n.values())), dtype=g.dtype)
        for c, a in zip(self._coef, [a for a in "xyz" if a in g.axes]):
            N = g.n[a]
            c[0, :N], c[1, :N] = C[a]["int"]
            c[2, :N - 1], c[3, :N - 1] = C[a]["half"]
        names = ("bx", "bz", "lam", "mu_n", "mu_s")
        self._media = (tuple(self.coef[k] for k in names) if self.layered
                       else tuple(np.zeros((1, 1), dtype=g.dtype) for _ in names))
        dl, dm = (0.0, 0.0) if self.layered else (dt * self.lam, dt * self.mu)
        self._real = np.array([r(dt / self.rho), r(dl), r(dm), r(dl + 2 * dm), r(self.c1), r(self.c2), r(1.0 / self.h),
                               r(dt)], dtype=g.dtype)
        self._pml = (self.pml.pack(index) if self.pml is not None else
                     (np.zeros((0, _sweeps.PML_COLUMNS), np.int64), np.zeros((4, 0), g.dtype), np.zeros(0, g.dtype),
                      np.zeros((0, 2), np.int64)))
        self._fp = np.array([self.h, dt])
        self._fflat = np.array([index[name] * math.prod(g.shape) + np.ravel_multi_index(idx, g.shape) for name, idx, *_ in self._forces],
                               dtype=np.int64)

        if self.wavefront:
            self._axes = np.array(["xyz".index(a) for a, _ in rules.edges], dtype=np.int64)
            # per force: velocity component, data plane, row, column
            self._force_at = tuple(np.array(c, dtype=np.int64).reshape(-1) for c in zip(
                *[("xyz".index(name[1]), *(i - G for i in idx)) for name, idx, *_ in self._forces])) \
                if self._forces else tuple(np.zeros(0, np.int64) for _ in range(4))
            no_field = np.zeros((0, 0, 0), dtype=g.dtype)  # u where no displacement is kept
            self._fields = tuple(self.F.get(name, no_field) for name in _sweeps.ROLES)
            # as many steps per sweep as keep the planes between the wavefront's ends in cache
            planes = lambda T: _wavefront.LAG * (2 * T - 1) + 5
            plane_bytes = self.S[:, 0].nbytes
            self.time_block = max([1] + [T for T in range(1, self.config.time_block + 1)
                                         if planes(T) * plane_bytes <= WAVEFRONT_CACHE_BYTES])

    @property
    def stepper(self) -> str:
        """Which time loop `advance` runs: "blocked" (2D, fdm/_blocked.py), "wavefront" (3D,
        fdm/_wavefront.py), "two-pass" (fdm/_sweeps.py) or "per step" (Python calls `step`)."""
        return ("blocked" if self.blocked else "wavefront" if self.wavefront else "two-pass" if self.sweeps
                else "per step")

    def use_two_pass(self) -> None:
        """Step with the two-pass loop in numba instead of a temporally blocked stepper (benchmarks
        and tests compare the two)."""
        if self.blocked or self.wavefront:
            self.blocked = self.wavefront = False
            self.sweeps = True
            self._init_sweeps()

    def _force_increments(self, k: int) -> np.ndarray:
        """Per step n ... n+k-1 and point force, the velocity increment dt f(t^n) / (rho h^d), in the
        fields' precision."""
        times = (self.n + np.arange(k)) * self.dt
        famp = np.zeros((k, len(self._forces)))
        for f, (_, _, scale, wav) in enumerate(self._forces):
            famp[:, f] = self.dt * scale * wav.evaluate(times, self.scene.material.cp(self.dim))[0]
        return famp.astype(self.grid.dtype)

    def _edge_codes(self, n0: int, k: int):
        """edge_conditions of steps n0 ... n0+k-1, the offsets in the fields' precision."""
        modes, vals = edge_conditions(self.scene, self.dt, n0, k)
        return modes, vals.astype(self.grid.dtype)

    def advance(self, k: int) -> None:
        """k steps in one call of the blocked stepper (or k calls of `step` where it does not apply)."""
        if not (self.blocked or self.sweeps):
            for _ in range(k):
                self.step()
            return
        modes, vals = self._edge_codes(self.n, k)
        famp = self._force_increments(k)
        g = self.grid
        rules = self.edge_rules
        if self.wavefront:
            _wavefront.advance_wavefront_3d(self.S, *self._fields, k, self.time_block,
                                            nb.get_num_threads(), modes, vals, rules.layout, rules.plane, self._perms,
                                            self._lines, self._body, self._cjk, self._axes, famp, *self._force_at,
                                            self._coef, self._real, self._fp, self.order2, G)
            self.n += k
            return
        if self.sweeps:
            args = (self.S, k, self._fidx, modes, vals, rules.layout, rules.plane, self._perms, self._lines, self._body,
                    self._cjk, famp, self._fflat, *self._pml, self._coef)
            if self.dim == 2:
                _sweeps.advance_sweeps_2d(*args, self._media, self.layered, self._real, self._fp, self.order2, G)
            else:
                _sweeps.advance_sweeps_3d(*args, self._real, self._fp, self.order2, G)
            self.n += k
            return
        args = (modes, vals, rules.layout, rules.plane, self._fcomp, self._frow, self._fcol, famp, self._cx, self._cz,
                self._rp, self._fp, self.order2, G, g.n["z"], g.n["x"])
        has_u = "ux" in self.F
        if self.tiles is None:
            _blocked.advance_whole_2d(self.S, has_u, k, *args)
        else:
            _blocked.advance_tiles_2d(self.S, has_u, k, self.time_block, self.tiles, self.config.order // 2, *args)
        self.n += k

    # ---- time stepping ------------------------------------------------------------------------
    def step(self) -> None:
        """One leapfrog step n -> n+1: velocities to n+1/2, displacements and stresses to n+1."""
        F, g, dt, k, r = self.F, self.grid, self.dt, self.kern, self.real
        inv_h = 1.0 / self.h
        if self.layered:
            k.velocity_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], self.coef["bx"], self.coef["bz"], r(dt),
                              r(inv_h), r(self.c1), r(self.c2), G, g.n["z"], g.n["x"])
        elif self.dim == 2:
            k.velocity_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], r(dt / self.rho), r(inv_h), r(self.c1),
                          r(self.c2), G, g.n["z"], g.n["x"], self.order2)
        else:
            k.velocity_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                          r(dt / self.rho), r(inv_h), r(self.c1), r(self.c2), G, g.n["z"], g.n["y"], g.n["x"], self.order2)
        for name, idx, scale, wav in self._forces:
            val, _ = wav.evaluate(self.n * dt, self.scene.material.cp(self.dim))
            F[name][idx] += dt * scale * float(val)
        dl, dm = (0.0, 0.0) if self.layered else (dt * self.lam, dt * self.mu)
        if self.pml is not None:
            scales = {"bdt": dt / self.rho, "dt_lam": dl, "dt_mu": dm, "dt_l2m": dl + 2 * dm}
            self.pml.apply("velocity", F, scales, inv_h, k)
        if self.cracks is not None:
            self.cracks.velocity(dt)
        if "ux" in F:  # u^{n+1} = u^n + dt v^{n+1/2} on the valid points (ghosts follow the boundary images)
            for a in g.axes:
                v, u = F[VELOCITY_NAME[a]], F[DISPLACEMENT_NAME[a]]
                counts = [g.n[b] - (1 if b == a else 0) for b in g.axes]
                if self.dim == 2:
                    k.integrate(as_3d(u), as_3d(v), r(dt), G, counts[0], 0, 1, G, counts[1])
                else:
                    k.integrate(u, v, r(dt), G, counts[0], G, counts[1], G, counts[2])
        modes, vals = (c[0] for c in self._edge_codes(self.n, 1))
        if self.loads:
            surface_loads(self)
        if self.kern is _reference:
            edges = _reference.edge_states(g, self.edge_rules.edges, modes, vals, self.edge_rules.plane)
            _reference.velocity_bc(g, F, edges, self.lam, self.mu, dt)
        else:
            self.edge_rules.velocity(modes, vals, dt)
        if self.cracks is not None:
            self.cracks.end_ghosts(modes, vals, dt)
            self.cracks.save()
        C = g.coeffs
        dl, dm, inv_h = r(dl), r(dm), r(inv_h)
        if self.layered:
            k.stress_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], self.coef["lam"], self.coef["mu_n"],
                            self.coef["mu_s"], r(dt), inv_h, *C["x"]["int"], *C["z"]["int"], *C["x"]["half"],
                            *C["z"]["half"], G, g.n["z"], g.n["x"])
        elif self.dim == 2:
            k.stress_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], dl, dm, inv_h,
                        *C["x"]["int"], *C["z"]["int"], *C["x"]["half"], *C["z"]["half"], G, g.n["z"], g.n["x"], self.order2)
        else:
            k.stress_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                        dl, dm, inv_h, *C["x"]["int"], *C["y"]["int"], *C["z"]["int"],
                        *C["x"]["half"], *C["y"]["half"], *C["z"]["half"], G, g.n["z"], g.n["y"], g.n["x"], self.order2)
        if self.pml is not None:
            self.pml.apply("stress", F, scales, inv_h, k)
        if self.cracks is not None:
            self.cracks.stress(modes, dt)
        if self.kern is _reference:
            _reference.stress_bc(g, F, edges)
        else:
            self.edge_rules.stress(modes)
        self.n += 1

    def warm_up(self) -> None:
        """Compile (or load) the kernels on the real arrays with dt = 0, which changes nothing."""
        if self.blocked or self.sweeps:  # zero steps: compiles (or loads) the stepper, touches nothing
            saved = self.n
            self.advance(0)
            self.n = saved
            return
        saved = self.dt, self.n
        self.dt = 0.0
        self.step()  # the boundary images it applies are re-applied by the first real step
        self.dt, self.n = saved

    # ---- diagnostics --------------------------------------------------------------------------
    def node_field(self, name: str) -> np.ndarray:
        """A field on the body's nodes (the CPML cells cropped off)."""
        full = self.grid.node_values(self.F[name], name)
        if self.cracks is not None:
            full = self.cracks.node_mean(name, full, self.origin)
        return full[tuple(slice(self.origin[a], self.origin[a] + self.body_n[a]) for a in self.grid.axes)]

    def receiver_operator(self, points: list[tuple[float, ...]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(flat indices, weights) so that sum(w * field.ravel()[idx], axis=1) interpolates node
        values (multilinear in the reference coordinates, mpsfdm.shared.lattice.lattice_interpolator) at
        the receivers, per displacement; a staggered field's node value is the mean of its two
        neighbours along the staggered axis."""
        g = self.grid
        idx, w = lattice_interpolator(points, self.h, self.body_n, g.axes)
        nodes = [i + G + self.origin[a] for i, a in zip(np.unravel_index(idx, tuple(self.body_n[a] for a in g.axes)), g.axes)]
        ops = {}
        for a in g.axes:
            name = DISPLACEMENT_NAME[a]
            members = [nodes]
            if a in g.stagger[name]:
                other = list(nodes)
                other[g.axis_index[a]] = nodes[g.axis_index[a]] - 1
                members = [nodes, other]
            flat = np.stack([np.ravel_multi_index(m, g.shape) for m in members], axis=2).reshape(len(points), -1)
            ops[name] = (flat, np.repeat(w / len(members), len(members), axis=1))
        return ops
