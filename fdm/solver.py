"""The FDM time loop: scene -> staggered grid -> kernels -> shared-schema Dataset."""
from __future__ import annotations

import json
import math
from dataclasses import asdict

import numba as nb
import numpy as np

from mpsfdm.lattice import lattice_interpolator, node_counts, node_curl, receiver_block
from mpsfdm.schema import build_dataset
from mpsfdm.timeloop import Schedule, check_work, drive, output_bytes
from scene import EDGES, Scene, SceneError, to_json

from . import _blocked, _kernels, _reference
from ._blocked import MIRROR, TRACTION
from ._blocked import VELOCITY as VELOCITY_BC
from .config import STENCILS, FDMConfig, stable_dt, time_step
from .grid import DISPLACEMENT, VELOCITY, EdgeState, G, Grid
from .pml import CPML, as_3d

BLOCK_ORDER = ("vx", "vz", "sxx", "szz", "sxz", "ux", "uz")


def tiling(Nz: int, row_bytes: int, config: FDMConfig):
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


CONDITION_CODES = {"free": (TRACTION, TRACTION), "fixed": (VELOCITY_BC, VELOCITY_BC), "symmetry": (MIRROR, MIRROR),
                   "absorbing": (VELOCITY_BC, VELOCITY_BC)}  # absorbing: the CPML closed by a rigid outer plane
CONDITION_NAMES = {TRACTION: "traction", VELOCITY_BC: "velocity", MIRROR: "mirror"}


def edge_conditions(scene: Scene, dt: float, n0: int, k: int):
    """Per step n0 ... n0+k-1 and edge of scene.edges(): the (normal, tangential) condition codes
    [k, edges, 2] and the offsets (2 vn, 2 un, vt, ut) [k, edges, 4], vn and vt at t^{n+1/2}, un and
    ut at t^{n+1}; a driven edge with after = "free" turns traction-free once its wavelet has ended."""
    steps = np.arange(n0, n0 + k)
    t_v, t_u = (steps + 0.5) * dt, (steps + 1.0) * dt
    cp = scene.material.cp(scene.dim)
    edges = scene.edges()
    modes = np.zeros((k, len(edges), 2), dtype=np.int64)
    vals = np.zeros((k, len(edges), 4))
    for e, (_, b) in enumerate(edges):
        if b.kind != "driven":
            modes[:, e] = CONDITION_CODES[b.kind]
            continue
        other = TRACTION if b.others == "free" else VELOCITY_BC
        u, _ = b.wavelet.evaluate(t_u, cp)
        _, v = b.wavelet.evaluate(t_v, cp)
        if b.direction == "normal":
            modes[:, e] = (VELOCITY_BC, other)
            vals[:, e, 0], vals[:, e, 1] = 2.0 * v, 2.0 * u
        else:
            modes[:, e] = (other, VELOCITY_BC)
            vals[:, e, 2], vals[:, e, 3] = v, u
        if b.after == "free":
            released = t_v > b.wavelet.end_time(cp)
            modes[released, e] = (TRACTION, TRACTION)
            vals[released, e] = 0.0
    return modes, vals


def _edge_states(scene: Scene, grid: Grid, dt: float, n: int) -> list[EdgeState]:
    """The conditions of step n as the two-pass step's EdgeStates (see edge_conditions)."""
    modes, vals = edge_conditions(scene, dt, n, 1)
    states = []
    for e, (name, _) in enumerate(scene.edges()):
        axis, side = EDGES[name]
        (vn2, un2, vt, ut), (normal, tangential) = vals[0, e], modes[0, e]
        states.append(EdgeState(axis, side, CONDITION_NAMES[normal], CONDITION_NAMES[tangential],
                                tuple(a for a in grid.axes if a != axis), vn=vn2 / 2, un=un2 / 2, vt=vt, ut=ut,
                                drive_axis="z" if axis != "z" else "x"))
    return states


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


