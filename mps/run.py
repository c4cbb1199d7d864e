"""One MPS run: particles, bonds, state and per-particle coefficients, the scheme's passes
(mps.schemes), and the stable time step of the particle lattice."""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mpsfdm.shared.lattice import AXES, node_counts
from mpsfdm.shared.timeloop import check_work, output_bytes
from scene import EDGES, Boundaries, Geometry, Scene, SceneError

from . import _kernels
from .bonds import interior_n0, lattice_stencil
from .config import MPSConfig
from .cracks import face_mean
from .dispersion import max_frequency
from .layout import place_particles, set_ghosts, to_nodes
from .schemes import SCHEMES

# state, reference positions and bonds per particle [bytes]: the bonds measured 486 (2D) and
# 1477 (3D) bytes per particle (make bench), doubled for the neighbour build's temporaries
BYTES_PER_PARTICLE = {2: 1200, 3: 3500}


@lru_cache(maxsize=64)
def _omega_max(dim, re, l0, rho, lam, mu, literal_pj):
    return max_frequency(dim, re, l0, rho, lam, mu, literal_pj)


def stable_dt(scene: Scene, config: MPSConfig) -> float:
    """Largest stable dt of symplectic Euler for the particle lattice: 2 / omega_max.

    Paper scheme: omega_max is the larger of the highest frequency of the linearised equations
    over the Brillouin zone (`mps.dispersion`) and that of a free 16 x 16 block's operator by power
    iteration (`_omega_max_numeric`), since free surfaces can carry faster modes than the interior.
    With re = 2.1 and nu <= 0.45 it is the rotational (optical) mode at k = 0, omega^2 = 24 mu/(rho
    l0^2) in 2D and 3D, so dt_max = 0.408 l0/cs (0.764 l0/cp at nu = 0.3), tighter than any P-wave
    bound; at nu = 0.49 the block's surface modes are 5.4 % faster than the interior and set it.
    Remedy schemes: the block's omega_max. Layered bodies: the stiffest material's limit."""
    limits = []
    for m in scene.materials():
        w = 0.0
        if SCHEMES[config.scheme].lattice_bound:
            w = _omega_max(scene.dim, config.re, config.spacing, m.rho, m.lam(scene.dim), m.mu, config.pressure == "pj")
        if scene.dim == 2:
            w = max(w, _omega_max_numeric(m, config.spacing, config.re, config.scheme, config.n0, config.hourglass,
                                          pressure=config.pressure))
        limits.append(2.0 / w)
    return min(limits)


@lru_cache(maxsize=64)
def _omega_max_numeric(material, l0, re, scheme, n0, hourglass, n_side=16, iterations=400, pressure="pij"):
    """Largest |eigenvalue|^(1/2) of the linearised map y -> -(acc, alpha)(x0 + y) (translations
    and rotations; the mass and inertia are inside the accelerations), by power iteration on a
    free n_side x n_side block at amplitude 1e-7 l0."""
    block = Scene(name="omega_max_block", material=material, duration=1.0, boundaries=Boundaries(),
                  geometry=Geometry(Lx=(n_side - 1) * l0, Lz=(n_side - 1) * l0))
    cfg = MPSConfig(spacing=l0, re=re, scheme=scheme, n0=n0, hourglass=hourglass, pressure=pressure,
                    check_stability=False, dt=1.0)
    run = MPSRun(block, cfg)
    rng = np.random.default_rng(0)
    y = rng.standard_normal((len(run.x0), 3))
    amp = 1e-7 * l0
    lam_est = 0.0
    for _ in range(iterations):
        y /= np.linalg.norm(y)
        run.pos[:] = run.x0 + amp * y[:, :2]
        run.theta[:] = amp / l0 * y[:, 2]
        run.accelerations()
        Ay = -np.concatenate([run.acc, (run.alpha * l0)[:, None]], 1) / amp
        lam_est = float(np.dot(Ay.ravel(), y.ravel()))
        y = Ay
    return math.sqrt(abs(lam_est))


def time_step(scene: Scene, config: MPSConfig) -> float:
    cp = scene.fastest_cp()
    dt = config.dt if config.dt is not None else config.courant * config.spacing / cp
    if not config.check_stability:
        return dt
    limit = stable_dt(scene, config)
    if dt > limit:
        raise SceneError("config.dt", f"dt = {dt:.6g} s exceeds the stable limit {limit:.6g} s of the "
                         f"{config.scheme} particle scheme",
                         f"use courant <= {limit * cp / config.spacing:.4f} or a smaller dt")
    return dt


