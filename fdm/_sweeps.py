"""The two-pass leapfrog step, many steps per call: the time loop of every scene the temporally
blocked steppers do not take (CPML, layered bodies, cracks, surface loads, small 3D boxes).

Each step is `fdm.run.FDMRun.step` (the reference) in the same order and arithmetic, calling the
same kernels (fdm/_kernels.py, fdm/_edges.py, fdm/_cracks.py): velocity sweep, point forces, CPML
velocity corrections, the cracks' velocity rules, displacement, surface loads onto the edge planes,
velocity edge rules (images on every edge, then the traction ghosts), the cracks' end ghosts, stress
sweep, CPML stress corrections, the cracks' stress rules, stress images. tests/fdm/test_steppers.py
checks the two agree.

Packed arguments (built by fdm.steppers.TwoPassStepper):
  S       the stacked fields; fidx maps the roles ROLES onto S's first axis (-1 where absent)
  modes, vals     per step and edge, as in fdm/_edges.py; perms: per edge, the axis order of the
          4D view whose last axis is the edge normal (fdm.edges.edge_view); lines: its (J, K);
          body: the body lines (j0, j1, k0, k1); cjk: the stress update's (c1, c2) along j and k
  famp, fflat     per step and force the velocity increment, and the force's flat index into S
  pml_terms, pml_coef, pml_psi, pml_targets: fdm.pml.CPML.pack(), the targets' scales indexing
          `real`
  coef    per axis (x[, y], z) the stress update's (c1, c2) at integer nodes and at half nodes,
          shaped (axis, 4, longest axis) (fdm.grid.Grid.coeffs)
  media   (bx, bz, lam, mu_n, mu_s) of a layered 2D body (fdm.grid.layered_coefficients), or
          five 1x1 arrays
  load_slots, load_T    per surface load (edge, j, k), and its tractions at t^n0 ... (fdm.loads)
  crack_meta, crack_minus, crack_saved, crack_scalars: fdm.cracks.CrackFaces' packed rows, its
          - face and saved buffers, and its step scalars (2D; zero rows without cracks)
  real    (dt/rho, dt lam, dt mu, dt (lam + 2 mu), c1, c2, 1/h, dt) in the fields' precision, as
          `step` rounds them; fp = (h, dt) in double
"""
from __future__ import annotations

from mpsfdm.shared.jit import kernel

from . import _kernels as K
from ._cracks import cracks_end_ghosts_and_save, cracks_stress, cracks_velocity
from ._edges import TRACTION, stress_images, surface_loads, traction_ghosts, velocity_images

# the first entries of `real`, the scales of the CPML targets (fdm.pml.CPML)
SCALES = ("bdt", "dt_lam", "dt_mu", "dt_l2m")
ROLES = ("vx", "vy", "vz", "sxx", "syy", "szz", "sxy", "sxz", "syz", "ux", "uy", "uz")
VX, VY, VZ, SXX, SYY, SZZ, SXY, SXZ, SYZ, UX, UY, UZ = range(len(ROLES))
# pml_terms columns: phase (0 velocity, 1 stress), source field, axis, forward, strip start (3),
# strip shape (3), offset into pml_coef and pml_psi, first target row, targets
(P_PHASE, P_SRC, P_AXIS, P_FORWARD, P_LO, P_SHAPE, P_COEF, P_PSI, P_TARGET, P_NTARGETS) = (0, 1, 2, 3, 4, 7, 10, 11, 12, 13)
PML_COLUMNS = 14


@kernel()
def _cpml(S3, phase, terms, coef, psi_all, targets, scales, inv_h):
    """The CPML corrections of one phase (fdm.pml.CPML.apply) on 3D field views S3[field]."""
    for t in range(terms.shape[0]):
        r = terms[t]
        if r[P_PHASE] != phase:
            continue
        n0, n1, n2 = r[P_SHAPE], r[P_SHAPE + 1], r[P_SHAPE + 2]
        m = n0 if r[P_AXIS] == 0 else (n1 if r[P_AXIS] == 1 else n2)
        c = coef[:, r[P_COEF]:r[P_COEF] + m]
        psi = psi_all[r[P_PSI]:r[P_PSI] + n0 * n1 * n2].reshape((n0, n1, n2))
        K.pml_memory(S3[r[P_SRC]], psi, c[0], c[1], c[2], c[3], inv_h, r[P_FORWARD] == 1, r[P_AXIS],
                     r[P_LO], r[P_LO + 1], r[P_LO + 2])
        for q in range(r[P_TARGET], r[P_TARGET] + r[P_NTARGETS]):
            K.pml_add(S3[targets[q, 0]], psi, scales[targets[q, 1]], r[P_LO], r[P_LO + 1], r[P_LO + 2])


