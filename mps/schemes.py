"""The MPS schemes as registered objects, and the reference-configuration set-up of the remedies.

A scheme is built on the particles it will act on (mps.state.Particles) and owns the arrays it
needs beyond their state (the lattice passes' frame rows, the remedies' correction matrices); its
pressure pass (`pressures`), force pass (`forces`), strain energy and rotation measure each take
the particles, and `lattice_bound` says what bounds its stable time step (the paper's linearised
lattice analysis applies; otherwise the numerical block operator alone). `MPSRun` holds no scheme
tests: it calls these. A new scheme is a class with `@register("name")` (here or in a module
imported by `mps/__init__.py`). The equations are in `mps._kernels` (paper, eqs. 10-17) and
`mps._schemes` (the remedies).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mpsfdm.shared.registry import registrar

from . import _kernels, _schemes, _stencil, _stencil_3d, _stencil_remedies
from .bonds import Bonds
from .state import Particles

SCHEMES: dict[str, type["Scheme"]] = {}


register = registrar(SCHEMES)


class Scheme:
    """The paper's model (eqs. 1-21), 2D and 3D; the remedies override what they change."""

    name = "paper"
    dims = (2, 3)
    layers = True          # per-particle moduli of scene layers
    lattice_bound = True   # stable_dt may use mps.dispersion's Brillouin-zone bound

    faces = False          # reads the particles' box faces (mps.lsmps.free_faces)
    layouts = ("node", "cell")  # the particle layouts it runs on (mps.layout)
    cracks = True          # models cracks (mps.cracks)
    rotates = True         # its particles carry a rotation (theta, quaternion) that the step advances
    hyperviscous = False   # damps with config.hyperviscosity (mps.lsmps), which the stable dt must include
    lattice_passes = True  # runs the lattice row-stencil passes (mps._stencil*) where the bonds are the full lattice's
    stencil_rows = False   # a stencil inside and own rows elsewhere on any lattice, cracked too (mps._lsmps): only those rows are built
    cut_rows = (2,)        # dimensions where a cracked body runs the lattice passes, then its changed rows' bond passes
    frame_rows = {2: 4, 3: 7}  # rows of the lattice passes' structure-of-arrays frame per dimension
    sum_rows = 3           # rows of the 2D lattice passes' scratch sums
    # peak resident memory of a run per particle [bytes] (state, bonds, the neighbour build's
    # temporaries), measured as the rise of peak RSS over the process before the run (make bench's
    # scaling table: 3D 3080 B at 2.6e6 particles; tests/shared/test_work_memory.py keeps the work
    # estimate within 20 % of it)
    bytes_per_particle = {2: 1200, 3: 3100}
    frame_bytes_per_particle: dict[int, int] = {}  # per dimension, the added bytes of a particle within reach of the box

    def __init__(self, run: Particles, re: float, hourglass: float, literal_pressure: bool, hyperviscosity: float = 0.0):
        """re: the influence radius [l0]; hourglass: the hourglass coefficient (TLSPH);
        literal_pressure: eq. 13 with the printed p_j instead of p_ij (the paper's scheme);
        hyperviscosity: the LSMPS stabilisation zeta."""
        self.re, self.hourglass, self.literal = re, hourglass, literal_pressure
        # the lattice passes' frame rows (x, z, cos, sin of the half angle; 3D: x, y, z, quaternion)
        rows = self.frame_rows.get(run.dim)
        self.frame = np.zeros((rows, len(run.x0)), run.pos.dtype) if run.stencil is not None and rows else None
        # a crack's rows passes read the half angles the 2D frame already holds (rows 2, 3), as (n, 2)
        self.frame_half = self.frame[2:4].T if self.frame is not None and run.dim == 2 else None
        # the 2D lattice passes' sums before their coefficients (mps._stencil: a and alpha)
        self.sums = np.zeros((self.sum_rows, len(run.x0)), run.pos.dtype) if self.frame_half is not None else None

    def pressures(self, run: Particles) -> None:
        """p_i of eq. 10 (the half angles or the rotation matrices refreshed first)."""
        b, st = run.bonds, run.stencil
        if st is not None and run.dim == 2:
            _stencil.lattice_frame_2d(run.pos, run.theta, self.frame)
            _stencil.lattice_pressure_2d(self.frame, st.nz, st.nx, st.off, st.r0, st.w_d, run.coef_p, run.p)
            if run.cut_rows is not None:  # a crack's rows from their own bonds, over the lattice's values
                _kernels.pressure_rows_2d(run.cut_rows, run.pos, self.frame_half, b.indptr, b.indices, run.r0, run.dist, run.w,
                                          run.coef_p, run.p)
        elif st is not None:
            _stencil_3d.lattice_frame_3d(run.pos, run.quat, self.frame)
            _stencil_3d.lattice_pressure_3d(self.frame, st.nz, st.ny, st.nx, st.off, st.r0, st.w_d, st.column_mask,
                                            st.lo_dx, run.coef_p, run.p)
        elif run.dim == 2:
            _kernels.half_angles(run.theta, run.half)
            _kernels.pressure_2d(run.pos, run.half, b.indptr, b.indices, run.r0, run.dist, run.w, run.coef_p, run.p)
        else:
            _kernels.rotation_matrices(run.quat, run.R)
            _kernels.pressure_3d(run.pos, run.R, b.indptr, b.indices, run.r0, run.dist, run.w, run.coef_p, run.p)

    def forces(self, run: Particles) -> None:
        """acc and alpha of eqs. 13-17 from the current state and pressures."""
        b, literal, st = run.bonds, self.literal, run.stencil
        if st is not None:
            w_p = st.w_d if literal else st.w_dh
            if run.dim == 2:
                _stencil.lattice_force_2d(self.frame, run.p, st.nz, st.nx, st.off, st.r0, w_p, st.w_d2, run.coef_a,
                                          run.coef_r, run.real(2 * run.mu), literal, self.sums, run.acc, run.alpha)
                if run.cut_rows is not None:
                    _kernels.force_rows_2d(run.cut_rows, run.pos, self.frame_half, run.p, b.indptr, b.indices, run.r0, run.dist,
                                           run.w, run.coef_a, run.coef_r, run.real(2 * run.mu), run.kb, run.ks, literal,
                                           run.acc, run.alpha)
            else:
                _stencil_3d.lattice_force_3d(self.frame, run.p, st.nz, st.ny, st.nx, st.off, st.r0, w_p, st.w_d2,
                                             st.column_mask, st.lo_dx, run.coef_a, run.coef_r, run.real(2 * run.mu),
                                             literal, run.acc, run.alpha)
            return
        kernel = _kernels.force_2d if run.dim == 2 else _kernels.force_3d
        frame = run.half if run.dim == 2 else run.R
        kernel(run.pos, frame, run.p, b.indptr, b.indices, run.r0, run.dist, run.w, run.coef_a, run.coef_r,
               run.real(2 * run.mu), run.kb, run.ks, literal, run.acc, run.alpha)

    def strain_energy(self, run: Particles) -> float:
        """sum_pairs k_ij |u_ij|^2/2 + sum_i V p_i^2/(2 lam), k_ij = m 2 mu coef_a w/|r0|^2: the
        potential whose gradient gives the p_ij forces of the linearised model."""
        b = run.bonds
        share = 1.0 if run.share is None else run.share  # the body's particles, not a halo's (mps.edges)
        coef = run.coef_a * (run.mass_i / run.mass) * share  # m_i coef_a_i / m: rho-free
        if run.dim == 2:
            _kernels.half_angles(run.theta, run.half)
            bond = _kernels.bond_energy_2d(run.pos, run.half, b.indptr, b.indices, run.r0, run.dist, run.w,
                                           coef, run.kb, run.ks)
        else:
            _kernels.rotation_matrices(run.quat, run.R)
            bond = _kernels.bond_energy_3d(run.pos, run.R, b.indptr, b.indices, run.r0, run.dist, run.w, coef,
                                           run.kb, run.ks)
        se = 0.25 * run.mass * 2 * run.mu * float(bond)
        return se + float(np.sum(share * run.l0 ** run.dim * run.p.astype(float) ** 2 / (2 * run.lam_i)))

    def at_time(self, t: float) -> None:
        """Called before each step's passes with the step's time (no scheme but lsmps reads it)."""

    def force_response(self, i: int, direction: np.ndarray, mass: float) -> np.ndarray:
        """The acceleration of particle i per unit amplitude of a point force along `direction`
        on it: a body force F / m."""
        return direction / mass

    def volumetric_strain(self, run: Particles) -> np.ndarray:
        """The volumetric strain each particle sees after the pressure pass: -p / lam (eq. 10)."""
        return -run.p / run.lam

    def rotation(self, run: Particles, at: np.ndarray | None = None) -> np.ndarray:
        """The particle rotation angle (2D) or the rotation angle of the quaternion (3D), of every
        particle or of the listed ones `at` (the receivers read a few)."""
        at = slice(None) if at is None else at
        if run.dim == 2:
            return run.theta[at].astype(float)
        qv = np.linalg.norm(run.quat[at, :3], axis=1)
        return 2 * np.arctan2(qv, np.abs(run.quat[at, 3]))

    def linear_rotation(self, at: np.ndarray) -> tuple[np.ndarray, object] | None:
        """(read, R) where the rotation of the listed particles is R @ (u[read]).ravel() (a sparse
        map of the displacement, which a sampler may fold into its own); None: it is not (here:
        the particles' own rotation state)."""
        return None