def source_frequency(scene: Scene) -> float:
    """Dominant frequency of the scene's sources [Hz] (the CPML's alpha_max = pi f0)."""
    cp = scene.material.cp(scene.dim)
    wavelets = [f.wavelet for f in scene.forces] + [b.wavelet for _, b in scene.edges() if b.kind == "driven"]
    if wavelets:
        return 1.0 / wavelets[0].resolved_period(cp)
    return cp / (10.0 * min(pw.width for pw in scene.plane_waves)) if scene.plane_waves else 1.0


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
        self.layered = bool(scene.layers)
        if self.layered:
            if self.dim != 2:
                raise SceneError("layers", "layered media are 2D only in the FDM", "use a 2D scene or drop the layers")
            if absorbing:
                raise SceneError("layers", "layered media with absorbing edges are not supported",
                                 "use free, fixed, driven or symmetry edges with layers")
            self._init_layers(dtype)
        self.pml = None
        if absorbing:
            self.pml = CPML(self.grid, self.origin, self.body_n, absorbing, config.pml_width, mat.cp(self.dim),
                            source_frequency(scene), self.dt, config.pml_reflection, dtype, (self.c1, self.c2))
        self.n = 0
        self._init_plane_waves()
        self._forces, self._loads = self._force_terms()
        # uniform 2D bodies without CPML or surface loads take the temporally blocked stepper: many steps per call
        self.blocked = (self.dim == 2 and not self.layered and self.pml is None and not self._loads
                        and backend == "numba")
        if self.blocked:
            self._init_blocked()

    # ---- set-up --------------------------------------------------------------------------------
    def _init_layers(self, dtype):
        """Per-point coefficients of a layered body (Graves 1996): lam, mu at the normal-stress
        nodes, the harmonic mean of the four surrounding nodes' mu at the shear nodes, and the
        buoyancy 1/rho of the arithmetic mean density of the two neighbouring nodes at each velocity
        point. Ghost nodes take the material of the nearest body node."""
        g = self.grid
        L = {"x": self.scene.geometry.Lx, "z": self.scene.geometry.Lz}
        c = {a: np.clip(np.arange(-G, g.n[a] + G) * self.h, 0.0, L[a]) for a in g.axes}
        Z, X = np.meshgrid(c["z"], c["x"], indexing="ij")
        idx = self.scene.material_index({"x": X, "z": Z})
        mats = self.scene.materials()
        lam = np.array([m.lam(2) for m in mats])[idx]
        mu = np.array([m.mu for m in mats])[idx]
        rho = np.array([m.rho for m in mats])[idx]
        nxt = lambda a, ax: np.concatenate([a[1:], a[-1:]], 0) if ax == 0 else np.concatenate([a[:, 1:], a[:, -1:]], 1)
        mu_s = 4.0 / (1 / mu + 1 / nxt(mu, 0) + 1 / nxt(mu, 1) + 1 / nxt(nxt(mu, 0), 1))
        self.coef = {"lam": lam, "mu_n": mu, "mu_s": mu_s, "bx": 2.0 / (rho + nxt(rho, 1)), "bz": 2.0 / (rho + nxt(rho, 0))}
        self.coef = {k: np.ascontiguousarray(v, dtype=dtype) for k, v in self.coef.items()}
        self.lam, self.mu = self.coef["lam"], self.coef["mu_n"]  # the free-surface ghosts use them pointwise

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
            if DISPLACEMENT[comp] in self.F:
                self.F[DISPLACEMENT[comp]] += f(self._mesh(DISPLACEMENT[comp])["x"], 0.0)
            self.F[VELOCITY[comp]] -= c * df(self._mesh(VELOCITY[comp])["x"], -0.5 * self.dt)
            if comp == "x":
                self.F["sxx"] += (self.lam + 2 * self.mu) * df(self._mesh("sxx")["x"], 0.0)
                for a in self.grid.axes:
                    if a != "x":
                        self.F["s" + a + a] += self.lam * df(self._mesh("s" + a + a)["x"], 0.0)
            else:
                s = "s" + "".join(sorted(("x", comp), key="xyz".index))
                self.F[s] += self.mu * df(self._mesh(s)["x"], 0.0)

    def _face_of(self, f, i: int):
        """(axis, side) of the free face a point force lies on, or None for a force inside the body
        (or on a face that is not free, where it stays a body force)."""
        L = {"x": self.scene.geometry.Lx, "z": self.scene.geometry.Lz, "y": self.scene.geometry.Ly}
        pos = {"x": f.x, "z": f.z, "y": f.y}
        kinds = {EDGES[name]: b.kind for name, b in self.scene.edges()}
        faces = [(a, side) for a in self.grid.axes for side in (0, 1)
                 if abs(pos[a] - side * L[a]) <= 1e-9 * L[a] and kinds[(a, side)] == "free"]
        if not faces:
            return None
        if len(faces) > 1:
            raise SceneError(f"forces[{i}]", "a load on an edge or corner where free faces meet is not supported",
                             "move the force along the face, away from the corner")
        axis = faces[0][0]
        comps = {"x": f.fx, "z": f.fz, "y": f.fy}
        if any(comps[a] != 0.0 for a in self.grid.axes if a != axis):
            raise SceneError(f"forces[{i}]", "a load on a free face must be normal to it (tangential surface "
                             "tractions are not modelled)", f"set the force's components other than f{axis} to 0")
        return faces[0]

    def _force_terms(self):
        """Body forces: (field, flat index, scale, wavelet) per point-force component, applied to the
        nearest velocity node as a force density. Surface loads (a point force on a free face):
        (axis, side, plane index, scale, wavelet), the normal traction s_nn = scale * wavelet on the
        face's stress plane (fdm.grid), scale = f_n / h^(d-1)."""
        body, surface = [], []
        for i, f in enumerate(self.scene.forces):
            comps = {"x": f.fx, "z": f.fz, "y": f.fy}
            pos = {"x": f.x, "z": f.z, "y": f.y}
            face = self._face_of(f, i)
            if face is not None:
                axis, side = face
                plane = tuple(int(round(pos[b] / self.h)) + self.origin[b] + G for b in self.grid.axes if b != axis)
                surface.append((axis, side, plane, comps[axis] / self.h ** (self.dim - 1), f.wavelet))
                continue
            for a in self.grid.axes:
                if comps[a] == 0.0:
                    continue
                name = VELOCITY[a]
                idx = []
                for b in self.grid.axes:
                    shift = 0.5 if b in self.grid.stagger[name] else 0.0
                    k = int(round(pos[b] / self.h - shift)) + self.origin[b]
                    k = min(max(k, 0), self.grid.n[b] - 1 - (1 if shift else 0))
                    idx.append(k + G)
                rho = 1.0 / float(self.coef["b" + a][tuple(idx)]) if self.layered else self.rho
                scale = comps[a] / (rho * self.h ** self.dim)
                body.append((name, tuple(idx), scale, f.wavelet))
        return body, surface

    def _surface_loads(self, edges: list[EdgeState]):
        """Attach this step's surface tractions T(t^{n+1}) and rates (T^{n+1} - T^n)/dt to `edges`."""
        cp = self.scene.material.cp(self.dim)
        t = np.array([self.n, self.n + 1]) * self.dt
        for axis, side, plane, scale, wav in self._loads:
            e = next(e for e in edges if (e.axis, e.side) == (axis, side))
            shape = tuple(self.grid.shape[self.grid.axis_index[b]] for b in self.grid.axes if b != axis)
            if e.traction is None:
                e.traction, e.traction_rate = np.zeros(shape), np.zeros(shape)
            now, nxt = scale * wav.evaluate(t, cp)[0]
            e.traction[plane] += nxt
            e.traction_rate[plane] += (nxt - now) / self.dt if self.dt > 0 else 0.0  # dt = 0: warm_up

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
        self._fp = np.array([self.h, self.lam, self.mu, dt])
        comp = {"vx": 0, "vz": 1}
        self._fcomp = np.array([comp[name] for name, *_ in self._forces], dtype=np.int64)
        self._frow = np.array([idx[0] for _, idx, *_ in self._forces], dtype=np.int64)
        self._fcol = np.array([idx[1] for _, idx, *_ in self._forces], dtype=np.int64)
        self.time_block, self.tiles = tiling(Nz, self.S[0].nbytes // g.shape[0] * len(self.S), self.config)

    def _edge_codes(self, n0: int, k: int):
        """edge_conditions of steps n0 ... n0+k-1, the offsets in the fields' precision."""
        modes, vals = edge_conditions(self.scene, self.dt, n0, k)
        return modes, vals.astype(self.grid.dtype)

    def advance(self, k: int):
        """k steps in one call of the blocked stepper (or k calls of `step` where it does not apply)."""
        if not self.blocked:
            for _ in range(k):
                self.step()
            return
        modes, vals = self._edge_codes(self.n, k)
        times = (self.n + np.arange(k)) * self.dt
        famp = np.zeros((k, len(self._forces)))
        for f, (_, _, scale, wav) in enumerate(self._forces):
            famp[:, f] = self.dt * scale * wav.evaluate(times, self.scene.material.cp(self.dim))[0]
        famp = famp.astype(self.grid.dtype)
        g = self.grid
        args = (modes, vals, self._fcomp, self._frow, self._fcol, famp, self._cx, self._cz, self._rp, self._fp,
                G, g.n["z"], g.n["x"])
        has_u = "ux" in self.F
        if self.tiles is None:
            _blocked.advance_whole_2d(self.S, has_u, k, *args)
        else:
            _blocked.advance_tiles_2d(self.S, has_u, k, self.time_block, self.tiles, self.config.order // 2, *args)
        self.n += k

    # ---- time stepping ------------------------------------------------------------------------
    def step(self):
        """One leapfrog step n -> n+1: velocities to n+1/2, displacements and stresses to n+1."""
        F, g, dt, k, r = self.F, self.grid, self.dt, self.kern, self.real
        inv_h = 1.0 / self.h
        if self.layered:
            k.velocity_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], self.coef["bx"], self.coef["bz"], r(dt),
                              r(inv_h), r(self.c1), r(self.c2), G, g.n["z"], g.n["x"])
        elif self.dim == 2:
            k.velocity_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], r(dt / self.rho), r(inv_h), r(self.c1),
                          r(self.c2), G, g.n["z"], g.n["x"])
        else:
            k.velocity_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                          r(dt / self.rho), r(inv_h), r(self.c1), r(self.c2), G, g.n["z"], g.n["y"], g.n["x"])
        for name, idx, scale, wav in self._forces:
            val, _ = wav.evaluate(self.n * dt, self.scene.material.cp(self.dim))
            F[name][idx] += dt * scale * float(val)
        dl, dm = (0.0, 0.0) if self.layered else (dt * self.lam, dt * self.mu)
        if self.pml is not None:
            scales = {"bdt": dt / self.rho, "dt_lam": dl, "dt_mu": dm, "dt_l2m": dl + 2 * dm}
            self.pml.apply("velocity", F, scales, inv_h, k)
        if "ux" in F:  # u^{n+1} = u^n + dt v^{n+1/2} on the valid points (ghosts follow the boundary images)
            for a in g.axes:
                v, u = F[VELOCITY[a]], F[DISPLACEMENT[a]]
                counts = [g.n[b] - (1 if b == a else 0) for b in g.axes]
                if self.dim == 2:
                    k.integrate(as_3d(u), as_3d(v), r(dt), G, counts[0], 0, 1, G, counts[1])
                else:
                    k.integrate(u, v, r(dt), G, counts[0], G, counts[1], G, counts[2])
        edges = _edge_states(self.scene, g, dt, self.n)
        if self._loads:
            self._surface_loads(edges)
        g.velocity_bc(F, edges, self.lam, self.mu, dt)
        C = g.coeffs
        dl, dm, inv_h = r(dl), r(dm), r(inv_h)
        if self.layered:
            k.stress_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], self.coef["lam"], self.coef["mu_n"],
                            self.coef["mu_s"], r(dt), inv_h, *C["x"]["int"], *C["z"]["int"], *C["x"]["half"],
                            *C["z"]["half"], G, g.n["z"], g.n["x"])
        elif self.dim == 2:
            k.stress_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], dl, dm, inv_h,
                        *C["x"]["int"], *C["z"]["int"], *C["x"]["half"], *C["z"]["half"], G, g.n["z"], g.n["x"])
        else:
            k.stress_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                        dl, dm, inv_h, *C["x"]["int"], *C["y"]["int"], *C["z"]["int"],
                        *C["x"]["half"], *C["y"]["half"], *C["z"]["half"], G, g.n["z"], g.n["y"], g.n["x"])
        if self.pml is not None:
            self.pml.apply("stress", F, scales, inv_h, k)
        g.stress_bc(F, edges)
        self.n += 1

    def warm_up(self):
        """Compile (or load) the kernels on the real arrays with dt = 0, which changes nothing."""
        if self.blocked:  # zero steps: compiles (or loads) the stepper, touches nothing
            saved = self.n
            self.advance(0)
            self.n = saved
            return
        saved = self.dt, self.n
        self.dt = 0.0
        self.step()  # the boundary images it applies are re-applied by the first real step
        self.dt, self.n = saved

    # ---- diagnostics --------------------------------------------------------------------------
    def kinetic_energy(self, v_old: dict) -> float:
        """1/2 rho v^{n-1/2} . v^{n+1/2} with trapezoidal weights: with W(sigma^n) the energy that
        the leapfrog scheme conserves [J, per unit thickness in 2D]."""
        g, F = self.grid, self.F
        ke = 0.0
        for a in g.axes:
            name = VELOCITY[a]
            rho = 1.0 / g.valid(self.coef["b" + a], name) if self.layered else self.rho
            ke += 0.5 * float(np.sum(rho * g.quadrature_weights(name) * g.valid(v_old[name], name) * g.valid(F[name], name)))
        return ke

    def strain_energy(self) -> float:
        g, F, lam, mu = self.grid, self.F, self.lam, self.mu
        if self.dim == 2:
            mu_s = mu
            if self.layered:
                lam, mu, mu_s = g.valid(lam, "sxx"), g.valid(mu, "sxx"), g.valid(self.coef["mu_s"], "sxz")
            sxx, szz = g.valid(F["sxx"], "sxx"), g.valid(F["szz"], "szz")
            wn = g.quadrature_weights("sxx")
            w = np.sum(wn * ((sxx + szz) ** 2 / (8 * (lam + mu)) + (sxx - szz) ** 2 / (8 * mu)))
            return float(w + np.sum(g.quadrature_weights("sxz") * g.valid(F["sxz"], "sxz") ** 2 / (2 * mu_s)))
        E = mu * (3 * lam + 2 * mu) / (lam + mu)
        nu = lam / (2 * (lam + mu))
        s = {n: g.valid(F[n], n) for n in ("sxx", "syy", "szz")}
        wn = g.quadrature_weights("sxx")
        w = np.sum(wn * ((s["sxx"] ** 2 + s["syy"] ** 2 + s["szz"] ** 2)
                         - 2 * nu * (s["sxx"] * s["syy"] + s["syy"] * s["szz"] + s["sxx"] * s["szz"])) / (2 * E))
        for n in ("sxy", "sxz", "syz"):
            w += np.sum(g.quadrature_weights(n) * g.valid(F[n], n) ** 2) / (2 * mu)
        return float(w)

    def node_field(self, name: str) -> np.ndarray:
        """A field on the body's nodes (the CPML cells cropped off)."""
        full = self.grid.node_values(self.F[name], name)
        return full[tuple(slice(self.origin[a], self.origin[a] + self.body_n[a]) for a in self.grid.axes)]

    def receiver_operator(self, points):
        """(flat indices, weights) so that sum(w * field.ravel()[idx], axis=1) interpolates node
        values (multilinear in the reference coordinates, mpsfdm.lattice.lattice_interpolator) at
        the receivers, per displacement; a staggered field's node value is the mean of its two
        neighbours along the staggered axis."""
        g = self.grid
        idx, w = lattice_interpolator(points, self.h, self.body_n, g.axes)
        nodes = [i + G + self.origin[a] for i, a in zip(np.unravel_index(idx, tuple(self.body_n[a] for a in g.axes)), g.axes)]
        ops = {}
        for a in g.axes:
            name = DISPLACEMENT[a]
            members = [nodes]
            if a in g.stagger[name]:
                other = list(nodes)
                other[g.axis_index[a]] = nodes[g.axis_index[a]] - 1
                members = [nodes, other]
            flat = np.stack([np.ravel_multi_index(m, g.shape) for m in members], axis=2).reshape(len(points), -1)
            ops[name] = (flat, np.repeat(w / len(members), len(members), axis=1))
        return ops