@kernel()
def _velocity_edges(S4, n, modes, vals, table, plane, perms, lines, body, cjk, h, dt, G):
    """Velocity images on every edge, then the traction ghosts (fdm.edges.EdgeRules.velocity)."""
    m, v = modes[n], vals[n]
    for e in range(perms.shape[0]):
        p = perms[e]
        A = S4.transpose((p[0], p[1], p[2], p[3]))
        velocity_images(A, table, e, m, v, G, 0, lines[e, 0], 0, lines[e, 1])
    for e in range(perms.shape[0]):
        if m[e, 0] == TRACTION:
            p = perms[e]
            A = S4.transpose((p[0], p[1], p[2], p[3]))
            traction_ghosts(A, table, e, m, plane, cjk[e, 0], cjk[e, 1], h, dt, body[e, 0], body[e, 1],
                            body[e, 2], body[e, 3], G)


@kernel()
def stress_edges(S4, n, modes, table, plane, perms, lines, G):
    """The stress images of every edge (fdm.edges.EdgeRules.stress)."""
    for e in range(perms.shape[0]):
        p = perms[e]
        A = S4.transpose((p[0], p[1], p[2], p[3]))
        stress_images(A, table, e, modes[n], plane, G, 0, lines[e, 0], 0, lines[e, 1])


@kernel()
def _add_forces(S, n, famp, fflat):
    """The point forces of step n: velocity increments at flat indices into S."""
    flat = S.reshape(-1)
    for f in range(fflat.shape[0]):
        flat[fflat[f]] += famp[n, f]


@kernel()
def _integrate_displacement(S3, fidx, dt, lo1, G):
    """u += dt v on the valid points of each kept component (S3: [field, z, y, x]; lo1 = 0 and a
    length-1 y axis in 2D)."""
    N0, N1, N2 = S3.shape[1] - 2 * G, S3.shape[2] - 2 * lo1, S3.shape[3] - 2 * G
    for a in range(3):
        u, v = fidx[UX + a], fidx[VX + a]
        if u >= 0:  # a component sits half a cell off along its own axis: one point fewer there
            K.integrate(S3[u], S3[v], dt, G, N0 - (a == 2), lo1, N1 - (a == 1), G, N2 - (a == 0))


