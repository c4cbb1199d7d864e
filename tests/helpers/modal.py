"""lsmps operators for the tests, from their blocks: a body's operator on its lattice, its action,
and its exact modal analysis (the corner-mode tests)."""
import numpy as np

from mps.bonds import lattice, lattice_bonds
from mps.lsmps import assemble, free_faces
from mpsfdm.shared.lattice import AXES
from scene import Boundaries, Geometry, Scene


def lsmps_body(counts: dict, l0: float, material, layout: str, edges: dict, name: str = "lsmps_body"):
    """(scene, bonds, x0, faces, operator blocks) of a free-standing body of `counts` particles per
    axis ("x", "z"[, "y"]) with the given edges: on the nodes of a body (n - 1) l0 a side, or at
    the cell centres of a body n l0 a side."""
    dim = len(counts)
    cell = layout == "cell"
    scene = Scene(name=name, material=material, duration=1.0, boundaries=Boundaries(**edges),
                  geometry=Geometry(**{f"L{a}": (k - 1 + cell) * l0 for a, k in counts.items()}))
    b = lattice_bonds(counts, l0, AXES[dim], 2.1)
    x0 = lattice(counts, l0, AXES[dim]) + 0.5 * cell * l0
    faces = free_faces(scene, x0, l0, layout=layout)
    op = assemble(b.indptr, b.indices, b.r0, (2.1 * l0 / b.dist - 1.0) ** 2, l0, material.lam(dim), material.mu,
                  material.rho, faces)
    return scene, b, x0, faces, op


def apply_blocks(b, blocks: np.ndarray, u: np.ndarray) -> np.ndarray:
    """sum_j blocks_ij (u_j - u_i) per particle."""
    i_of = np.repeat(np.arange(len(u)), np.diff(b.indptr))
    out = np.zeros((len(u),) + blocks.shape[1:-1])
    np.add.at(out, i_of, np.einsum("b...e,be->b...", blocks, u[b.indices] - u[i_of]))
    return out


def operator_eigenvalues(bonds, B: np.ndarray) -> np.ndarray:
    """Eigenvalues of the dense operator K of the per-bond blocks B (bonds, d, d) over the CSR
    `bonds` (a_i = sum_j B_ij (u_j - u_i))."""
    d = B.shape[1]
    n = len(bonds.indptr) - 1
    K = np.zeros((d * n, d * n))
    i_of = np.repeat(np.arange(n), np.diff(bonds.indptr))
    for c in range(d):
        for e in range(d):
            np.add.at(K, (d * i_of + c, d * bonds.indices + e), B[:, c, e])
            np.add.at(K, (d * i_of + c, d * i_of + e), -B[:, c, e])
    return np.linalg.eigvals(K)


def damped_growth(lam: np.ndarray, zeta: float, l0: float, cp: float) -> float:
    """max Re(s) l0 / cp over the modes of u'' = K u - zeta (l0/cp)^3 K^2 u' for the eigenvalues
    `lam` of K: each gives s^2 + zeta' lam^2 s - lam = 0."""
    lam = np.asarray(lam, complex)
    c = zeta * (l0 / cp) ** 3 * lam ** 2
    roots = np.concatenate([(-c + s * np.sqrt(c ** 2 + 4 * lam)) / 2 for s in (1, -1)])
    return float(roots.real.max()) * l0 / cp