def solve(scene: Scene, config: FDMConfig | None = None, backend: str = "numba", show_progress: bool = False):
    """Run the FDM on `scene` and return the shared-schema xarray.Dataset."""
    config = config or FDMConfig()
    snapshots = bool(scene.output.snapshot_times or scene.output.snapshot_steps)
    wants_u = (bool(scene.receivers.coordinates())
               or (snapshots and any(f in ("ux", "uz", "uy") for f in scene.output.fields)))
    run = FDMRun(scene, config, backend, displacement=wants_u)
    sched = Schedule.from_scene(scene, run.dt)
    fields = [f for f in scene.output.fields if f in run.F]  # u only when kept, v when asked
    points = scene.receivers.coordinates()
    rec_op = run.receiver_operator(points) if points else None
    curl_op = (lattice_interpolator(points, run.h, run.body_n, run.grid.axes)
               if points and "curl" in scene.output.fields else None)
    snaps = {f: [] for f in fields}
    snap_times, traces, trace_times = [], {n: [] for n in (rec_op or {})}, []
    energy = {"time": [], "kinetic_energy": [], "strain_energy": []}
    esteps = set(sched.energy_steps().tolist())
    limit = 1e6 * scene.scale_displacement()

    def sample(n):
        if n in sched.snapshot_steps:
            snap_times.append(n * run.dt)
            for f in fields:
                snaps[f].append(run.node_field(f))
        if rec_op and n % sched.receiver_every == 0:
            trace_times.append(n * run.dt)
            for name, (idx, w) in rec_op.items():
                traces[name].append(np.sum(w * run.F[name].ravel()[idx], axis=1))
            if curl_op is not None:
                idx, w = curl_op
                curl = node_curl(run.node_field("ux"), run.node_field("uz"), run.h)
                traces.setdefault("curl", []).append(np.sum(w * curl.ravel()[idx], axis=1))

    pending = {}  # an energy sample begun at step n: strain energy of sigma^n and v^{n-1/2}

    def on_stop(n):
        if pending:  # kinetic energy 1/2 rho v^{n-1/2} . v^{n+1/2}, one step after it began
            energy["time"].append(pending["time"])
            energy["kinetic_energy"].append(run.kinetic_energy(pending["v"]))
            energy["strain_energy"].append(pending["strain"])
            pending.clear()
        sample(n)
        if n in esteps and n < sched.n_steps:
            pending.update(time=n * run.dt, strain=run.strain_energy(),
                           v={VELOCITY[a]: run.F[VELOCITY[a]].copy() for a in run.grid.axes})

    run.warm_up()
    run.n = 0
    if "ux" in run.F:
        guard = [run.F[DISPLACEMENT[a]] for a in run.grid.axes]
    else:  # no displacement kept: guard the velocities (|v| ~ cp |u| / h at the grid scale)
        guard = [run.F[VELOCITY[a]] for a in run.grid.axes]
        limit *= scene.material.cp(scene.dim) / run.h
    # one stepper call per stretch between outputs (samples, energy and the step after it, the guard)
    stops = set(sched.snapshot_steps) | esteps | {e + 1 for e in esteps}
    if rec_op:
        stops |= set(sched.receiver_steps().tolist())
    wall, cpu = drive("fdm", run, sched.n_steps, stops, on_stop, lambda: guard, limit, show_progress)
    grid_coords = {a: np.arange(run.body_n[a]) * run.h for a in run.grid.axes}
    receivers = receiver_block(scene, trace_times, traces)
    return build_dataset(
        "fdm", to_json(scene), json.dumps(asdict(config), sort_keys=True), grid_coords, np.array(snap_times),
        {f: np.array(v) for f, v in snaps.items() if v}, receivers, energy if energy["time"] else None,
        {"n_steps": sched.n_steps, "dt": run.dt, "wall_time_s": wall, "cpu_time_s": cpu, "threads": nb.get_num_threads(),
         "spacing": run.h, "order": config.order,
         "stable_dt": stable_dt(scene, config), "backend": backend, "dtype": config.dtype,
         "grid_points": int(np.prod([run.grid.n[a] for a in run.grid.axes])),
         "pml_bytes": run.pml.nbytes() if run.pml is not None else 0})