register("paper")(Scheme)


@register("corrected")
class Corrected(Scheme):
    """The paper's bonds with the pressure and its gradient renormalised by L_i (mps._schemes)."""

    dims, layers, lattice_bound = (2,), False, False
    bytes_per_particle = {2: 2000}  # the bond lists and per-bond kernels (measured, as above)
    sum_rows = 5           # the force pass's elastic, pressure and torque sums

    def __init__(self, run: Particles, re: float, hourglass: float, literal_pressure: bool, hyperviscosity: float = 0.0):
        super().__init__(run, re, hourglass, literal_pressure, hyperviscosity)
        self.L = correction_matrices(run.bonds, len(run.x0)).astype(run.pos.dtype)
        self.L_rows = np.ascontiguousarray(self.L.T)  # (4, n), for the lattice passes

    def pressures(self, run: Particles) -> None:
        b, st = run.bonds, run.stencil
        if st is not None:
            _stencil.lattice_frame_2d(run.pos, run.theta, self.frame)
            _stencil_remedies.corrected_lattice_pressure_2d(self.frame, st.nz, st.nx, st.off, st.r0, st.w_d2,
                                                            self.L_rows, run.real(run.lam), run.p)
            if run.cut_rows is not None:  # a crack's rows from their own bonds, over the lattice's values
                _schemes.corrected_pressure_rows_2d(run.cut_rows, run.pos, self.frame_half, b.indptr, b.indices, run.r0, run.dist,
                                                    run.w, self.L, run.lam, run.p)
            return
        _kernels.half_angles(run.theta, run.half)
        _schemes.corrected_pressure_2d(run.pos, run.half, b.indptr, b.indices, run.r0, run.dist, run.w,
                                       self.L, run.lam, run.p)

    def forces(self, run: Particles) -> None:
        b, st, real = run.bonds, run.stencil, run.real
        if st is not None:
            _stencil_remedies.corrected_lattice_force_2d(self.frame, run.p, st.nz, st.nx, st.off, st.r0, st.w_d2,
                                                         self.L_rows, run.coef_a, run.coef_r, real(2 * run.mu),
                                                         real(1.0 / run.rho), self.sums, run.acc, run.alpha)
            if run.cut_rows is not None:
                _schemes.corrected_force_rows_2d(run.cut_rows, run.pos, self.frame_half, run.p, b.indptr, b.indices, run.r0,
                                                 run.dist, run.w, self.L, run.coef_a, run.coef_r, 2 * run.mu, 1.0 / run.rho,
                                                 run.acc, run.alpha)
            return
        _schemes.corrected_force_2d(run.pos, run.half, run.p, b.indptr, b.indices, run.r0, run.dist, run.w,
                                    self.L, run.coef_a, run.coef_r, 2 * run.mu, 1.0 / run.rho, run.acc, run.alpha)


