"""One FDM run's state and stepping: the padded staggered grid, its fields and coefficients, the
CPML, and `advance(k)` through the temporally blocked stepper or the two-pass sweeps."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from mpsfdm.shared.lattice import lattice_interpolator, node_counts
from mpsfdm.shared.timeloop import check_work, output_bytes
from scene import EDGES, Scene, SceneError

from . import _kernels, _reference
from .conditions import edge_conditions, source_frequency
from .config import STENCILS, FDMConfig, time_step
from .cracks import CrackFaces
from .edges import EdgeRules
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, Grid, layered_coefficients
from .loads import force_terms, surface_loads
from .pml import CPML, as_3d
from .steppers import BlockedStepper, TwoPassStepper, WavefrontStepper

BLOCK_ORDER = ("vx", "vz", "sxx", "szz", "sxz", "ux", "uz")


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
        self.forces, self.loads = force_terms(self)
        # scenes without cracks or surface loads step in numba (fdm/steppers.py): uniform bodies without
        # CPML temporally blocked, the others in the two-pass loop
        in_numba = not self.loads and self.cracks is None and backend == "numba"
        uniform = in_numba and not self.layered and self.pml is None
        self.loop = None
        if uniform and self.dim == 2:
            self.loop = BlockedStepper(self)
        elif uniform and self.grid.n["z"] >= 6 and self.grid.n["y"] >= 3 * nb.get_num_threads():
            self.loop = WavefrontStepper(self)
        elif in_numba:
            self.loop = TwoPassStepper(self)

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

    @property
    def stepper(self) -> str:
        """Which time loop `advance` runs: "blocked" (2D, fdm/_blocked.py), "wavefront" (3D,
        fdm/_wavefront.py), "two-pass" (fdm/_sweeps.py) or "per step" (Python calls `step`)."""
        return {BlockedStepper: "blocked", WavefrontStepper: "wavefront", TwoPassStepper: "two-pass",
                type(None): "per step"}[type(self.loop)]

    @property
    def blocked(self) -> bool:
        """Whether `advance` runs the temporally blocked 2D stepper."""
        return isinstance(self.loop, BlockedStepper)

    @property
    def time_block(self) -> int:
        """Steps per block of a temporally blocked stepper (1 otherwise)."""
        return self.loop.time_block if self.loop is not None else 1

    @property
    def tiles(self) -> np.ndarray | None:
        """The blocked 2D stepper's tile seams (None: one tile, or another stepper)."""
        return self.loop.tiles if self.loop is not None else None

    def use_stepper(self, name: str) -> None:
        """Step with the two-pass loop in numba ("two-pass") or with Python calls of `step` ("per
        step") instead of the run's own stepper; benchmarks and tests compare them."""
        if name == "per step":
            self.loop = None
        elif name == "two-pass" and self.loop is not None:
            self.loop = TwoPassStepper(self)
        else:
            raise ValueError(f"stepper {name!r} is not available for this run (use \"two-pass\" or \"per step\")")

    def _force_increments(self, k: int) -> np.ndarray:
        """Per step n ... n+k-1 and point force, the velocity increment dt f(t^n) / (rho h^d), in the
        fields' precision."""
        times = (self.n + np.arange(k)) * self.dt
        famp = np.zeros((k, len(self.forces)))
        for f, (_, _, scale, wav) in enumerate(self.forces):
            famp[:, f] = self.dt * scale * wav.evaluate(times, self.scene.material.cp(self.dim))[0]
        return famp.astype(self.grid.dtype)

    def _edge_codes(self, n0: int, k: int):
        """edge_conditions of steps n0 ... n0+k-1, the offsets in the fields' precision."""
        modes, vals = edge_conditions(self.scene, self.dt, n0, k)
        return modes, vals.astype(self.grid.dtype)

    def advance(self, k: int) -> None:
        """k steps in one call of the run's numba time loop (or k calls of `step` where none applies)."""
        if self.loop is None:
            for _ in range(k):
                self.step()
            return
        modes, vals = self._edge_codes(self.n, k)
        self.loop.advance(self, k, modes, vals, self._force_increments(k))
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
        for name, idx, scale, wav in self.forces:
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
        if self.loop is not None:  # zero steps: compiles (or loads) the stepper, touches nothing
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
