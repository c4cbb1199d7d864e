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

    rho a = (lam + 2 mu) grad div u - mu curl curl u,   rho a_c = mu sum_e H_c,ee + (lam + mu) sum_e H_e,ce,

linear in the neighbours' differences: a_i = sum_j B_ij (u_j - u_i) + sum_loads g_i T, d x d blocks
B_ij assembled once. 2D and 3D alike: the basis has 5 terms in 2D and 9 in 3D (10 with the constant,
which the differences cancel); a free face constrains d traction components (n and the tangents), a
3D edge or corner the union of its faces' rows, with the dependent rows dropped.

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

COLUMNS = {2: ("x", "z"), 3: ("x", "y", "z")}  # the position columns per dimension


def hessian_pairs(dim: int) -> list[tuple[int, int]]:
    """The Taylor basis's quadratic terms as column pairs (a, b), a <= b: (x x, x z, z z) in 2D,
    (x x, x y, x z, y y, y z, z z) in 3D."""
    return [(a, b) for a in range(dim) for b in range(a, dim)]


def n_taylor(dim: int) -> int:
    """Terms of the second-order Taylor basis without the constant: 5 in 2D, 9 in 3D (the
    constant, the tenth term in 3D, cancels in the neighbours' differences)."""
    return dim + len(hessian_pairs(dim))


def hessian_index(dim: int, a: int, b: int) -> int:
    """The basis index of the Hessian entry H[a, b] (symmetric)."""
    return dim + hessian_pairs(dim).index((min(a, b), max(a, b)))


class Face(NamedTuple):
    """One face of a particle: its outward normal, the traction components it prescribes, and its
    distance from the particle along the normal in units of l0 (0 on the node layout, 1/2 on the
    cell layout). The components: "n" the normal traction, "t" every tangential one, an axis letter
    the tangential one along that axis ("nt" free; "t" or "n" plus axes the free components of a
    driven edge; "" none)."""

    normal: tuple[float, ...]
    components: str
    depth: float = 0.0


def lsmps_weight(dist: np.ndarray, re: float, l0: float) -> np.ndarray:
    """The fits' least-squares weight, the square of the paper's eq. 12 (its first power leaves
    corner modes 6x more unstable: Im omega 1.0e-2 against 1.7e-3 cp/l0 on a free 24 x 10 plate)."""
    return (re * l0 / dist - 1.0) ** 2


def taylor_basis(r: np.ndarray, l0: float) -> np.ndarray:
    """The second-order Taylor basis of each offset r [m] (n, d) in units of l0, (n, n_taylor(d)):
    the offsets, then r_a r_b per hessian_pairs, halved where a = b."""
    s = r / l0
    quad = [s[:, a] * s[:, b] * (0.5 if a == b else 1.0) for a, b in hessian_pairs(r.shape[1])]
    return np.column_stack([s] + quad)


def _tangents(normal: np.ndarray) -> np.ndarray:
    """Unit tangents of a face (d - 1, d): (-n_z, n_x) in 2D; in 3D the orthonormal complement of n."""
    if len(normal) == 2:
        return np.array([[-normal[1], normal[0]]])
    return np.linalg.svd(normal[None, :])[2][1:]


def component_directions(face: Face) -> np.ndarray:
    """The unit directions (rows, d) of the traction components a face prescribes, one per row of
    traction_rows, in its order."""
    n = np.array(face.normal, float)
    out = []
    for ch in face.components:
        if ch == "n":
            out.append(n[None, :])
        elif ch == "t":
            out.append(_tangents(n))
        else:
            out.append(np.eye(len(n))[[COLUMNS[len(n)].index(ch)]])
    return np.concatenate(out + [np.zeros((0, len(n)))])


def traction_rows(face: Face, lam: float, mu: float) -> np.ndarray:
    """Rows c with c . a = (t . sigma(g) n) l0 / mu for the fit's unknowns a (d fits of n_taylor(d)
    terms), one per prescribed direction t (component_directions), with the gradient taken on the
    face, g + H d for a face at d = depth l0 n from the particle (the fit's Taylor expansion, so
    that a face off the particle keeps the fit's order)."""
    n = np.array(face.normal, float)
    dim, nt = len(n), n_taylor(len(n))
    depth = face.depth * n
    # l0 du_c/dx_e on the face as a row over the unknowns: a_c[e] + sum_f H_c[e, f] depth_f
    grad = np.zeros((dim, dim, dim * nt))
    for c in range(dim):
        for e in range(dim):
            grad[c, e, c * nt + e] = 1.0
            for f in range(dim):
                grad[c, e, c * nt + hessian_index(dim, e, f)] += depth[f]
    div = np.einsum("ccr->r", grad)
    # sigma n / mu = (lam/mu) div n + (g + g^T) n
    traction = (lam / mu) * n[:, None] * div[None, :] + np.einsum("cer,e->cr", grad, n) + np.einsum("ecr,e->cr", grad, n)
    return component_directions(face) @ traction