@register("tlsph")
class TLSPH(Scheme):
    """Total-Lagrangian SPH with hourglass control (Ganzenmueller 2015; mps._schemes)."""

    dims, layers, lattice_bound = (2,), False, False
    bytes_per_particle = {2: 2000}  # the bond lists and per-bond kernels (measured, as above)
    sum_rows = 2           # the force pass's sums of a

    def __init__(self, run: Particles, re: float, hourglass: float, literal_pressure: bool, hyperviscosity: float = 0.0):
        super().__init__(run, re, hourglass, literal_pressure, hyperviscosity)
        dtype, N = run.pos.dtype, len(run.x0)
        kern, g, MinvT, gt = tlsph_setup(run.bonds, N, run.l0, re)
        self.kern_w, self.g, self.MinvT, self.gt = (a.astype(dtype) for a in (kern, g, MinvT, gt))
        # F and A = P M^-T as (4, n) rows for the lattice passes; self.F and self.A are their (n, 4) views
        self.F_rows, self.A_rows = np.zeros((4, N), dtype), np.zeros((4, N), dtype)
        self.F, self.A = self.F_rows.T, self.A_rows.T
        self.hg = hourglass * run.E * run.l0 ** 2 / (2.0 * run.rho)
        self.frame = self.frame_half = None
        if run.stencil is not None:  # the offsets' g_k and W/|r0|^2 (mps._stencil_remedies)
            r0 = run.stencil.off[:, ::-1] * run.l0
            d = np.hypot(r0[:, 0], r0[:, 1])
            W, g = kernel_gradients(r0, d, run.l0, re)
            self.g_k, self.hk = np.ascontiguousarray(g, dtype), np.ascontiguousarray(W / d ** 2, dtype)
            self.frame = np.zeros((2, N), dtype)

    def pressures(self, run: Particles) -> None:
        """F_i, A_i = P_i M_i^-T and p_i = -lam tr(E_i), eq. 10's measure."""
        b, st, real = run.bonds, run.stencil, run.real
        if st is not None:
            _stencil.field_rows_2d(run.pos, self.frame)
            _stencil_remedies.tlsph_lattice_stress_2d(self.frame, st.nz, st.nx, st.off, self.g_k, self.MinvT,
                                                      real(run.lam), real(run.mu), self.F_rows, self.A_rows, run.p)
            if run.cut_rows is not None:  # a crack's rows from their own bonds, over the lattice's values
                _schemes.tlsph_stress_rows_2d(run.cut_rows, run.pos, b.indptr, b.indices, self.gt, self.MinvT, run.lam,
                                              run.mu, self.F, self.A, run.p)
            return
        _schemes.tlsph_stress_2d(run.pos, b.indptr, b.indices, self.gt, self.MinvT, run.lam, run.mu, self.F, self.A, run.p)

    def forces(self, run: Particles) -> None:
        b, st, real = run.bonds, run.stencil, run.real
        if st is not None:
            _stencil_remedies.tlsph_lattice_force_2d(self.frame, self.F_rows, self.A_rows, st.nz, st.nx, st.off, st.r0,
                                                     self.g_k, self.hk, real(1.0 / run.rho), real(self.hg), self.sums, run.acc)
            if run.cut_rows is not None:
                _schemes.tlsph_force_rows_2d(run.cut_rows, run.pos, self.F, self.A, b.indptr, b.indices, run.r0, run.dist,
                                             self.g, self.kern_w, 1.0 / run.rho, self.hg, run.acc)
            return
        _schemes.tlsph_force_2d(run.pos, self.F, self.A, b.indptr, b.indices, run.r0, run.dist, self.g,
                                self.kern_w, 1.0 / run.rho, self.hg, run.acc)

    def strain_energy(self, run: Particles) -> float:
        """St Venant-Kirchhoff energy (the hourglass force's own small energy is not counted)."""
        if run.share is None:
            return float(_schemes.tlsph_energy_2d(self.F, run.lam, run.mu)) * run.l0 ** 2
        return sum(s * float(_schemes.tlsph_energy_2d(np.ascontiguousarray(self.F[run.share == s]), run.lam, run.mu))
                   for s in np.unique(run.share[run.share > 0])) * run.l0 ** 2  # 1, 1/2 on a plane, 1/4 where two meet

    def rotation(self, run: Particles, at: np.ndarray | None = None) -> np.ndarray:
        """The rotation of F's polar decomposition, of every particle or of the listed ones `at`."""
        F = self.F if at is None else self.F[at]
        return np.arctan2(F[:, 2] - F[:, 1], F[:, 0] + F[:, 3]).astype(float)


