"""LSMPS for small-strain elastodynamics (Tamai and Koshizuka 2014, Comp. Part. Mech. 1:277): the
particle operator of the Navier equations by weighted least squares on a second-order Taylor
expansion, with the traction condition of a free face imposed inside that face's particles' fit.

Per particle i and displacement component c, the neighbours' differences are fitted,

    u_c(x_j) - u_c(x_i) ~ g_c . r_ij + 1/2 r_ij^T H_c r_ij,      r_ij = x_j - x_i,

minimising sum_j w_ij (residual)^2 with the MPS weight w = (re l0 / |r| - 1)^2 (eq. 3 of the paper,
here only a least-squares weight). On a particle of a free face with outward normal n the fit is
constrained to the face's traction, sigma(g) n = T (zero, or a surface load), sigma(g) = lam tr(g)
I + mu (g + g^T): a Lagrange-multiplier (KKT) system per particle, two rows per free face (one,
the shear, on a face whose normal motion is prescribed), dependent rows of a corner dropped. The
fit is exact for quadratic fields (that satisfy the constraint) on every particle, so the Hessian
is first-order accurate on one-sided neighbourhoods and second-order inside, and the scheme is
second order overall (a boundary closure one order below the interior keeps the global order).
The acceleration is Navier's,

    rho a = (lam + 2 mu) grad div u - mu curl curl u
          = ((lam + 2 mu) H_x,xx + mu H_x,zz + (lam + mu) H_z,xz,  (lam + 2 mu) H_z,zz + mu H_z,xx + (lam + mu) H_x,xz),

linear in the neighbours' differences: a_i = sum_j B_ij (u_j - u_i) + sum_loads g_i T, 2 x 2 blocks B_ij assembled once.

The operator K (a = K u) is not symmetric. On a lattice strip its spectrum is real; at corners a
few surface modes are weakly unstable (Im omega up to 2e-3 cp/l0), so the scheme adds the
hyperviscosity -zeta (l0/cp)^3 K^2 v, an O(h^3) damping per period that removes them, zeta from the
spectrum of K for the scene's material and layout (mps.modes: 0.0027 at nu = 0.3, 0.074 at 0.45).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mpsfdm.shared.cracks import CrackNodes
from scene import EDGES, Scene

from .cracks import face_copies

N_TAYLOR = 5  # (r_x, r_z, r_x^2/2, r_x r_z, r_z^2/2), each in units of l0


class Face(NamedTuple):
    """One face of a particle: its outward normal, the traction components it prescribes ("nt"
    free, "t" or "n" the free component of a driven edge, "" none), and its distance from the
    particle along the normal in units of l0 (0 on the node layout, 1/2 on the cell layout)."""

    normal: tuple[float, float]
    components: str
    depth: float = 0.0


def lsmps_weight(dist: np.ndarray, re: float, l0: float) -> np.ndarray:
    """The fits' least-squares weight, the square of the paper's eq. 12 (its first power leaves
    corner modes 6x more unstable: Im omega 1.0e-2 against 1.7e-3 cp/l0 on a free 24 x 10 plate)."""
    return (re * l0 / dist - 1.0) ** 2


def taylor_basis(r: np.ndarray, l0: float) -> np.ndarray:
    """The second-order Taylor basis of each offset r [m] (n, 2) in units of l0, (n, 5)."""
    rx, rz = r[:, 0] / l0, r[:, 1] / l0
    return np.column_stack([rx, rz, 0.5 * rx * rx, rx * rz, 0.5 * rz * rz])


def traction_rows(face: Face, lam: float, mu: float) -> np.ndarray:
    """Rows c with c . a = (sigma(g) n) l0 / mu for the fit's unknowns a = (x fit, z fit) (10): the
    traction's components along the normal ("n") and the tangent ("t") that a face prescribes, with
    the gradient taken on the face, g + H d for a face at d = depth l0 n from the particle (the
    fit's Taylor expansion, so that a face off the particle keeps the fit's order)."""
    nx, nz = face.normal
    dx, dz = face.depth * nx, face.depth * nz
    # l0 times du_c/dx and du_c/dz on the face from the fit of component c (offset 0 for x, 5 for z):
    # a[0] + a[2] dx + a[3] dz and a[1] + a[3] dx + a[4] dz in units of l0
    ddx, ddz = np.zeros(5), np.zeros(5)
    ddx[[0, 2, 3]] = (1.0, dx, dz)
    ddz[[1, 3, 4]] = (1.0, dx, dz)
    zero = np.zeros(5)
    uxx, uxz = np.concatenate([ddx, zero]), np.concatenate([ddz, zero])
    uzx, uzz = np.concatenate([zero, ddx]), np.concatenate([zero, ddz])
    lam_, l2m = lam / mu, (lam + 2 * mu) / mu
    tx = (l2m * nx) * uxx + (lam_ * nx) * uzz + nz * (uxz + uzx)
    tz = nx * (uxz + uzx) + (lam_ * nz) * uxx + (l2m * nz) * uzz
    components = face.components
    rows = []
    if "n" in components:
        rows.append(nx * tx + nz * tz)
    if "t" in components:
        rows.append(-nz * tx + nx * tz)
    return np.array(rows).reshape(-1, 10)


def assemble(indptr: np.ndarray, indices: np.ndarray, r0: np.ndarray, w: np.ndarray, l0: float, lam: float,
             mu: float, rho: float, faces: list[tuple[Face, ...]]) -> dict[str, np.ndarray]:
    """The operator's blocks B (bonds, 2, 2) [1/s^2], the gradient blocks D (bonds, 2, 2, 2) with
    grad u_i[c, d] = sum_j D[c, d, e] (u_j - u_i)_e, and per particle the acceleration per unit
    traction on its face, S (particles, 2, 2) [m^2/kg] (zero off the faces); faces[i] holds the
    Faces of particle i."""
    n = len(indptr) - 1
    i_of = np.repeat(np.arange(n), np.diff(indptr))
    P = taylor_basis(r0, l0) * w[:, None]                        # w p per bond
    A = np.zeros((n, N_TAYLOR, N_TAYLOR))
    np.add.at(A, i_of, P[:, :, None] * taylor_basis(r0, l0)[:, None, :])
    # joint unknowns (x fit, z fit); one KKT system per particle with its traction rows, formed once
    # per distinct set of faces (a few: the edges and corners)
    kinds = {f: _independent(np.concatenate([traction_rows(face, lam, mu) for face in f] + [np.zeros((0, 10))]))
             for f in set(map(tuple, faces))}
    rows = [kinds[tuple(f)] for f in faces]
    kmax = max((len(c) for c in rows), default=0)
    size = 2 * N_TAYLOR + kmax
    KKT = np.zeros((n, size, size))
    KKT[:, :N_TAYLOR, :N_TAYLOR] = A
    KKT[:, N_TAYLOR:2 * N_TAYLOR, N_TAYLOR:2 * N_TAYLOR] = A
    for i, c in enumerate(rows):
        k = len(c)
        KKT[i, 10:10 + k, :10], KKT[i, :10, 10:10 + k] = c, c.T
        KKT[i, 10 + k:, 10 + k:] = np.eye(kmax - k)  # unused multipliers: 1 * lambda = 0
    inv = np.linalg.inv(KKT)
    M = inv[:, :10, :10]                                          # a = M b
    Mt = inv[:, :10, 10:]                                         # a = Mt d, d = the constraints' right sides
    # per bond: a = M_i (b_x, b_z), b_c = sum_j w p_j du_c  ->  da/d(du_x) = M_i[:, :5] w p, da/d(du_z) = M_i[:, 5:] w p
    cx = np.einsum("bkl,bl->bk", M[i_of, :, :N_TAYLOR], P)
    cz = np.einsum("bkl,bl->bk", M[i_of, :, N_TAYLOR:], P)
    L = navier_rows(lam, mu) / (rho * l0 * l0)                   # acceleration from a (2, 10)
    B = np.stack([np.stack([cx @ L[0], cz @ L[0]], -1), np.stack([cx @ L[1], cz @ L[1]], -1)], 1)
    G = np.array([[0, 1], [5, 6]])                                # grad u [c, d] = a[G[c, d]] / l0
    D = np.stack([cx[:, G], cz[:, G]], -1) / l0
    S = np.zeros((n, 2, 2))
    # a unit traction component on the face: d = t l0 / mu on its rows, (k, 2) per distinct set of faces
    loads = {f: _traction_to_rhs(f, kinds[f], lam, mu) * l0 / mu for f in kinds if any(face.components == "nt" for face in f)}
    for i, f in enumerate(faces):
        T = loads.get(tuple(f))
        if T is not None:
            S[i] = L @ (Mt[i, :, :len(T)] @ T)
    return {"B": B, "D": D, "S": S}


def navier_rows(lam: float, mu: float) -> np.ndarray:
    """rho l0^2 a = L . a_fit: the Navier acceleration from the fit's unknowns (Hessian entries a[2:5], a[7:10])."""
    L = np.zeros((2, 10))
    L[0, [2, 4, 8]] = (lam + 2 * mu, mu, lam + mu)
    L[1, [9, 7, 3]] = (lam + 2 * mu, mu, lam + mu)
    return L


