"""One MPS run: the particles (mps.build), the scheme's passes on them (mps.schemes), the edges'
constraints and forces, the symplectic Euler step, and the run protocol's outputs."""
from __future__ import annotations

import math
from functools import cached_property
from typing import Callable

import numpy as np

from mpsfdm.shared.lattice import AXES, node_counts, node_curl, symmetry_planes
from mpsfdm.shared.timeloop import check_work, output_bytes
from scene import EDGES, Scene

from . import _kernels
from .bonds import interior_n0
from .build import absorbing_rows, build_particles, scheme_of
from .config import MPSConfig, refuse_unserved
from .cracks import face_mean
from .edges import Sponge, halo_rows, set_mirrors
from .layout import set_ghosts, to_nodes
from .modes import hyperviscosity
from .receivers import COMPONENT, receiver_sampler
from .schemes import SCHEMES
from .sources import force_shares, plane_wave_start
from .timestep import stable_dt, time_step

# the particles' arrays under the names the diagnostics, studies and tests read
STATE_NAMES = ("x0", "pos", "vel", "acc", "p", "omega", "alpha", "theta", "half", "quat", "R", "bonds", "r0", "dist", "w",
               "stencil", "lam", "mu", "rho", "mass", "mass_i", "lam_i", "kb", "ks", "coef_p", "coef_a", "coef_r", "real")


def work_estimate(scene: Scene, config: MPSConfig, dt: float | None = None) -> tuple[float, float]:
    """(bytes, steps) a run of the scene would take, from its sizes alone (nothing is built)."""
    if dt is None:
        dt = config.dt if config.dt is not None else scene.courant_step(config.courant, config.spacing)
    body_n = node_counts(scene, config.spacing)
    lo, hi = halo_rows(scene, config.re, absorbing_rows(scene, config))
    counts = [body_n[a] + lo[a] + hi[a] for a in body_n]
    particles = math.prod(counts)
    steps = math.ceil(scene.duration / dt)
    scheme = SCHEMES[config.scheme]
    per = scheme.bytes_per_particle
    state = particles * per.get(scene.dim, max(per.values()))
    if scene.dim in scheme.frame_bytes_per_particle:  # the rows of their own of the particles within reach of the box
        reach = math.ceil(config.re) - 1  # the lattice offsets are shorter than re
        frame = particles - math.prod(max(n - 2 * reach, 0) for n in counts)
        state += frame * scheme.frame_bytes_per_particle[scene.dim]
    return state + output_bytes(scene, dt, math.prod(body_n.values()), steps), steps


