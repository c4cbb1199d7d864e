"""The exact modal analysis of an lsmps operator, built from its blocks (for the corner-mode tests)."""
import numpy as np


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
    c = zeta * (l0 / cp) ** 3 * lam ** 2
    roots = np.concatenate([(-c + s * np.sqrt(c ** 2 + 4 * lam)) / 2 for s in (1, -1)])
    return float(roots.real.max()) * l0 / cp