def _independent(c: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning the constraint rows c (a corner's rows are dependent)."""
    if not len(c):
        return c
    _, s, vt = np.linalg.svd(c, full_matrices=False)
    return vt[s > 1e-10 * s[0]]


def _traction_to_rhs(faces: list, basis_rows: np.ndarray, lam: float, mu: float) -> np.ndarray:
    """(k, 2): the right sides of the orthonormalised constraint rows per unit traction component
    (x, z) of a load on the particle's first free face (both traction components prescribed)."""
    raw, per = [], []
    loaded = next((k for k, face in enumerate(faces) if face.components == "nt"), None)
    for k, face in enumerate(faces):
        for c, row in zip(face.components, traction_rows(face, lam, mu)):
            raw.append(row)
            nx, nz = face.normal
            per.append(([nx, nz] if c == "n" else [-nz, nx]) if k == loaded else [0.0, 0.0])
    coef, *_ = np.linalg.lstsq(np.array(raw).T, basis_rows.T, rcond=None)  # basis_rows = coef.T @ raw
    return coef.T @ np.array(per)


def release_times(scene: Scene) -> list[float]:
    """The times [s] at which driven edges with after = "free" turn traction-free, ascending."""
    cp = scene.material.cp(scene.dim)
    return sorted({b.wavelet.end_time(cp) for _, b in scene.edges() if b.kind == "driven" and b.after == "free"})


def free_faces(scene: Scene, x0: np.ndarray, l0: float, t: float = 0.0, layout: str = "node",
               width: int = 0) -> list[tuple[Face, ...]]:
    """Per particle, the Faces of the box edges it serves at time t. Node layout: the particles on
    an edge, with the components it prescribes: "nt" free (a drive released after its wavelet ended
    before t included), "t" or "n" the free component of a driven edge, "" where every component
    is prescribed. Cell layout: the outer row l0/2 inside each free edge, at depth 1/2 (driven and
    fixed edges act through their ghost rows, mps.layout). A symmetry edge has no face (its mirror
    rows continue the body, mps.edges); an absorbing edge's layer, `width` rows, ends in a free face."""
    L = {"x": scene.geometry.Lx, "z": scene.geometry.Lz}
    col = {"x": 0, "z": 1}
    cp = scene.material.cp(scene.dim)
    depth = 0.5 if layout == "cell" else 0.0
    out = [()] * len(x0)  # one shared empty tuple: a particle without faces costs a pointer
    for name, b in scene.edges():
        axis, side = EDGES[name]
        normal = tuple(float((2 * side - 1) * (a == axis)) for a in ("x", "z"))
        released = b.kind == "driven" and b.after == "free" and t > b.wavelet.end_time(cp)
        if b.kind in ("free", "absorbing") or released:
            comps = "nt"
        elif layout == "cell" or b.kind == "symmetry":
            continue
        elif b.kind == "driven" and b.others == "free":
            comps = "t" if b.driven_axis(axis) == axis else "n"
        else:
            comps = ""
        beyond = width if b.kind == "absorbing" else 0  # the layer's outer end
        at = side * L[axis] + (2 * side - 1) * (beyond - depth) * l0
        for i in np.flatnonzero(np.isclose(x0[:, col[axis]], at, atol=1e-9 * l0)):
            out[i] += (Face(normal, comps, depth),)
    return out


def crack_faces(faces: list, cracks: list[CrackNodes], x0: np.ndarray, n_lattice: int, l0: float) -> None:
    """Add the crack faces to `faces` (from free_faces): on each duplicated node the lattice particle
    keeps the + face, whose outward normal points down the crack normal, and its copy (appended
    after the lattice, mps.cracks.face_copies, in crack order) the - face, pointing up; both
    traction-free. A tip stays one particle without a face (the material closes there)."""
    start = n_lattice
    for c in cracks:
        plus = face_copies(x0[:n_lattice], [c], l0)
        up = tuple(float(a == c.normal) for a in ("x", "z"))
        down = tuple(-v for v in up)
        for k, i in enumerate(plus):
            faces[i] += (Face(down, "nt"),)
            faces[start + k] += (Face(up, "nt"),)
        start += len(plus)


def node_volumes(faces: list, l0: float) -> np.ndarray:
    """The particles' volumes [m^2 per unit thickness]: on the node layout the nodes' trapezoidal
    l0^2 / 2^(edges through the node); on the cell layout the cells' l0^2 (a face at depth 1/2
    bounds the cell)."""
    return l0 * l0 * 0.5 ** np.array([sum(face.depth == 0.0 for face in f) if f else 0 for f in faces], float)