def navier_rows(lam: float, mu: float, dim: int = 2) -> np.ndarray:
    """rho l0^2 a = L . a_fit (d, d n_taylor(d)): Navier's rho a_c = mu sum_e H_c[e, e] + (lam + mu)
    sum_e H_e[c, e] from the fit's Hessian entries."""
    nt = n_taylor(dim)
    L = np.zeros((dim, dim * nt))
    for c in range(dim):
        for e in range(dim):
            L[c, c * nt + hessian_index(dim, e, e)] += mu
            L[c, e * nt + hessian_index(dim, c, e)] += lam + mu
    return L


PARTICLE_CHUNK = 1024  # particles per block of the assembly (bounds its temporaries: ~30 MB in 3D)


def assemble(indptr: np.ndarray, indices: np.ndarray, r0: np.ndarray, w: np.ndarray, l0: float, lam: float,
             mu: float, rho: float, faces: list[tuple[Face, ...]]) -> dict[str, np.ndarray]:
    """The operator's blocks B (bonds, d, d) [1/s^2], the gradient blocks D (bonds, d, d, d) with
    grad u_i[c, e] = sum_j D[c, e, f] (u_j - u_i)_f, and per particle the acceleration per unit
    traction on its face, S (particles, d, d) [m^(d-1)/kg] (zero off the faces); faces[i] holds the
    Faces of particle i; d from r0's columns. Assembled PARTICLE_CHUNK particles at a time."""
    n, dim = len(indptr) - 1, r0.shape[1]
    nu = dim * n_taylor(dim)                                     # the joint unknowns (one fit per component)
    # the traction rows and unit loads of each distinct set of faces (a few: the faces, edges and corners)
    sets = sorted(set(map(tuple, faces)))
    kind_of = np.array([sets.index(f) for f in map(tuple, faces)] if len(sets) > 1 else [0] * n, np.int64)
    rows = [_independent(np.concatenate([traction_rows(face, lam, mu) for face in f] + [np.zeros((0, nu))])) for f in sets]
    loads = [_traction_to_rhs(f, c, lam, mu) * l0 / mu if any(face.components == "nt" for face in f) else None
             for f, c in zip(sets, rows)]
    L = navier_rows(lam, mu, dim) / (rho * l0 * l0)              # acceleration from the fit's unknowns
    B, D = np.empty((len(indices), dim, dim)), np.empty((len(indices), dim * dim, dim))
    S = np.zeros((n, dim, dim))
    for p0 in range(0, n, PARTICLE_CHUNK):
        p = slice(p0, min(n, p0 + PARTICLE_CHUNK))
        b = slice(indptr[p.start], indptr[p.stop])
        local = indptr[p.start:p.stop + 1] - indptr[p.start]
        B[b], D[b], S[p] = _assembled_block(local, r0[b], w[b], l0, L, kind_of[p], rows, loads)
    return {"B": B, "D": D.reshape(-1, dim, dim, dim), "S": S}