class MPSRun:
    """Particles, bonds, state and per-particle coefficients of one MPS run."""

    def __init__(self, scene: Scene, config: MPSConfig):
        self.scene, self.config, self.dim = scene, config, scene.dim
        self.scheme = SCHEMES[config.scheme]()
        if scene.dim not in self.scheme.dims:
            raise SceneError("config.scheme", f"the {config.scheme!r} scheme is {'/'.join(map(str, self.scheme.dims))}D only",
                             f"use one of {sorted(k for k, v in SCHEMES.items() if scene.dim in v.dims)} for this scene")
        for name, b in scene.edges():
            if b.kind in ("absorbing", "symmetry"):
                raise SceneError(f"boundaries.{name}.kind", f"{b.kind} edges are not available in the MPS solver",
                                 "use free, fixed or driven edges for MPS runs")
        self.l0 = config.spacing
        self.axes = AXES[self.dim]
        self.body_n = node_counts(scene, self.l0)  # particles per axis (the FDM's body nodes)
        self.dt = time_step(scene, config)
        particles = math.prod(self.body_n.values())
        check_work("mps", particles * BYTES_PER_PARTICLE[self.dim]
                   + output_bytes(scene, self.dt, particles, math.ceil(scene.duration / self.dt)),
                   math.ceil(scene.duration / self.dt), config.force)
        dtype = np.dtype(config.dtype)
        self.real = dtype.type  # scalars passed to the kernels in the state's precision
        self.layout, self.x0, self.bonds, self.face_copies, full = place_particles(
            scene, config.layout, config.re, self.body_n, self.l0, self.axes)
        self.n_lattice = len(self.x0) - len(self.face_copies)  # the - face copies of crack nodes follow the lattice
        self.stencil = (lattice_stencil(self.layout.counts if self.layout else self.body_n, self.l0, config.re, dtype)
                        if full and not scene.layers else None)
        b = self.bonds
        self.r0, self.dist, self.w = b.r0.astype(dtype), b.dist.astype(dtype), b.w.astype(dtype)
        mat = scene.material
        self.lam, self.mu, self.rho = mat.lam(self.dim), mat.mu, mat.rho
        self.mass = self.rho * self.l0 ** self.dim
        self.inertia = self.mass * self.l0 ** 2 / 6.0
        # one material: scalars and a unit bond factor; layers: per-particle lam, rho and the
        # harmonic-mean shear modulus per bond (equal and opposite pair forces across an interface)
        lam_i, rho_i = self.lam, self.rho
        self.mass_i, self.kb, self.ks = np.full(len(self.x0), self.mass), np.ones(1, dtype), 0
        if scene.layers:
            if not self.scheme.layers:
                raise SceneError("config.scheme", f"layered bodies do not run with the {config.scheme!r} scheme",
                                 f"use one of {sorted(k for k, v in SCHEMES.items() if v.layers)} or drop the layers")
            cols = ("x", "z") if self.dim == 2 else ("x", "y", "z")
            idx = scene.material_index({c: self.x0[:, k] for k, c in enumerate(cols)})
            mats = scene.materials()
            lam_i = np.array([m.lam(self.dim) for m in mats])[idx]
            rho_i = np.array([m.rho for m in mats])[idx]
            mu_i = np.array([m.mu for m in mats])[idx]
            i_of_b = np.repeat(np.arange(len(self.x0)), np.diff(b.indptr))
            self.kb = (2.0 / (1.0 / mu_i[i_of_b] + 1.0 / mu_i[b.indices]) / self.mu).astype(dtype)
            self.ks = 1
            self.mass_i = rho_i * self.l0 ** self.dim
        n0_global = interior_n0(self.dim, config.re)
        n0_own = np.add.reduceat(b.w, b.indptr[:-1]) if b.n_bonds else np.zeros(len(self.x0))
        self.n0 = np.full(len(self.x0), n0_global) if config.n0 == "global" else n0_own
        self.coef_p = (-lam_i * self.dim / self.n0).astype(dtype)
        self.coef_a = (2 * self.dim / (rho_i * self.n0)).astype(dtype)
        self.lam_i = lam_i
        self.coef_r = (self.coef_a * self.mu * self.mass / self.inertia).astype(dtype)
        N = len(self.x0)
        self.pos = self.x0.astype(dtype).copy()
        self.vel = np.zeros((N, self.dim), dtype)
        self.acc = np.zeros((N, self.dim), dtype)
        self.p = np.zeros(N, dtype)
        if self.dim == 2:
            self.theta = np.zeros(N, dtype)
            self.half = np.zeros((N, 2), dtype)
            self.omega = np.zeros(N, dtype)
            self.alpha = np.zeros(N, dtype)
        else:
            self.quat = np.zeros((N, 4), dtype)
            self.quat[:, 3] = 1.0
            self.omega = np.zeros((N, 3), dtype)
            self.alpha = np.zeros((N, 3), dtype)
            self.R = np.zeros((N, 9), dtype)
        self.scheme.setup(self)
        self.constraints = self._constraints()
        self.forces = self._forces()
        self.n = 0  # the step the state is at
        self._init_plane_waves()

    # ---- set-up ------------------------------------------------------------------------------
    def column(self, axis: str) -> int:
        return ("x", "z").index(axis) if self.dim == 2 else ("x", "y", "z").index(axis)

    def _constraints(self):
        """[(particles, component column, edge Boundary or None for fixed zero)] in the order
        driven then fixed, so that a fixed edge wins at a shared corner (node layout; the cell
        layout's edges act through their ghost rows, `apply_ghosts`)."""
        out = []
        if self.layout is not None:
            return out
        L = {"x": self.scene.geometry.Lx, "z": self.scene.geometry.Lz, "y": self.scene.geometry.Ly}
        for kind in ("driven", "fixed"):
            for name, b in self.scene.edges():
                if b.kind != kind:
                    continue
                axis, side = EDGES[name]
                on = np.isclose(self.x0[:, self.column(axis)], side * L[axis], atol=1e-9 * self.l0)
                idx = np.flatnonzero(on)
                comps = [c for c in self.axes]
                if kind == "fixed":
                    out += [(idx, self.column(c), None) for c in comps]
                    continue
                drive_axis = b.driven_axis(axis)
                out.append((idx, self.column(drive_axis), b))
                if b.others == "fixed":
                    out += [(idx, self.column(c), None) for c in comps if c != drive_axis]
        return out

    def _forces(self):
        out = []
        for f in self.scene.forces:
            pos = np.array([f.x, f.z] if self.dim == 2 else [f.x, f.y, f.z])
            i = int(np.argmin(np.linalg.norm(self.x0 - pos, axis=1)))
            direction = np.array([f.fx, f.fz] if self.dim == 2 else [f.fx, f.fy, f.fz])
            out.append((i, direction / self.mass_i[i], f.wavelet))
        return out

    def _init_plane_waves(self):
        mat = self.scene.material
        x = self.x0[:, 0]
        for pw in self.scene.plane_waves:
            c = pw.speed(mat, self.dim)
            f, df = pw.profile(x, 0.0, mat, self.dim)
            col = self.column(pw.component)
            self.pos[:, col] += f
            self.vel[:, col] -= c * df
            if self.dim == 2 and pw.component == "z":
                self.theta += 0.5 * df  # the local rotation (d uz/dx)/2

    # ---- time stepping -----------------------------------------------------------------------
    def pressures(self) -> None:
        """The scheme's pressure pass on the current state (mps.schemes)."""
        self.scheme.pressures(self)

    def accelerations(self) -> None:
        """Accelerations and angular accelerations of the current state: the pressure pass, then
        the force pass."""
        self.pressures()
        self.force_pass()

    def force_pass(self) -> None:
        """acc and alpha from the current state and the pressures of `pressures`."""
        self.scheme.forces(self)

    def step(self) -> None:
        """Symplectic Euler step k -> k+1 (eq. 14) with prescribed particles set at t^{k+1}."""
        dt = self.dt
        self.accelerations()
        t = self.n * dt
        cp = self.scene.material.cp(self.dim)
        for i, direction, wav in self.forces:
            val, _ = wav.evaluate(t, cp)
            self.acc[i] += float(val) * direction
        self.update(dt)
        self.n += 1
        self.apply_constraints(self.n * dt)

    def advance(self, k: int) -> None:  # k steps (mpsfdm.shared.timeloop.Stepper)
        for _ in range(k):
            self.step()

    def update(self, dt: float) -> None:
        """The symplectic Euler update with the current accelerations (dt = 0 changes nothing)."""
        if self.dim == 2:
            _kernels.advance_2d(self.pos, self.vel, self.theta, self.omega, self.acc, self.alpha, self.real(dt))
        else:
            _kernels.advance_3d(self.pos, self.vel, self.quat, self.omega, self.acc, self.alpha, self.real(dt))

    def apply_constraints(self, t: float) -> None:
        cp = self.scene.material.cp(self.dim)
        if self.layout is not None:
            set_ghosts(self, t, cp)
        for idx, col, b in self.constraints:
            if b is None:
                g, v = 0.0, 0.0
            else:
                if b.after == "free" and t > b.wavelet.end_time(cp):
                    continue
                g, v = (float(a) for a in b.wavelet.evaluate(t, cp))
            self.pos[idx, col] = self.x0[idx, col] + g
            self.vel[idx, col] = v

    # ---- diagnostics ---------------------------------------------------------------------------
    def node_values(self, values: np.ndarray) -> np.ndarray:
        """Per-particle values on the lattice nodes: the lattice particles', with the mean of the two
        faces on duplicated crack nodes (node layout), or interpolated from the cell centres (cell
        layout, mps.layout)."""
        if self.layout is not None:
            return to_nodes(values[:self.n_lattice], self.layout, self.axes)
        return face_mean(values, self.n_lattice, self.face_copies)

    def displacement(self) -> np.ndarray:
        return self.pos - self.x0

    def rotation(self) -> np.ndarray:
        return self.scheme.rotation(self)

    def energy(self) -> tuple[float, float]:
        """(kinetic, strain): sum m v^2/2 + I omega^2/2, and the scheme's strain energy [J, per unit
        thickness in 2D]."""
        m = self.mass_i[:, None]
        ke = 0.5 * float(np.sum(m * self.vel.astype(float) ** 2))
        inertia = (m if self.omega.ndim == 2 else self.mass_i) * self.l0 ** 2 / 6.0
        ke += 0.5 * float(np.sum(inertia * self.omega.astype(float) ** 2))
        return ke, self.scheme.strain_energy(self)
