"""The lsmps scheme (mps.lsmps's fits) as a registered scheme, its operator on the particle lattice.

The operator K (a = K u) is assembled once per stage of the edges, in float64, as a constant
stencil of d x d blocks per neighbour offset for the particles whose neighbourhood is complete and
that have no face (one fit serves them all), and rows of their own for the others: the particles
within reach of the lattice's box and those next to a crack (mps.bonds.frame_bonds and own_rows
hold only these rows). The passes (mps._lsmps) apply both; the bond-list operator over every
particle is the reference the tests hold this one to (mps._reference.BondListOperator).
"""
from __future__ import annotations

import numpy as np
from scipy import sparse

from . import _lsmps, _stencil
from .bonds import Bonds
from .lsmps import assemble, lsmps_weight, node_volumes
from .schemes import Scheme, register
from .state import Particles


def interior_blocks(run: Particles, re: float) -> dict[str, np.ndarray]:
    """The operator's and the gradient's blocks per stencil offset of a particle with a complete
    neighbourhood and no face (B (K, d, d), D (K, d, d, d)), in float64."""
    off = run.stencil.off
    r0 = off[:, ::-1] * run.l0                         # (dz, dx) or (dz, dy, dx) offsets -> (x, z) or (x, y, z) columns
    dist = np.sqrt((r0 ** 2).sum(1))
    K = len(off)
    return assemble(np.array([0, K]), np.arange(K), r0, lsmps_weight(dist, re, run.l0), run.l0, run.lam, run.mu,
                    run.rho, [[]])


def even_half(off: np.ndarray, B: np.ndarray, dtype: np.typing.DTypeLike) -> tuple[np.ndarray, np.ndarray | None]:
    """(the forward offsets' indices, their blocks (B_k + B_-k)/2) when the interior stencil is even
    (B_-k = B_k to 1e-12 of the largest block: K holds only second derivatives, and the lattice's
    neighbourhood is symmetric), else (those indices, None). The mirror of offset k is offset K-1-k
    (the offsets are sorted by flat index and symmetric)."""
    flat = off @ np.cumprod((1,) + (10 ** 6,) * (off.shape[1] - 1))[::-1]
    forward = np.flatnonzero(flat > 0)
    mirror = len(off) - 1 - forward
    if not np.array_equal(off[mirror], -off[forward]):
        return forward, None
    if np.abs(B[mirror] - B[forward]).max() > 1e-12 * np.abs(B).max():
        return forward, None
    return forward, np.ascontiguousarray(0.5 * (B[forward] + B[mirror]), dtype=dtype)