def _assembled_block(indptr: np.ndarray, r0: np.ndarray, w: np.ndarray, l0: float, L: np.ndarray, kind_of: np.ndarray,
                     rows: list[np.ndarray], loads: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(B, D, S) of a block of particles with their bonds (indptr local to the block), each
    particle's constraint rows and unit loads those of its set of faces kind_of."""
    n, dim = len(indptr) - 1, r0.shape[1]
    nt = n_taylor(dim)
    nu = dim * nt
    i_of = np.repeat(np.arange(n), np.diff(indptr))
    basis = taylor_basis(r0, l0)
    P = basis * w[:, None]                                       # w p per bond
    counts = np.diff(indptr)
    if not counts.all():
        raise ValueError("a particle without bonds has no fit")
    A = np.add.reduceat(P[:, :, None] * basis[:, None, :], indptr[:-1], axis=0)  # rows are contiguous (CSR)
    # one KKT system per particle: the fits' normal equations and its faces' traction rows
    kmax = max(len(rows[k]) for k in np.unique(kind_of))
    KKT = np.zeros((n, nu + kmax, nu + kmax))
    for c in range(dim):
        KKT[:, c * nt:(c + 1) * nt, c * nt:(c + 1) * nt] = A
    for k in np.unique(kind_of):
        at, c = kind_of == k, rows[k]
        m = len(c)
        KKT[at, nu:nu + m, :nu], KKT[at, :nu, nu:nu + m] = c, c.T
        KKT[at, nu + m:, nu + m:] = np.eye(kmax - m)  # unused multipliers: 1 * lambda = 0
    inv = np.linalg.inv(KKT)
    M = inv[:, :nu, :nu]                                         # a = M b, b = (sum_j w p du_c)_c
    grad_rows = [c * nt + e for c in range(dim) for e in range(dim)]  # grad u [c, e] = a[c nt + e] / l0
    # per particle and input component f: the acceleration and gradient maps of b_f
    LM = np.einsum("cu,nuv->ncv", L, M).reshape(n, dim, dim, nt)
    GM = M[:, grad_rows, :].reshape(n, dim * dim, dim, nt) / l0
    # per particle its bonds' P padded to the longest row, then batched products (no per-bond gather of the maps)
    slot = np.arange(len(P)) - indptr[i_of]
    padded = np.zeros((n, counts.max(), nt))
    padded[i_of, slot] = P
    B = np.matmul(padded, LM.reshape(n, dim * dim, nt).transpose(0, 2, 1))[i_of, slot].reshape(-1, dim, dim)
    D = np.matmul(padded, GM.reshape(n, dim ** 3, nt).transpose(0, 2, 1))[i_of, slot].reshape(-1, dim * dim, dim)
    # a unit traction component on the face: right sides t l0 / mu on its rows (k, d); a = Mt (right sides)
    S = np.zeros((n, dim, dim))
    for k in np.unique(kind_of):
        if loads[k] is not None:
            at = kind_of == k
            S[at] = np.einsum("cu,nuk,kd->ncd", L, inv[at, :nu, nu:nu + len(loads[k])], loads[k])
    return B, D, S


def _independent(c: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning the constraint rows c (a corner's rows are dependent)."""
    if not len(c):
        return c
    _, s, vt = np.linalg.svd(c, full_matrices=False)
    return vt[s > 1e-10 * s[0]]


def _traction_to_rhs(faces: list, basis_rows: np.ndarray, lam: float, mu: float) -> np.ndarray:
    """(k, d): the right sides of the orthonormalised constraint rows per unit traction component
    of a load on the particle's first free face (every traction component prescribed)."""
    loaded = next((k for k, face in enumerate(faces) if face.components == "nt"), None)
    raw = np.concatenate([traction_rows(face, lam, mu) for face in faces])
    per = np.concatenate([component_directions(face) * (k == loaded) for k, face in enumerate(faces)])
    coef, *_ = np.linalg.lstsq(raw.T, basis_rows.T, rcond=None)  # basis_rows = coef.T @ raw
    return coef.T @ per


def release_times(scene: Scene) -> list[float]:
    """The times [s] at which driven edges with after = "free" turn traction-free, ascending."""
    cp = scene.material.cp(scene.dim)
    return sorted({b.wavelet.end_time(cp) for _, b in scene.edges() if b.kind == "driven" and b.after == "free"})


def free_faces(scene: Scene, x0: np.ndarray, l0: float, t: float = 0.0, layout: str = "node",
               width: int = 0) -> list[tuple[Face, ...]]:
    """Per particle, the Faces of the box edges (3D: faces) it serves at time t. Node layout: the
    particles on an edge, with the components it prescribes: "nt" free (a drive released after its
    wavelet ended before t included), the free components of a driven edge ("t" driven normally;
    "n" and the other tangent's axis driven tangentially), "" where every component is prescribed.
    Cell layout: the outer row l0/2 inside each free edge, at depth 1/2 (driven and fixed edges act
    through their ghost rows, mps.layout). A symmetry edge has no face (its mirror
    rows continue the body, mps.edges); an absorbing edge's layer, `width` rows, ends in a free face."""
    L = {"x": scene.geometry.Lx, "y": scene.geometry.Ly, "z": scene.geometry.Lz}
    columns = COLUMNS[scene.dim]
    cp = scene.material.cp(scene.dim)
    depth = 0.5 if layout == "cell" else 0.0
    out = [()] * len(x0)  # one shared empty tuple: a particle without faces costs a pointer
    for name, b in scene.edges():
        axis, side = EDGES[name]
        normal = tuple(float((2 * side - 1) * (a == axis)) for a in columns)
        released = b.kind == "driven" and b.after == "free" and t > b.wavelet.end_time(cp)
        if b.kind in ("free", "absorbing") or released:
            comps = "nt"
        elif layout == "cell" or b.kind == "symmetry":
            continue
        elif b.kind == "driven" and b.others == "free":
            driven = b.driven_axis(axis)
            comps = "t" if driven == axis else "n" + "".join(a for a in columns if a not in (axis, driven))
        else:
            comps = ""
        beyond = width if b.kind == "absorbing" else 0  # the layer's outer end
        at = side * L[axis] + (2 * side - 1) * (beyond - depth) * l0
        for i in np.flatnonzero(np.isclose(x0[:, columns.index(axis)], at, atol=1e-9 * l0)):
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


def node_volumes(faces: list, l0: float, dim: int = 2) -> np.ndarray:
    """The particles' volumes [m^d; per unit thickness in 2D]: on the node layout the nodes'
    trapezoidal l0^d / 2^(faces through the node); on the cell layout the cells' l0^d (a face at
    depth 1/2 bounds the cell)."""
    return l0 ** dim * 0.5 ** np.array([sum(face.depth == 0.0 for face in f) if f else 0 for f in faces], float)
