"""One FDM run's state and stepping: the padded staggered grid, its fields and coefficients, the
CPML, and `advance(k)` through the temporally blocked stepper or the two-pass sweeps."""
from __future__ import annotations

from typing import Callable

import numpy as np

from mpsfdm.shared.lattice import (
    curl_operator,
    fold_mirrors,
    lattice_interpolator,
    node_counts,
    node_curl,
    symmetry_planes,
    tensor_weights,
    weight_table,
)
from mpsfdm.shared.timeloop import check_work
from scene import EDGES, Scene, SceneError

from . import _kernels, _reference, reference
from .conditions import source_frequency
from .config import STENCILS, FDMConfig, stable_dt, time_step
from .cracks import CrackFaces
from .edges import EdgeRules
from .energy import kinetic_energy, strain_energy
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, Grid, layered_coefficients
from .loads import field_nodes, force_terms, source_count
from .model import Fields, Medium, Model
from .pml import CPML
from .steppers import STEPPERS, choose
from .work import grid_counts, work_estimate

BLOCK_ORDER = ("vx", "vz", "sxx", "szz", "sxz", "ux", "uz")


class FDMRun:
    """One FDM run: the scene's discretisation (`model`, fdm.model.Model) and the numba time loop
    that steps it (`loop`, fdm.steppers). `advance(k)` takes k steps in one call of the loop; the
    numpy backend steps with `step`, the numpy reference the tests compare every loop with."""

    solver = "fdm"

    def __init__(self, scene: Scene, config: FDMConfig, backend: str = "numba", displacement: bool = True):
        """displacement: keep u (needed for displacement snapshots and receiver traces); without it
        only v and sigma are stored and stepped."""
        self.scene, self.config, self.backend = scene, config, backend
        self.dim = scene.dim
        self.h = config.spacing
        self.stable_dt = stable_dt(scene, config)
        self.dt = time_step(scene, config, self.stable_dt)
        mat = scene.material
        self.cp = mat.cp(self.dim)
        mirror, absorbing = {}, []
        for name, b in scene.edges():
            axis, side = EDGES[name]
            mirror[(axis, side)] = b.kind == "symmetry"
            if b.kind == "absorbing":
                absorbing.append((axis, side))
        body_n = node_counts(scene, self.h)  # the MPS lattice's points too
        origin, n = grid_counts(body_n, absorbing, config.pml_width)
        dtype = np.dtype(config.dtype)
        check_work("fdm", *work_estimate(scene, config, displacement, self.dt), config.force)
        grid = Grid(self.dim, n, self.h, config.order, mirror, dtype)
        names = [name for name in grid.stagger if displacement or not name.startswith("u")]
        if self.dim == 2:  # one block, in the order the blocked stepper indexes it (fdm/_blocked.py)
            names = [n for n in BLOCK_ORDER if n in names]
        S = np.zeros((len(names),) + grid.shape, dtype=dtype)
        fields = Fields(grid, S, dict(zip(names, S)), origin, body_n)
        medium = Medium(mat.lam(self.dim), mat.mu, mat.rho)
        if scene.layers:
            if self.dim != 2:
                raise SceneError("layers", "layered media are 2D only in the FDM", "use a 2D scene or drop the layers")
            if absorbing:
                raise SceneError("layers", "layered media with absorbing edges are not supported",
                                 "use free, fixed, driven or symmetry edges with layers")
            coef = layered_coefficients(scene, grid, dtype)
            medium = Medium(coef["lam"], coef["mu_n"], mat.rho, coef)  # the traction ghosts use them pointwise
        edges = EdgeRules(scene, grid, S, names, medium.lam, medium.mu)
        cracks = (CrackFaces(scene, grid, fields.F, origin, body_n, medium.lam, medium.mu, medium.rho, backend)
                  if scene.cracks else None)
        pml = None
        if absorbing:
            pml = CPML(grid, origin, body_n, absorbing, config.pml_width, self.cp, source_frequency(scene), self.dt,
                       config.pml_reflection, dtype, STENCILS[config.order])
        self.model = Model(scene, fields, medium, self.dt, config.order, self.cp, edges, pml, cracks)
        self.n = 0
        self._init_plane_waves()
        self.model.forces, self.model.loads = force_terms(scene, fields, medium, edges, config.order)
        self.kern = _kernels if backend == "numba" else _reference
        # the numpy backend is the reference: Python calls of `step` with the numpy kernels
        self.loop = choose(self.model, config) if backend == "numba" else None

    # the model's parts under the names the diagnostics, studies and tests read
    grid = property(lambda self: self.model.fields.grid)
    S = property(lambda self: self.model.fields.S)
    F = property(lambda self: self.model.fields.F)
    origin = property(lambda self: self.model.fields.origin)
    body_n = property(lambda self: self.model.fields.body_n)
    lam = property(lambda self: self.model.medium.lam)
    mu = property(lambda self: self.model.medium.mu)
    rho = property(lambda self: self.model.medium.rho)
    coef = property(lambda self: self.model.medium.coef)
    layered = property(lambda self: self.model.medium.layered)
    edge_rules = property(lambda self: self.model.edges)
    pml = property(lambda self: self.model.pml)
    cracks = property(lambda self: self.model.cracks)
    forces = property(lambda self: self.model.forces)
    loads = property(lambda self: self.model.loads)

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
        """Which time loop `advance` runs: a registered stepper's name (fdm.steppers.STEPPERS), or
        "per step" (Python calls of `step`)."""
        return self.loop.name if self.loop is not None else "per step"

    @property
    def blocked(self) -> bool:
        """Whether `advance` runs the temporally blocked 2D stepper."""
        return self.stepper == "blocked"

    @property
    def time_block(self) -> int:
        """Steps per block of a temporally blocked stepper (1 otherwise)."""
        return self.loop.time_block if self.loop is not None else 1

    @property
    def tiles(self) -> np.ndarray | None:
        """The blocked 2D stepper's tile seams (None: one tile, or another stepper)."""
        return self.loop.tiles if self.loop is not None else None

    def use_stepper(self, name: str) -> None:
        """Step with the registered stepper `name` (fdm.steppers.STEPPERS) where it applies, or with
        Python calls of `step` ("per step"), instead of the run's own; benchmarks and tests compare them."""
        if name == "per step":
            self.loop = None
        elif name in STEPPERS and STEPPERS[name].applies(self.model, self.config):
            self.loop = STEPPERS[name](self.model, self.config)
        else:
            usable = [k for k, cls in STEPPERS.items() if cls.applies(self.model, self.config)]
            raise ValueError(f"stepper {name!r} is not available for this run (use one of {usable + ['per step']})")

    def advance(self, k: int) -> None:
        """k steps in one call of the run's numba time loop (k calls of `step` on the numpy backend)."""
        if self.loop is None:
            for _ in range(k):
                self.step()
            return
        self.loop.advance(self.model, k, self.n)
        self.n += k

    # ---- time stepping ------------------------------------------------------------------------
    def step(self) -> None:
        """One leapfrog step n -> n+1 through Python calls of the run's kernels (fdm.reference)."""
        reference.step(self.model, self.n, self.kern)
        self.n += 1

    def warm_up(self) -> None:
        """Compile (or load) the kernels on the real arrays, changing nothing but the ghosts: zero steps
        of the loop, and a surface load's traction at t = 0 into the stress images (the only edge
        condition whose images of a state at rest are not zero). The numpy reference takes one step
        with dt = 0, which does both."""
        if self.loop is None:
            reference.step(self.model, self.n, self.kern, dt=0.0)
            return
        self.loop.advance(self.model, 0, self.n)
        if self.model.loads:
            self.loop.impose_loads(self.model)

    # ---- the run protocol (mpsfdm.shared.simulate.Run) ------------------------------------------
    energy_lag = 1  # kinetic energy 1/2 rho v^{n-1/2} . v^{n+1/2}: one step after the sample begins

    def node_coords(self) -> dict[str, np.ndarray]:
        return {a: np.arange(self.body_n[a]) * self.h for a in self.grid.axes}

    def snapshot_fields(self) -> list[str]:
        return [f for f in self.scene.output.fields if f in self.F]  # u only when kept, v when asked

    def receiver_traces(self, points: list[tuple[float, ...]]) -> tuple[list[str], Callable[[], dict]]:
        rec_op = self.receiver_operator(points)
        curl = self.curl_sampler(points) if "curl" in self.scene.output.fields else None

        def traces():
            out = {name: np.sum(w * self.F[name].ravel()[idx], axis=1) for name, (idx, w) in rec_op.items()}
            if curl is not None:
                out["curl"] = curl()
            return out
        return list(rec_op) + (["curl"] if curl is not None else []), traces

    def curl_sampler(self, points: list[tuple[float, ...]]) -> Callable[[], np.ndarray]:
        """The curl at the points (mpsfdm.shared.lattice.node_curl of the node displacements): from
        the few staggered values its nodes read (curl_operator, Grid.node_operator), or from the
        whole node fields where those nodes include a crack's averaged ones (node_mean)."""
        idx, w = lattice_interpolator(points, self.h, self.body_n, self.grid.axes)
        planes = symmetry_planes(self.scene)
        shape = tuple(self.body_n[a] for a in self.grid.axes)
        of = dict(zip(("ux", "uz"), curl_operator(idx, w, shape, self.h, planes)))
        nodes = {k: np.flatnonzero(np.diff(op.tocsc().indptr)) for k, op in of.items()}
        grid_nodes = {k: np.stack(np.unravel_index(v, shape), 1) + [self.origin[a] for a in self.grid.axes] for k, v in nodes.items()}
        if self.cracks is not None and any(self.cracks.averages(k, grid_nodes[k], self.origin) for k in of):
            return lambda: np.sum(w * node_curl(self.node_field("ux"), self.node_field("uz"), self.h, planes).ravel()[idx], axis=1)
        ops = {k: (of[k][:, nodes[k]] @ self.grid.node_operator(k, grid_nodes[k])).tocsr() for k in of}
        return lambda: ops["ux"] @ self.F["ux"].ravel() + ops["uz"] @ self.F["uz"].ravel()

    def energy_start(self) -> tuple[float, dict]:
        """The strain energy of sigma^n and a copy of v^{n-1/2}."""
        v = {VELOCITY_NAME[a]: self.F[VELOCITY_NAME[a]].copy() for a in self.grid.axes}
        if self.cracks is not None:
            v["crack_vt"] = self.cracks.old_velocities()
        return strain_energy(self.model), v

    def energy_finish(self, started: tuple[float, dict]) -> tuple[float, float]:
        strain, v_old = started
        return kinetic_energy(self.model, v_old), strain

    def guarded(self) -> list[np.ndarray]:
        axes, F = self.grid.axes, self.F
        return [F[DISPLACEMENT_NAME[a]] for a in axes] if "ux" in F else [F[VELOCITY_NAME[a]] for a in axes]

    def guard_limit(self) -> float:
        """10^6 times the scene's displacement scale; without displacement kept the velocities are
        guarded, |v| ~ cp |u| / h at the grid scale."""
        limit = 1e6 * self.scene.scale_displacement()
        return limit if "ux" in self.F else limit * self.cp / self.h

    def seed_noise(self, rng: np.random.Generator) -> None:
        for name in ("vx", "vy", "vz"):
            if name in self.F:
                self.F[name][:] = 1e-6 * rng.standard_normal(self.F[name].shape)

    def max_speed(self) -> float:
        return max(float(np.abs(self.F[VELOCITY_NAME[a]]).max()) for a in "xyz" if VELOCITY_NAME[a] in self.F)

    def attributes(self) -> dict:
        return {"spacing": self.h, "order": self.config.order, "stable_dt": self.stable_dt, "backend": self.backend,
                "dtype": self.config.dtype, "grid_points": int(np.prod([self.grid.n[a] for a in self.grid.axes])),
                "pml_bytes": self.pml.nbytes() if self.pml is not None else 0}

    # ---- diagnostics --------------------------------------------------------------------------
    def node_field(self, name: str) -> np.ndarray:
        """A field on the body's nodes (the CPML cells cropped off)."""
        full = self.grid.node_values(self.F[name], name)
        if self.cracks is not None:
            full = self.cracks.node_mean(name, full, self.origin)
        return full[tuple(slice(self.origin[a], self.origin[a] + self.body_n[a]) for a in self.grid.axes)]

    def receiver_operator(self, points: list[tuple[float, ...]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(flat indices, weights) so that sum(w * field.ravel()[idx], axis=1) interpolates each
        displacement at the receivers from its own staggered nodes inside the body, with the
        Lagrange weights of `source_count(order)` nodes per axis (mpsfdm.shared.lattice.tensor_weights): fourth order
        for the order-4 scheme, where averaging staggered neighbours to the nodes would cost O(h^2);
        one-sided at a face, so no ghost value is read."""
        g, n = self.grid, self.body_n
        count = source_count(self.config.order)
        planes = symmetry_planes(self.scene)
        ops = {}
        for a in g.axes:
            name = DISPLACEMENT_NAME[a]
            shifts, lo, hi = field_nodes(g, name, n)
            for axis, side in planes:  # a window across a symmetry plane reads the mirror images
                (hi if side else lo)[axis] += count if side else -count
            rows = [fold_mirrors(tensor_weights(dict(zip(("x", "z", "y"), p)), g.axes, shifts, lo, hi, self.h, count),
                                 g.axes, shifts, n, planes, a) for p in points]
            ops[name] = weight_table(rows, lambda node: np.ravel_multi_index(
                tuple(k + G + self.origin[b] for k, b in zip(node, g.axes)), g.shape))
        return ops
