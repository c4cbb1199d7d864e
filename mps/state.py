"""What the MPS passes act on, apart from the run that builds it: the particles' state, their
reference lattice and bonds, and the per-particle coefficients (`Particles`). mps.run.MPSRun builds
one; the schemes (mps.schemes) and the cell layout's ghost rows (mps.layout) take it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bonds import Bonds, Stencil


@dataclass
class Particles:
    """State (positions, velocities, rotations and their rates, accelerations, pressures) and what
    the passes read with it. 2D rotations: theta with its half-angle frame `half`; 3D: quaternions
    `quat` (x, y, z, w) with rotation matrices R (the other dimension's are None). Scalars lam, mu, rho, E are the body's material;
    lam_i, mass_i per particle (layered bodies); kb, ks the bonds' shear factors (mps._kernels);
    coef_p, coef_a, coef_r the pressure, acceleration and rotation coefficients (eqs. 10-17)."""

    dim: int
    l0: float
    x0: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    p: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    bonds: Bonds
    r0: np.ndarray
    dist: np.ndarray
    w: np.ndarray
    stencil: Stencil | None
    lam: float
    mu: float
    rho: float
    E: float
    mass: float
    mass_i: np.ndarray
    lam_i: float | np.ndarray
    kb: np.ndarray
    ks: int
    coef_p: np.ndarray
    coef_a: np.ndarray
    coef_r: np.ndarray
    theta: np.ndarray | None = None   # 2D
    half: np.ndarray | None = None    # 2D, refreshed from theta by the passes that read it
    quat: np.ndarray | None = None    # 3D
    R: np.ndarray | None = None       # 3D, refreshed from quat by the passes that read it
    faces: list | None = None         # per particle a tuple of its faces, for the schemes that read them (mps.lsmps.free_faces)
    released_faces: list | None = None  # [(time, faces from then on)] after drives released to free
    inside: np.ndarray | None = None  # which particles lie in the body when a halo lies beyond it (mps.edges)
    share: np.ndarray | None = None  # each particle's share of the body in the energies when a halo lies beyond it
    cut_rows: np.ndarray | None = None  # a cracked body's rows its lattice passes cannot apply (mps.cracks.changed_rows)

    @property
    def real(self) -> type:
        """The state's scalar type (scalars are passed to the kernels in the state's precision)."""
        return self.pos.dtype.type

    def __len__(self) -> int:
        return len(self.x0)