@kernel()
def advance_sweeps_2d(S, n_steps, fidx, modes, vals, table, plane, perms, lines, body, cjk, famp, fflat,
                      pml_terms, pml_coef, pml_psi, pml_targets, coef, load_slots, load_T, crack_meta, crack_minus,
                      crack_saved, crack_scalars, media, layered, real, fp, order2, G):
    """n_steps two-pass steps of a 2D run (S: [field, z, x]), cracks and surface loads included."""
    Nz, Nx = S.shape[1] - 2 * G, S.shape[2] - 2 * G
    S3 = S.reshape((S.shape[0], S.shape[1], 1, S.shape[2]))  # the CPML and integrate kernels' view
    S4 = S.reshape((S.shape[0], 1, S.shape[1], S.shape[2]))  # the edge kernels' view
    vx, vz, sxx, szz, sxz = S[fidx[VX]], S[fidx[VZ]], S[fidx[SXX]], S[fidx[SZZ]], S[fidx[SXZ]]
    cx, cz = coef[0], coef[1]
    bx, bz, lam, mu_n, mu_s = media
    bdt, dt_lam, dt_mu, c1, c2, inv_h, dt = real[0], real[1], real[2], real[4], real[5], real[6], real[7]
    has_u = fidx[UX] >= 0
    for n in range(n_steps):
        if layered:
            K.velocity_2d_var(vx, vz, sxx, szz, sxz, bx, bz, dt, inv_h, c1, c2, G, Nz, Nx)
        else:
            K.velocity_2d(vx, vz, sxx, szz, sxz, bdt, inv_h, c1, c2, G, Nz, Nx, order2)
        _add_forces(S, n, famp, fflat)
        _cpml(S3, 0, pml_terms, pml_coef, pml_psi, pml_targets, real, inv_h)
        cracks_velocity(S, crack_meta, crack_minus, crack_scalars, has_u)
        _integrate_displacement(S3, fidx, dt, 0, G)
        surface_loads(plane, n, load_slots, load_T, fp[1])
        _velocity_edges(S4, n, modes, vals, table, plane, perms, lines, body, cjk, fp[0], fp[1], G)
        cracks_end_ghosts_and_save(S, crack_meta, crack_minus, crack_saved, modes[n], vals[n], has_u, G, dt)
        if layered:
            K.stress_2d_var(vx, vz, sxx, szz, sxz, lam, mu_n, mu_s, dt, inv_h, cx[0, :Nx], cx[1, :Nx], cz[0, :Nz],
                            cz[1, :Nz], cx[2, :Nx - 1], cx[3, :Nx - 1], cz[2, :Nz - 1], cz[3, :Nz - 1], G, Nz, Nx)
        else:
            K.stress_2d(vx, vz, sxx, szz, sxz, dt_lam, dt_mu, inv_h, cx[0, :Nx], cx[1, :Nx], cz[0, :Nz], cz[1, :Nz],
                        cx[2, :Nx - 1], cx[3, :Nx - 1], cz[2, :Nz - 1], cz[3, :Nz - 1], G, Nz, Nx, order2)
        _cpml(S3, 1, pml_terms, pml_coef, pml_psi, pml_targets, real, inv_h)
        cracks_stress(S, crack_meta, crack_minus, crack_saved, modes[n], crack_scalars)
        stress_edges(S4, n, modes, table, plane, perms, lines, G)


@kernel()
def advance_sweeps_3d(S, n_steps, fidx, modes, vals, table, plane, perms, lines, body, cjk, famp, fflat,
                      pml_terms, pml_coef, pml_psi, pml_targets, coef, load_slots, load_T, real, fp, order2, G):
    """n_steps two-pass steps of a 3D run (S: [field, z, y, x]; coef axes x, y, z), surface loads included."""
    Nz, Ny, Nx = S.shape[1] - 2 * G, S.shape[2] - 2 * G, S.shape[3] - 2 * G
    vx, vy, vz = S[fidx[VX]], S[fidx[VY]], S[fidx[VZ]]
    sxx, syy, szz, sxy, sxz, syz = S[fidx[SXX]], S[fidx[SYY]], S[fidx[SZZ]], S[fidx[SXY]], S[fidx[SXZ]], S[fidx[SYZ]]
    cx, cy, cz = coef[0], coef[1], coef[2]
    bdt, dt_lam, dt_mu, c1, c2, inv_h, dt = real[0], real[1], real[2], real[4], real[5], real[6], real[7]
    for n in range(n_steps):
        K.velocity_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, bdt, inv_h, c1, c2, G, Nz, Ny, Nx, order2)
        _add_forces(S, n, famp, fflat)
        _cpml(S, 0, pml_terms, pml_coef, pml_psi, pml_targets, real, inv_h)
        _integrate_displacement(S, fidx, dt, G, G)
        surface_loads(plane, n, load_slots, load_T, fp[1])
        _velocity_edges(S, n, modes, vals, table, plane, perms, lines, body, cjk, fp[0], fp[1], G)
        K.stress_3d(vx, vy, vz, sxx, syy, szz, sxy, sxz, syz, dt_lam, dt_mu, inv_h,
                    cx[0, :Nx], cx[1, :Nx], cy[0, :Ny], cy[1, :Ny], cz[0, :Nz], cz[1, :Nz],
                    cx[2, :Nx - 1], cx[3, :Nx - 1], cy[2, :Ny - 1], cy[3, :Ny - 1], cz[2, :Nz - 1], cz[3, :Nz - 1],
                    G, Nz, Ny, Nx, order2)
        _cpml(S, 1, pml_terms, pml_coef, pml_psi, pml_targets, real, inv_h)
        stress_edges(S, n, modes, table, plane, perms, lines, G)
