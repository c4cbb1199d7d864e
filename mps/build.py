"""The particles of a scene: the lattice (mps.layout), its bonds and the per-particle coefficients
of eqs. 10-17, as one mps.state.Particles at rest."""
from __future__ import annotations

import numpy as np

from mpsfdm.shared.cracks import crack_nodes
from mpsfdm.shared.lattice import AXES
from scene import ConfigError, Scene

from .bonds import interior_n0, lattice_stencil
from .config import MPSConfig
from .edges import Halo, default_width
from .layout import Layout, place_particles
from .lsmps import crack_faces, free_faces, release_times
from .schemes import SCHEMES
from .state import Particles


def build_particles(scene: Scene, config: MPSConfig,
                    body_n: dict[str, int]) -> tuple[Layout | None, Particles, np.ndarray, Halo]:
    """(the cell layout or None, the particles at rest, the lattice particles whose - face copies
    follow the lattice on duplicated crack nodes, the halo beyond symmetry and absorbing edges) of
    a scene with body_n nodes per axis."""
    dim, l0 = scene.dim, config.spacing
    dtype = np.dtype(config.dtype)
    width = absorbing_rows(scene, config)
    rows_only = SCHEMES[config.scheme].stencil_rows
    layout, x0, bonds, face_copies, full, halo, changed = place_particles(scene, config.layout, config.re, body_n, l0,
                                                                          AXES[dim], width, rows_only)
    counts = layout.counts if layout else {a: body_n[a] + halo.lo[a] + halo.hi[a] for a in AXES[dim]}
    # a cracked body runs the lattice passes too where its scheme applies its changed rows after them
    cut_rows = changed if changed is not None and dim in SCHEMES[config.scheme].cut_rows else None
    stencil = (lattice_stencil(counts, l0, config.re, dtype)
               if (full or rows_only or cut_rows is not None) and not scene.layers and SCHEMES[config.scheme].lattice_passes
               else None)
    mat = scene.material
    lam, mu, rho = mat.lam(dim), mat.mu, mat.rho
    mass = rho * l0 ** dim
    inertia = mass * l0 ** 2 / 6.0
    # one material: scalars and a unit bond factor; layers: per-particle lam, rho and the
    # harmonic-mean shear modulus per bond (equal and opposite pair forces across an interface)
    lam_i, rho_i = lam, rho
    mass_i, kb, ks = np.full(len(x0), mass), np.ones(1, dtype), 0
    if scene.layers:
        if not SCHEMES[config.scheme].layers:
            raise ConfigError("config.scheme", f"layered bodies do not run with the {config.scheme!r} scheme",
                              f"use one of {sorted(k for k, v in SCHEMES.items() if v.layers)} or drop the layers")
        cols = ("x", "z") if dim == 2 else ("x", "y", "z")
        idx = scene.material_index({c: x0[:, k] for k, c in enumerate(cols)})
        mats = scene.materials()
        lam_i = np.array([m.lam(dim) for m in mats])[idx]
        rho_i = np.array([m.rho for m in mats])[idx]
        mu_i = np.array([m.mu for m in mats])[idx]
        i_of_b = np.repeat(np.arange(len(x0)), np.diff(bonds.indptr))
        kb = (2.0 / (1.0 / mu_i[i_of_b] + 1.0 / mu_i[bonds.indices]) / mu).astype(dtype)
        ks = 1
        mass_i = rho_i * l0 ** dim
    # a scheme with own rows only (lsmps) reads no n0: the full lattice's then
    n0 = (np.full(len(x0), interior_n0(dim, config.re)) if config.n0 == "global" or rows_only else
          np.add.reduceat(bonds.w, bonds.indptr[:-1]) if bonds.n_bonds else np.zeros(len(x0)))
    coef_a = (2 * dim / (rho_i * n0)).astype(dtype)
    N = len(x0)
    zeros = lambda *shape: np.zeros(shape, dtype)
    # the bond passes' r0, |r0| and w in the run's dtype (a scheme with own rows only assembles from the bonds' own)
    bond_copies = [zeros(0, *a.shape[1:]) if rows_only else a.astype(dtype) for a in (bonds.r0, bonds.dist, bonds.w)]
    rotations = (dict(theta=zeros(N), half=zeros(N, 2)) if dim == 2 else
                 dict(quat=np.tile(np.array([0.0, 0.0, 0.0, 1.0], dtype), (N, 1)), R=zeros(N, 9)))
    omega = zeros(N) if dim == 2 else zeros(N, 3)
    particles = Particles(
        dim, l0, x0, x0.astype(dtype).copy(), zeros(N, dim), zeros(N, dim), zeros(N), omega, np.zeros_like(omega),
        bonds, *bond_copies, stencil, lam, mu, rho, mat.E,
        mass, mass_i, lam_i, kb, ks, (-lam_i * dim / n0).astype(dtype), coef_a,
        (coef_a * mu * mass / inertia).astype(dtype), **rotations)
    if SCHEMES[config.scheme].faces:
        cracks, n_lattice = crack_nodes(scene, l0, body_n), len(x0) - len(face_copies)
        if scene.cracks and config.layout == "cell":
            raise ConfigError("config.layout", f"the {config.scheme!r} scheme's crack faces are on the node layout",
                              "use layout = \"node\" for a cracked scene")
        stages = [(t, free_faces(scene, x0, l0, np.nextafter(t, np.inf), config.layout, width))
                  for t in release_times(scene)]
        particles.faces, particles.released_faces = free_faces(scene, x0, l0, layout=config.layout, width=width), stages
        for faces in [particles.faces] + [f for _, f in stages]:
            crack_faces(faces, cracks, x0, n_lattice, l0)
    particles.inside = None if halo.empty else halo.inside
    particles.share = None if halo.empty else halo.share
    particles.cut_rows = cut_rows
    return layout, particles, face_copies, halo


def absorbing_rows(scene: Scene, config: MPSConfig) -> int:
    """The absorbing layers' rows: config.absorbing_width, or when 0 the scene's default (mps.edges.default_width)."""
    return config.absorbing_width or default_width(scene, config.spacing)


def scheme_of(particles: Particles, config: MPSConfig, zeta: float) -> object:
    """The config's scheme (mps.schemes) built on the particles, with lsmps's hyperviscosity zeta
    (mps.modes.hyperviscosity)."""
    return SCHEMES[config.scheme](particles, config.re, config.hourglass, config.pressure == "pj", zeta)
