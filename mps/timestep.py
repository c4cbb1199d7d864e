"""The stable time step of the MPS particle lattice and the run's dt."""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mpsfdm.shared.lattice import node_counts
from scene import Boundaries, Boundary, ConfigError, Geometry, Scene

from .build import build_particles, scheme_of
from .config import MPSConfig
from .dispersion import max_frequency
from .modes import hyperviscosity
from .schemes import SCHEMES


@lru_cache(maxsize=64)
def _omega_max(dim, re, l0, rho, lam, mu, literal_pj):
    return max_frequency(dim, re, l0, rho, lam, mu, literal_pj)


def stable_dt(scene: Scene, config: MPSConfig) -> float:
    """Largest stable dt of symplectic Euler for the particle lattice: 2 / omega_max.

    Paper scheme: omega_max is the larger of the highest frequency of the linearised equations
    over the Brillouin zone (`mps.dispersion`) and that of a free 16 x 16 block's operator by power
    iteration (`_omega_max_numeric`), since free surfaces can carry faster modes than the interior;
    where they cannot (`lattice_bound_holds`, tested) the block is not run.
    With re = 2.1 and nu <= 0.45 it is the rotational (optical) mode at k = 0, omega^2 = 24 mu/(rho
    l0^2) in 2D and 3D, so dt_max = 0.408 l0/cs (0.764 l0/cp at nu = 0.3), tighter than any P-wave
    bound; at nu = 0.49 the block's surface modes are 5.4 % faster than the interior and set it.
    Remedy schemes: the block's omega_max; with lsmps's hyperviscosity, `damped_limit` of it.
    Layered bodies: the stiffest material's limit."""
    limits = []
    for m in scene.materials():
        w = 0.0
        lattice = SCHEMES[config.scheme].lattice_bound
        if lattice:
            w = _omega_max(scene.dim, config.re, config.spacing, m.rho, m.lam(scene.dim), m.mu, config.pressure == "pj")
        if not (lattice and (scene.dim == 3 or lattice_bound_holds(m.nu, config))):
            w = max(w, _omega_max_numeric(m, config.spacing, config.re, config.scheme, config.n0, config.hourglass,
                                          pressure=config.pressure, layout=config.layout, dim=scene.dim))
        limits.append(damped_limit(w, config.spacing / m.cp(scene.dim), hyperviscosity(scene, config))
                      if SCHEMES[config.scheme].hyperviscous else 2.0 / w)
    return min(limits)


# the paper scheme's free block has no mode faster than the lattice's up to this Poisson ratio, with
# the interior n0 at re = 2.1 (its highest mode 0.989-0.995 of the lattice bound, both layouts and
# pressures; 0.996 at nu = 0.47, too close to call; 1.054 at 0.49; each particle's own n0: 1.028)
BLOCK_FREE_NU = 0.45


def lattice_bound_holds(nu: float, config: MPSConfig) -> bool:
    """Whether the lattice's Brillouin-zone bound alone is the stable limit (the free block's power
    iteration is then not run): n0 global, re = 2.1, nu <= BLOCK_FREE_NU."""
    return config.n0 == "global" and config.re == 2.1 and nu <= BLOCK_FREE_NU


def damped_limit(omega_max: float, l0_over_cp: float, zeta: float) -> float:
    """Largest stable dt of symplectic Euler for u'' = K u - zeta (l0/cp)^3 K^2 u' (mps.lsmps): a mode of
    frequency omega is damped at c = zeta (l0/cp)^3 omega^4, and the step's amplification matrix
    (trace 2 - omega^2 dt^2 - c dt, determinant 1 - c dt) keeps its roots in the unit circle while
    x^2 + 2 zeta y^3 x <= 4, x = omega dt, y = omega l0/cp (Jury's condition); the highest mode binds."""
    y = omega_max * l0_over_cp
    return (-zeta * y ** 3 + math.sqrt(zeta ** 2 * y ** 6 + 4.0)) / omega_max


# sides of the free block of _omega_max_numeric per dimension (3D: 1,000 particles)
BLOCK_SIDE = {2: 16, 3: 10}


@lru_cache(maxsize=64)
def _omega_max_numeric(material, l0, re, scheme, n0, hourglass, iterations=400, pressure="pij", layout="node", dim=2):
    """Largest |eigenvalue|^(1/2) of the linearised map y -> -(acc, alpha)(x0 + y) (translations
    and, in 2D, rotations; the mass and inertia are inside the accelerations), by power iteration
    on a free block of BLOCK_SIDE[dim] particles a side of the layout at amplitude 1e-7 l0. In 3D
    only a scheme whose particles carry no rotation (lsmps) reaches it: the paper scheme's 3D
    bound is the lattice's."""
    side = (BLOCK_SIDE[dim] - 1) * l0
    faces = Boundaries() if dim == 2 else Boundaries(front=Boundary(), back=Boundary())
    block = Scene(name="omega_max_block", material=material, duration=1.0, boundaries=faces,
                  geometry=Geometry(Lx=side, Lz=side, Ly=side if dim == 3 else None))
    cfg = MPSConfig(spacing=l0, re=re, scheme=scheme, n0=n0, hourglass=hourglass, pressure=pressure,
                    check_stability=False, dt=1.0, layout=layout)
    _, run, _, _ = build_particles(block, cfg, node_counts(block, l0))
    scheme = scheme_of(run, cfg, 0.0)  # the power iteration has no velocity for a hyperviscosity to damp
    rng = np.random.default_rng(0)
    y = rng.standard_normal((len(run.x0), dim + (dim == 2)))
    amp = 1e-7 * l0
    lam_est = 0.0
    for _ in range(iterations):
        y /= np.linalg.norm(y)
        run.pos[:] = run.x0 + amp * y[:, :dim]
        if dim == 2:
            run.theta[:] = amp / l0 * y[:, 2]
        scheme.pressures(run)
        scheme.forces(run)
        Ay = -(np.concatenate([run.acc, (run.alpha * l0)[:, None]], 1) if dim == 2 else run.acc) / amp
        lam_est = float(np.dot(Ay.ravel(), y.ravel()))
        y = Ay
    return math.sqrt(abs(lam_est))


def time_step(scene: Scene, config: MPSConfig, limit: float | None = None) -> float:
    """The run's dt: config.dt or courant l0 / cp (cp of the fastest material), checked against
    `stable_dt` when config.check_stability (limit: that bound, where the caller has it already)."""
    cp = scene.fastest_cp()
    dt = config.dt if config.dt is not None else scene.courant_step(config.courant, config.spacing)
    if not config.check_stability:
        return dt
    limit = stable_dt(scene, config) if limit is None else limit
    if dt > limit:
        raise ConfigError("config.dt", f"dt = {dt:.6g} s exceeds the stable limit {limit:.6g} s of the "
                         f"{config.scheme} particle scheme",
                         f"use courant <= {limit * cp / config.spacing:.4f} or a smaller dt")
    return dt


