"""The lsmps operator's corner modes and the hyperviscosity that removes their growth, from the
operator's exact spectrum.

On a free body lsmps's operator K (u'' = K u, mps.lsmps) is not symmetric: its one-sided fits at
the faces and corners give a few eigenvalues lam off the negative real axis, and each such mode
grows at Re(sqrt(lam)) > 0, about 1e-3 cp/l0 at the corners (the modes the stability study's long
runs found). The hyperviscosity -zeta (l0/cp)^3 K^2 u' turns each mode into the roots of
s^2 + zeta (l0/cp)^3 lam^2 s - lam = 0. `corner_mode_zeta` takes the eigenvalues of a free
PLATE-particle plate of the scene's material and layout, finds the smallest zeta on a fine log
grid for which no root grows faster than GROWTH_FLOOR (the rounding of the three rigid-body
modes), and returns MARGIN times it: a larger plate's corners need up to 1.3x the analysed
plate's value (36 x 16 particles: 1.29x at nu = 0.3, 0.78x at nu = 0.45), a smaller one more (a
12 x 6 plate 3.5x), so the margin covers bodies from the analysed size up. The growth is a
property of the dimensionless operator: it depends on Poisson's ratio, the plane (strain or
stress), the layout and re, not on the spacing, density or stiffness.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from mpsfdm.shared.lattice import AXES
from scene import Boundaries, Boundary, Geometry, Material, Scene, SceneError

from .bonds import lattice, lattice_bonds
from .lsmps import assemble, free_faces, lsmps_weight

PLATE = {2: (24, 10), 3: (10, 6, 6)}  # particles along x and z (3D: x, y, z) of the analysed free plate
GROWTH_FLOOR = 1e-6     # max Re(s) l0/cp of the rigid-body modes by rounding
MARGIN = 1.5            # the rule's value over the analysed plate's smallest zeta
ZETA_GRID = np.geomspace(1e-5, 0.2, 121)  # up to the config's limit
RULE_GRID = ZETA_GRID[MARGIN * ZETA_GRID <= ZETA_GRID[-1] * (1 + 1e-12)]  # the zetas the rule may scale by its margin


@lru_cache(maxsize=32)
def scaled_spectrum(nu: float, plane: str, layout: str, re: float, dim: int = 2) -> np.ndarray:
    """Eigenvalues of K (l0/cp)^2 of a free PLATE[dim] plate (l0 = 1, unit density and stiffness)."""
    counts = dict(zip(("x", "z") if dim == 2 else ("x", "y", "z"), PLATE[dim]))
    cell = layout == "cell"
    mat = Material(1.0, 1.0, nu, plane)
    lengths = {f"L{a}": float(k - 1 + cell) for a, k in counts.items()}
    free = Boundaries() if dim == 2 else Boundaries(front=Boundary(), back=Boundary())
    scene = Scene(name="corner_modes", material=mat, duration=1.0, boundaries=free, geometry=Geometry(**lengths))
    bonds = lattice_bonds(counts, 1.0, AXES[dim], re)
    x0 = lattice(counts, 1.0, AXES[dim]) + 0.5 * cell
    op = assemble(bonds.indptr, bonds.indices, bonds.r0, lsmps_weight(bonds.dist, re, 1.0), 1.0, mat.lam(dim), mat.mu,
                  mat.rho, free_faces(scene, x0, 1.0, layout=layout))
    n = len(x0)
    K = np.zeros((dim * n, dim * n))
    i_of = np.repeat(np.arange(n), np.diff(bonds.indptr))
    for c in range(dim):
        for e in range(dim):
            np.add.at(K, (dim * i_of + c, dim * bonds.indices + e), op["B"][:, c, e])
            np.add.at(K, (dim * i_of + c, dim * i_of + e), -op["B"][:, c, e])
    return np.linalg.eigvals(K) / mat.cp(dim) ** 2


def growth(lam: np.ndarray, zeta: float) -> float:
    """The fastest growth rate max Re(s) l0/cp of u'' = K u - zeta (l0/cp)^3 K^2 u' over the scaled
    eigenvalues `lam` of K (l0/cp)^2."""
    lam = np.asarray(lam, complex)  # a real spectrum comes back as a real array, whose sqrt of a negative is NaN
    c = zeta * lam ** 2
    root = np.sqrt(c ** 2 + 4 * lam)
    return float(np.maximum(((-c + root) / 2).real, ((-c - root) / 2).real).max())


def served_zeta(nu: float, plane: str, layout: str, re: float, dim: int) -> tuple[float | None, float]:
    """(MARGIN times the smallest zeta of ZETA_GRID that leaves no mode of the analysed plate growing
    faster than GROWTH_FLOOR, or None where that product exceeds the grid's end, the config's limit;
    the fastest growth left at the largest zeta the rule may take, ZETA_GRID[-1] / MARGIN)."""
    lam = scaled_spectrum(round(nu, 12), plane, layout, round(re, 12), dim)
    for zeta in RULE_GRID:
        if growth(lam, zeta) < GROWTH_FLOOR:
            return float(MARGIN * zeta), 0.0
    return None, growth(lam, RULE_GRID[-1])


def corner_mode_zeta(material: Material, layout: str, re: float, dim: int = 2) -> float:
    """The rule's zeta for a material and layout (`served_zeta`); where no zeta the rule may take
    removes the corner modes' growth (lsmps at a high Poisson's ratio: in plane strain from about
    nu = 0.46 in 2D, in 3D above 0.40 on the node layout and 0.38 on the cell one) the body is not served: one line
    naming material.nu, with the other layout when it serves."""
    plane = material.plane if dim == 2 else "strain"
    zeta, left = served_zeta(material.nu, plane, layout, re, dim)
    if zeta is not None:
        return zeta
    other = next(k for k in ("node", "cell") if k != layout)
    fix = f"the {other} layout, which serves it, " if served_zeta(material.nu, plane, other, re, dim)[0] is not None else ""
    raise SceneError("material.nu", f"{material.nu:g}: lsmps's corner modes on the {layout} layout in "
                     f"{'2D plane ' + plane if dim == 2 else '3D'} grow at {left:.2g} cp/l0 under the largest hyperviscosity its rule "
                     f"takes, {ZETA_GRID[-1] / MARGIN:.3g} (mps.modes)", f"use a smaller nu, {fix}another scheme or the FDM")


def hyperviscosity(scene: Scene, config: object) -> float:
    """The run's zeta: config.hyperviscosity when set, else the scene's `corner_mode_zeta` (lsmps;
    the other schemes have no hyperviscosity)."""
    if config.hyperviscosity is not None:
        return float(config.hyperviscosity)
    return corner_mode_zeta(scene.material, config.layout, config.re, scene.dim) if config.scheme == "lsmps" else 0.0