def _inv2(M):
    """Inverses of (n, 2, 2) matrices, flattened row-major to (n, 4)."""
    return np.linalg.inv(M).reshape(len(M), 4)


def correction_matrices(bonds: Bonds, n_particles: int) -> np.ndarray:
    """L_i = (sum_j w r0 r0^T / |r0|^2)^-1 per particle (n, 4): the renormalisation that makes the
    bond sums of the pressure and its gradient exact for linear fields at every particle."""
    i = np.repeat(np.arange(n_particles), np.diff(bonds.indptr))
    outer = bonds.w[:, None, None] * bonds.r0[:, :, None] * bonds.r0[:, None, :] / bonds.dist[:, None, None] ** 2
    M = np.zeros((n_particles, 2, 2))
    np.add.at(M, i, outer)
    return _inv2(M)


def wendland_c2(r: ArrayLike, H: float) -> tuple[np.ndarray, np.ndarray]:
    """2D Wendland C2 kernel with support radius H and its derivative: W = 7/(pi H^2) (1-q)^4 (1+4q)."""
    q = np.clip(np.asarray(r, float) / H, 0.0, 1.0)
    c = 7.0 / (np.pi * H * H)
    return c * (1 - q) ** 4 * (1 + 4 * q), c * (-20.0 * q * (1 - q) ** 3) / H


def kernel_gradients(r0: np.ndarray, dist: np.ndarray, l0: float, re: float) -> tuple[np.ndarray, np.ndarray]:
    """(W(|r0|), g = V W'(|r0|) r0/|r0|) per bond or lattice offset, V = l0^2 (2D)."""
    W, dW = wendland_c2(dist, re * l0)
    return W, l0 * l0 * dW[:, None] * r0 / dist[:, None]


def tlsph_setup(bonds: Bonds, n_particles: int, l0: float, re: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Kernel values per bond, g_ij = V W'(|r0|) r0/|r0|, M_i^-T (n, 4) and gt_ij = M_i^-T g_ij."""
    W, g = kernel_gradients(bonds.r0, bonds.dist, l0, re)
    i = np.repeat(np.arange(n_particles), np.diff(bonds.indptr))
    M = np.zeros((n_particles, 2, 2))
    np.add.at(M, i, bonds.r0[:, :, None] * g[:, None, :])
    MinvT = np.transpose(np.linalg.inv(M), (0, 2, 1))
    gt = np.einsum("bij,bj->bi", MinvT[i], g)
    return W, np.ascontiguousarray(g), MinvT.reshape(n_particles, 4).copy(), np.ascontiguousarray(gt)