class LatticeOperator:
    """K and the fits' displacement gradient of one stage of the edges: the interior stencil's
    blocks (shared by every stage) and the own rows' blocks, with each own particle's acceleration
    per unit face traction (S, zero off the faces)."""

    def __init__(self, run: Particles, interior: dict[str, np.ndarray], faces: list, re: float):
        b, st = run.bonds, run.stencil
        dtype, self.dim = run.pos.dtype, run.dim
        self.own = np.flatnonzero(np.diff(b.indptr)).astype(np.int64)
        faced = np.flatnonzero([bool(f) for f in faces])
        if not np.isin(faced, self.own).all():
            raise AssertionError("a particle with a face has no row of its own")
        # own particles with the same faces and the same neighbours at the same offsets have the
        # same fit: each such kind (a face away from its edges, an edge away from its corners, ...)
        # is assembled and stored once, its rows as neighbour offsets j - i
        reps, self.kind = row_kinds(b, self.own, faces, run.l0)
        rep = self.own[reps]
        counts = b.indptr[rep + 1] - b.indptr[rep]
        self.kind_indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        bond = np.repeat(b.indptr[rep] - self.kind_indptr[:-1], counts) + np.arange(self.kind_indptr[-1])
        self.kind_offsets = (b.indices[bond] - np.repeat(rep, counts)).astype(np.int64)
        op = assemble(self.kind_indptr, self.kind_offsets, b.r0[bond], lsmps_weight(b.dist[bond], re, run.l0), run.l0,
                      run.lam, run.mu, run.rho, [faces[i] for i in rep])
        self.shape = (st.nz, st.nx) if self.dim == 2 else (st.nz, st.ny, st.nx)
        self.off = st.off
        self.reach = int(np.abs(st.off).max())
        d = self.dim
        self.B, self.B_own = interior["B"].astype(dtype), op["B"].astype(dtype)
        self.D, self.D_own = interior["D"].reshape(-1, d * d, d), op["D"].reshape(-1, d * d, d)
        forward, self.B_even = even_half(st.off, interior["B"], dtype)
        self.off_forward = np.ascontiguousarray(st.off[forward])
        self.S_own = op["S"]
        # the own particles as runs of consecutive particles of one kind (a face's row along x): start, length, kind
        cut = np.flatnonzero((np.diff(self.own) != 1) | (np.diff(self.kind) != 0)) + 1
        first = np.concatenate([[0], cut]).astype(np.int64)[:len(self.own)]
        self.runs = (self.own[first], np.diff(np.concatenate([first, [len(self.own)]])).astype(np.int64), self.kind[first])
        self._listed: dict[bytes, tuple] = {}  # curl_rows per particle list (the receivers')

    def _blocks(self, y: np.ndarray, blocks: np.ndarray, own_blocks: np.ndarray, out: np.ndarray, even: bool = False) -> None:
        """out = the stencil's and the own rows' blocks applied to the rows y (d, n); even: blocks
        are the forward half of an even stencil (self.B_even)."""
        kernel = _lsmps.stencil_blocks_2d if self.dim == 2 else _lsmps.stencil_blocks_3d
        off = self.off_forward if even else self.off
        kernel(y, *self.shape, off, self.reach, blocks, even, *self.runs, self.kind_indptr, self.kind_offsets, own_blocks, out)

    def apply(self, y: np.ndarray, out: np.ndarray) -> None:
        """out (n, d) = K y: accelerations from a displacement-like field given as rows y (d, n), in the state's dtype."""
        if self.B_even is not None:
            self._blocks(y, self.B_even, self.B_own, out, even=True)
        else:
            self._blocks(y, self.B, self.B_own, out)

    def gradient(self, u: np.ndarray) -> np.ndarray:
        """grad u per particle (n, d, d), [c, e] = d u_c / d x_e, of a float64 displacement given as rows u (d, n)."""
        g = np.zeros((u.shape[1], self.dim ** 2))
        self._blocks(u, self.D, self.D_own, g)
        return g.reshape(-1, self.dim, self.dim)

    def rows_of(self, at: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(indptr, indices, gradient blocks) of the listed lattice particles' rows: an own
        particle's own, any other's the stencil's offsets (for curl_rows)."""
        k = np.searchsorted(self.own, at)
        mine = (k < len(self.own)) & (self.own[np.minimum(k, len(self.own) - 1)] == at)
        flat = self.off @ np.cumprod((1,) + self.shape[:0:-1])[::-1]
        rows = lambda q: slice(self.kind_indptr[self.kind[q]], self.kind_indptr[self.kind[q] + 1])
        parts = [(i + self.kind_offsets[rows(q)], self.D_own[rows(q)]) if m else (i + flat, self.D)
                 for i, q, m in zip(at, k, mine)]
        counts = [len(ix) for ix, _ in parts]
        return (np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
                np.concatenate([ix for ix, _ in parts] + [np.zeros(0, np.int64)]).astype(np.int64),
                np.concatenate([blk for _, blk in parts] + [np.zeros((0, self.dim ** 2, self.dim))]))

    def curl_rows(self, at: np.ndarray) -> tuple[np.ndarray, sparse.csr_matrix]:
        """(read, M): curl u of the listed particles is M @ (u[read]).ravel(), u = pos - x0; M has a row
        per particle in 2D (d u_z/dx - d u_x/dz) and three in 3D, from the fits' gradient rows combined
        once per list (the receivers sample it every few steps)."""
        key = at.tobytes()
        if key not in self._listed:
            indptr, indices, D = self.rows_of(at)  # D (bonds, d * d, d): [c * d + e] = d u_c / d x_e
            d = self.dim
            pairs = [(1, 0, 0, 1)] if d == 2 else [(2, 1, 1, 2), (0, 2, 2, 0), (1, 0, 0, 1)]
            C = np.stack([D[:, a * d + b] - D[:, c * d + e] for a, b, c, e in pairs], 1)  # (bonds, k, d)
            owner = np.repeat(np.arange(len(at)), np.diff(indptr))
            read, col = np.unique(np.concatenate([at, indices]), return_inverse=True)
            i_col, j_col = col[:len(at)][owner], col[len(at):]
            k = len(pairs)
            rows = np.broadcast_to((owner * k)[:, None, None] + np.arange(k)[None, :, None], C.shape)
            comp = np.arange(d)[None, None, :]
            # (u_j - u_i) per bond: +C at j's component column, -C at i's
            cols = np.concatenate([(j_col[:, None, None] * d + comp), (i_col[:, None, None] * d + comp)])
            M = sparse.csr_matrix((np.concatenate([C, -C]).ravel(), (np.concatenate([rows, rows]).ravel(),
                                   np.broadcast_to(cols, (2 * len(C), k, d)).ravel())), shape=(len(at) * k, len(read) * d))
            self._listed[key] = (read, M)
        return self._listed[key]

    def traction_response(self, i: int) -> np.ndarray:
        """Particle i's acceleration per unit traction on its face (d, d) [m^(d-1)/kg]; zero off the faces."""
        k = np.searchsorted(self.own, i)
        return self.S_own[self.kind[k]] if k < len(self.own) and self.own[k] == i else np.zeros((self.dim, self.dim))


def row_kinds(bonds: Bonds, own: np.ndarray, faces: list, l0: float) -> tuple[np.ndarray, np.ndarray]:
    """(one representative per kind, as positions in `own`; the kind of every own particle): own
    particles of one kind have the same faces and the same rows, neighbour offsets j - i and
    reference vectors r0 in the same order, hence the same fit (r0 compared in half spacings, as
    the lattice's offsets are whole ones whatever the rounding of the positions)."""
    seen: dict[tuple, int] = {}
    kind = np.empty(len(own), np.int32)
    reps = []
    steps = np.rint(2.0 * bonds.r0 / l0).astype(np.int64)
    for p, i in enumerate(own):
        rows = slice(bonds.indptr[i], bonds.indptr[i + 1])
        key = (faces[i], (bonds.indices[rows] - i).tobytes(), steps[rows].tobytes())
        k = seen.setdefault(key, len(seen))
        if k == len(reps):
            reps.append(p)
        kind[p] = k
    return np.array(reps, np.int64), kind


@register("lsmps")
class LSMPS(Scheme):
    """Least-squares MPS for small-strain elastodynamics (Tamai and Koshizuka 2014; mps.lsmps): the
    Navier operator from a second-order least-squares fit per particle, the free faces' traction in
    their particles' fits, and the hyperviscosity -zeta (l0/cp)^3 K^2 v (config.hyperviscosity).
    A linear operator on the displacement, assembled once per stage; the particles carry no rotation."""

    dims, layers, lattice_bound, faces, layouts, hyperviscous = (2, 3), False, False, True, ("node", "cell"), True
    lattice_passes, stencil_rows, frame_rows, cut_rows, rotates = True, True, {}, (), False
    # peak run memory per particle (measured as Scheme.bytes_per_particle, float64, make bench's scaling rows):
    # 2D 162-189 B at 6.4e5-4.1e7 particles (the whole bond list and per-particle fits took 11.5 kB); 3D 185 B per
    # particle and 2.8 kB more per particle within reach of the box (its rows' bonds), fitted to the rows at 54^3 to
    # 345^3 (792 to 296 B per particle overall; every row within 5 % of the fit); the own rows' blocks are stored
    # once per kind of row
    bytes_per_particle = {2: 180, 3: 185}
    frame_bytes_per_particle = {3: 2790}

    def __init__(self, run: Particles, re: float, hourglass: float, literal_pressure: bool, hyperviscosity: float = 0.0):
        super().__init__(run, re, hourglass, literal_pressure, hyperviscosity)
        self.l0 = run.l0
        dtype = run.pos.dtype
        interior = interior_blocks(run, re)
        # one operator per stage of the edges: from t = 0, and after each release of a drive to free
        self.stages = [(t, LatticeOperator(run, interior, faces, re))
                       for t, faces in [(-np.inf, run.faces)] + list(run.released_faces or [])]
        self.op = self.stages[0][1]
        cp = np.sqrt((run.lam + 2 * run.mu) / run.rho)
        self.zeta = run.real(hyperviscosity * (run.l0 / cp) ** 3)
        self.rows = np.zeros((run.dim, len(run.pos)), dtype)  # the operand as the stencil's rows: v, then u - zeta' K v
        self.x0 = run.x0.astype(dtype, copy=False)  # the positions start as these, so pos - x0 is the displacement
        # the strain energy's weight per particle: its node's trapezoidal volume times its share of the body
        self.energy_weight = node_volumes(run.faces, run.l0, run.dim) * (1.0 if run.share is None else run.share)
        self.dim = run.dim

    def at_time(self, t: float) -> None:
        """The operator of the edges' stage at time t (a drive released to free changes its faces' fits)."""
        if len(self.stages) > 1:  # a released drive: otherwise the one operator stays
            self.op = [op for t0, op in self.stages if t > t0][-1]

    def pressures(self, run: Particles) -> None:
        """K v into run.acc, the hyperviscosity's operand (the strain energy reads the fits' gradients
        itself). acc holds it until the force pass overwrites it: one state-sized array fewer in the
        step's traffic, which at 2.8e5 particles then fits the L3 cache."""
        (_stencil.field_rows_2d if self.dim == 2 else _lsmps.field_rows_3d)(run.vel, self.rows)
        self.op.apply(self.rows, run.acc)

    def forces(self, run: Particles) -> None:
        """a = K (u - zeta' K v), K v read from run.acc (the pressure pass's); alpha stays zero."""
        kernel = _lsmps.damped_displacement_rows_2d if self.dim == 2 else _lsmps.damped_displacement_rows_3d
        kernel(run.pos, self.x0, run.acc, self.zeta, self.rows)
        self.op.apply(self.rows, run.acc)

    def gradient(self, run: Particles) -> np.ndarray:
        """grad u per particle (n, d, d), [c, e] = d u_c / d x_e, from the same fits, in double."""
        return self.op.gradient(np.ascontiguousarray((run.pos.astype(float) - self.x0).T))

    def strain_energy(self, run: Particles) -> float:
        """sum_i V_i sigma_i : eps_i / 2 with the nodes' trapezoidal volumes."""
        g = self.gradient(run)
        return float(_lsmps.strain_energy_sum(g.reshape(len(g), -1), float(run.lam), float(run.mu), self.energy_weight))

    def volumetric_strain(self, run: Particles) -> np.ndarray:
        """tr grad u of the particles' fits (on a free face the fit's, constrained to zero traction)."""
        return np.trace(self.gradient(run), axis1=1, axis2=2)

    def rotation(self, run: Particles, at: np.ndarray | None = None) -> np.ndarray:
        """(d u_z/dx - d u_x/dz) / 2 in 2D, |curl u| / 2 in 3D (the angle, as the paper scheme's
        quaternion gives it), of every particle or of the listed ones `at`."""
        if at is None:
            g = self.gradient(run)
            curl = g[:, 1, 0] - g[:, 0, 1] if self.dim == 2 else np.stack(
                [g[:, 2, 1] - g[:, 1, 2], g[:, 0, 2] - g[:, 2, 0], g[:, 1, 0] - g[:, 0, 1]], 1)
        else:
            read, M = self.op.curl_rows(at)
            curl = M @ (np.take(run.pos, read, 0) - np.take(self.x0, read, 0)).ravel()
            curl = curl if self.dim == 2 else curl.reshape(-1, 3)
        return 0.5 * curl if self.dim == 2 else 0.5 * np.linalg.norm(curl, axis=1)

    def linear_rotation(self, at: np.ndarray) -> tuple[np.ndarray, sparse.csr_matrix] | None:
        """(read, R): the rotation of the listed particles is R @ (u[read]).ravel() where it is linear
        in the displacement (2D), so that a sampler can fold it into its own map; None in 3D."""
        if self.dim != 2:
            return None
        read, M = self.op.curl_rows(at)
        return read, 0.5 * M

    def force_response(self, i: int, direction: np.ndarray, mass: float) -> np.ndarray:
        """A point force on a free face acts as the traction F / l0^(d-1) on that face (through the
        face particle's constrained fit: per unit thickness in 2D); elsewhere as a body force F / m."""
        S = self.op.traction_response(i)
        if np.any(S):
            return S @ direction / self.l0 ** (self.dim - 1)
        return direction / mass