class MPSRun:
    """One MPS run: the particles (`particles`, mps.state.Particles), the scheme acting on them,
    the edges' constraints and the forces; `advance(k)` takes k symplectic Euler steps."""

    solver = "mps"
    energy_lag = 0  # the energy of a state is measured at once

    def __init__(self, scene: Scene, config: MPSConfig):
        self.scene, self.config, self.dim = scene, config, scene.dim
        refuse_unserved(scene, config)
        self.zeta = hyperviscosity(scene, config)  # refuses a body whose corner modes the rule cannot damp
        self.l0 = config.spacing
        self.axes = AXES[self.dim]
        self.body_n = node_counts(scene, self.l0)  # particles per axis (the FDM's body nodes)
        check_work("mps", *work_estimate(scene, config), config.force)  # before the stable dt's eigenvalue work
        if config.check_stability:
            self.__dict__["stable_dt"] = stable_dt(scene, config)  # computed once (see the property)
        self.dt = time_step(scene, config, self.__dict__.get("stable_dt"))
        self.layout, self.particles, self.face_copies, self.halo = build_particles(scene, config, self.body_n)
        self.sponge = Sponge(self.halo, self.dt, self.pos.dtype)
        self.n_lattice = len(self.x0) - len(self.face_copies)  # the - face copies of crack nodes follow the lattice
        self.inertia = self.mass * self.l0 ** 2 / 6.0
        self.scheme = scheme_of(self.particles, config, self.zeta)
        self.cp = scene.material.cp(self.dim)
        self.constraints = self._constraints()
        self.forces = self._forces()
        self.n = 0  # the step the state is at
        self._init_plane_waves()

    @cached_property
    def stable_dt(self) -> float:
        """The documented stable limit `stable_dt` of the scene and config (computed once: at set-up
        when config.check_stability, else on first use)."""
        return stable_dt(self.scene, self.config)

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
        """[(particle, acceleration per unit amplitude, wavelet)] of the point forces, each shared
        by mps.sources.force_shares and turned into each particle's response by the scheme (a body force,
        or lsmps's face traction)."""
        out = []
        for f in self.scene.forces:
            share, weight = force_shares(self.x0, self.l0, f)
            unit = f.components()
            direction = np.array([unit["x"], unit["z"]] if self.dim == 2 else [unit["x"], unit["y"], unit["z"]])
            out += [(int(i), self.scheme.force_response(int(i), w * direction, self.mass_i[i]), f.wavelet)
                    for i, w in zip(share, weight)]
        return out

    def _init_plane_waves(self):
        """Each plane wave's start (mps.sources.plane_wave_start: velocities at t = -dt/2)."""
        for pw in self.scene.plane_waves:
            start = plane_wave_start(pw, self.scene.material, self.dim, self.x0[:, 0], self.dt)
            self.pos[:, self.column(pw.component)] += start["u"]
            self.vel[:, self.column(pw.component)] += start["v"]
            if "theta" in start:
                self.theta += start["theta"]
                self.omega += start["omega"]

    # ---- time stepping -----------------------------------------------------------------------
    def pressures(self) -> None:
        """The scheme's pressure pass on the current state (mps.schemes)."""
        self.scheme.pressures(self.particles)

    def accelerations(self) -> None:
        """Accelerations and angular accelerations of the current state: the pressure pass, then
        the force pass."""
        self.pressures()
        self.force_pass()

    def force_pass(self) -> None:
        """acc and alpha from the current state and the pressures of `pressures`."""
        self.scheme.forces(self.particles)

    def step(self) -> None:
        """Symplectic Euler step k -> k+1 (eq. 14) with prescribed particles set at t^{k+1}."""
        dt = self.dt
        t = self.n * dt
        self.scheme.at_time(t)
        self.accelerations()
        for i, direction, wav in self.forces:
            val, _ = wav.evaluate(t, self.cp)
            self.acc[i] += float(val) * direction
        self.update(dt)
        self.n += 1
        self.apply_constraints(self.n * dt)

    def advance(self, k: int) -> None:
        """k steps."""
        for _ in range(k):
            self.step()

    def update(self, dt: float) -> None:
        """The symplectic Euler update with the current accelerations (dt = 0 changes nothing)."""
        if not self.scheme.rotates:
            _kernels.advance_translation(self.pos, self.vel, self.acc, self.real(dt))
        elif self.dim == 2:
            _kernels.advance_2d(self.pos, self.vel, self.theta, self.omega, self.acc, self.alpha, self.real(dt))
        else:
            _kernels.advance_3d(self.pos, self.vel, self.quat, self.omega, self.acc, self.alpha, self.real(dt))

    def apply_constraints(self, t: float) -> None:
        """The driven and fixed edges' particles (node layout) or ghost rows (cell layout) at time t,
        the absorbing layers' damping of the step just taken and the mirror rows (mps.edges)."""
        cp = self.cp
        if t > 0:
            self.sponge.damp(self.vel, self.omega)
        if self.halo.mirrors:
            set_mirrors(self.halo, self.pos, self.vel, self.x0, self.theta, self.omega, self.quat)
        if self.layout is not None:
            set_ghosts(self.layout, self.particles, t, cp)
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
        nodes = face_mean(values, self.n_lattice, self.face_copies)
        return nodes if self.particles.inside is None else nodes[self.particles.inside]

    def displacement(self) -> np.ndarray:
        return self.pos - self.x0

    def rotation(self) -> np.ndarray:
        return self.scheme.rotation(self.particles)

    def energy(self) -> tuple[float, float]:
        """(kinetic, strain): sum m v^2/2 + I omega^2/2, and the scheme's strain energy [J, per unit
        thickness in 2D]."""
        m = self.mass_i[:, None] * (1.0 if self.particles.share is None else self.particles.share[:, None])
        ke = 0.5 * float(np.sum(m * self.vel.astype(float) ** 2))
        inertia = (m if self.omega.ndim == 2 else m[:, 0]) * self.l0 ** 2 / 6.0
        ke += 0.5 * float(np.sum(inertia * self.omega.astype(float) ** 2))
        return ke, self.scheme.strain_energy(self.particles)

    # ---- the run protocol (mpsfdm.shared.simulate.Run) ------------------------------------------
    def warm_up(self) -> None:
        """Compile or load the kernels outside the timed loop (an update with dt = 0 changes
        nothing) and set the constrained particles at t = 0."""
        self.accelerations()
        self.update(0.0)
        self.apply_constraints(0.0)
        self.sponge.warm_up(self.vel, self.omega)
        if self.scene.output.energy:  # the strain energy's kernels, which read the state only
            self.scheme.strain_energy(self.particles)

    def node_coords(self) -> dict[str, np.ndarray]:
        return {a: np.arange(self.body_n[a]) * self.l0 for a in self.axes}

    def _gives(self, name: str) -> bool:
        return (name in COMPONENT and COMPONENT[name] in self.axes) or name == "rotation"

    def snapshot_fields(self) -> list[str]:
        return [f for f in self.scene.output.fields if self._gives(f)]

    def _node_values(self, name: str) -> np.ndarray:
        """A field's values on the lattice nodes, flat in array order."""
        if name == "curl":
            shape = tuple(self.body_n[a] for a in self.axes)
            return node_curl(self._node_values("ux").reshape(shape), self._node_values("uz").reshape(shape), self.l0,
                             symmetry_planes(self.scene)).ravel()
        return self.node_values(self.rotation() if name == "rotation" else self.displacement()[:, self.column(COMPONENT[name])])

    def node_field(self, name: str) -> np.ndarray:
        return self._node_values(name).reshape(tuple(self.body_n[a] for a in self.axes))

    def receiver_traces(self, points: list[tuple[float, ...]]) -> tuple[list[str], Callable[[], dict]]:
        """The receivers' fields and their sampler (mps.receivers: it reads only the particles the
        receivers' interpolation reaches)."""
        names = [f for f in ("ux", "uz", "uy", "rotation") if self._gives(f)]
        names += ["curl"] if "curl" in self.scene.output.fields else []
        return names, receiver_sampler(self, points, names)

    def energy_start(self) -> tuple[float, float]:
        self.pressures()  # of the current state, for the strain energy
        return self.energy()

    def energy_finish(self, started: tuple[float, float]) -> tuple[float, float]:
        return started

    def guarded(self) -> list[np.ndarray]:
        return [self.displacement()]

    def guard_limit(self) -> float:
        return 1e6 * self.scene.scale_displacement()

    def seed_noise(self, rng: np.random.Generator) -> None:
        self.vel[:] = 1e-6 * rng.standard_normal(self.vel.shape)
        self.omega[:] = 1e-4 * rng.standard_normal(self.omega.shape)

    def max_speed(self) -> float:
        return float(np.abs(self.vel).max())

    def attributes(self) -> dict:
        return {"spacing": self.l0, "stable_dt": self.stable_dt, "n_particles": len(self.x0),
                "n_bonds": self.bonds.n_bonds, "n0": float(interior_n0(self.dim, self.config.re)),
                "dtype": self.config.dtype, "bond_bytes_per_particle": self.bonds.nbytes() / len(self.x0)}


for _name in STATE_NAMES:
    setattr(MPSRun, _name, property(lambda self, _n=_name: getattr(self.particles, _n),
                                    lambda self, value, _n=_name: setattr(self.particles, _n, value)))
