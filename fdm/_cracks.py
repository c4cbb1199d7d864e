"""Traction-free cracks in the order-2 staggered grid: numba kernels over one crack's views.

Every array is seen with the crack normal first and its tangent second (a horizontal crack's
fields as stored, a vertical one's transposed): vt, ut the tangential velocity and displacement
(half samples along the tangent), vn the normal velocity, stt, snn the normal stresses on the
nodes, snt the shear stress. P is the array row of the crack line, t0 the array index of tangent
node 0; segment k (between nodes k and k + 1) is array index t0 + k. The ordinary arrays hold the
+ face (larger normal coordinate); vt_m, ut_m, stt_m hold the - face along the padded tangent.
The discrete definition (which nodes and segments are duplicated) is mpsfdm.shared.cracks'.

Both faces are free surfaces with the outer edges' stress imaging (fdm._edges, Graves 1996 eq. 14):
s_nn = 0 and s_nt odd about the face, so each face's tangential velocity sees the image -s_nt of
the shear stress beyond it; s_tt on a face node is updated with the traction ghost folded in,
d s_tt = dt 4 mu (lam + mu) / (lam + 2 mu) D_t v_t, and is zero where the face meets a free outer
edge (|F| = 2). A tip node is one node: it reads the mean of the two faces' tangential velocity
on its open segment, the choice for which the scheme's energy stays a sum of squares (each face
copy carries half the weight of an interior point).
"""
from __future__ import annotations

from mpsfdm.shared.jit import kernel

from ._edges import TRACTION

# one row per crack for the numba time loop (fdm.cracks.CrackFaces.pack): whether its fields are
# seen transposed (a vertical crack), the indices into S of vt, stt, snn, snt and ut (-1: no
# displacement kept), P, t0, the open segments [lo, hi), the duplicated nodes first..last, whether
# each end is open, the outer edge each open end lies on (-1: none) and its tangent-node array index
META_COLUMNS = ("transposed", "vt", "stt", "snn", "snt", "ut", "P", "t0", "lo", "hi", "first", "last",
                "open_lo", "open_hi", "end_lo", "end_hi", "p_lo", "p_hi")
(C_TRANSPOSED, C_VT, C_STT, C_SNN, C_SNT, C_UT, C_P, C_T0, C_LO, C_HI, C_FIRST, C_LAST, C_OPEN_LO, C_OPEN_HI,
 C_END_LO, C_END_HI, C_P_LO, C_P_HI) = range(len(META_COLUMNS))


@kernel()
def crack_velocity(vt, snt, stt, vt_m, stt_m, ut_m, has_u, P, t0, lo, hi, first, last, b_inv_h, dt):
    """After the velocity update: the + face's tangential velocity on each open segment takes the
    shear image (-s_nt above) in place of the real s_nt below the line; the - face's is updated
    from its own s_tt and its image, and integrated into its displacement."""
    for k in range(lo, hi):
        t = t0 + k
        vt[P, t] += b_inv_h * (snt[P - 1, t] + snt[P, t])
    for k in range(lo, hi):
        t = t0 + k
        s0 = stt_m[t] if first <= k <= last else stt[P, t]
        s1 = stt_m[t + 1] if first <= k + 1 <= last else stt[P, t + 1]
        vt_m[t] += b_inv_h * ((s1 - s0) - 2.0 * snt[P - 1, t])
        if has_u:
            ut_m[t] += dt * vt_m[t]


@kernel()
def crack_end_ghosts(vt, ut, vt_m, ut_m, has_u, P, p, side, mode, value_v, value_u, G, dt):
    """Ghost tangential velocities of both faces beyond an open end on the outer edge whose
    tangent-node array index is p (side 0 low, 1 high), after that edge's own rules: where its
    normal traction is prescribed (free), the corner rule of two free planes, D_t v_t = 0 (even
    images; the edge's rule, written for one free plane, is overridden on the + face too);
    otherwise odd images about the edge's prescribed value (2 v, 2 u) on the - face, as the edge
    sets them on the + face."""
    for m in range(1, G + 1):
        gh, sh = (p - m, p + m - 1) if side == 0 else (p + m - 1, p - m)
        if mode == TRACTION:
            new = vt[P, sh]
            if has_u:
                ut[P, gh] += dt * (new - vt[P, gh])
            vt[P, gh] = new
            new = vt_m[sh]
            if has_u:
                ut_m[gh] += dt * (new - vt_m[gh])
            vt_m[gh] = new
        else:
            vt_m[gh] = value_v - vt_m[sh]
            if has_u:
                ut_m[gh] = value_u - ut_m[sh]


@kernel()
def crack_stress(stt, snn, snt, vt, vt_m, stt_m, saved, P, t0, lo, hi, first, last, free_lo, free_hi,
                 open_lo, open_hi, dt_plate_inv_h, dt_l2m_inv_h, dt_lam_inv_h, dt_mu_inv_h):
    """After the stress update, before the outer edges' stress images: on each duplicated node s_nn = 0
    and s_tt of both faces from their own D_t v_t (`saved`: the + face's s_tt before the update),
    zero at an end on a free outer edge (free_lo, free_hi); a tip node's update reads the mean of
    the faces on its open segment; the shear stress below the line reads the - face."""
    for i in range(first, last + 1):
        t = t0 + i
        snn[P, t] = 0.0
        if (i == lo and free_lo) or (i == hi and free_hi):
            stt[P, t] = 0.0
            stt_m[t] = 0.0
        else:
            stt[P, t] = saved[i - first] + dt_plate_inv_h * (vt[P, t] - vt[P, t - 1])
            stt_m[t] += dt_plate_inv_h * (vt_m[t] - vt_m[t - 1])
    if lo < hi:
        if not open_lo:
            d = 0.5 * (vt_m[t0 + lo] - vt[P, t0 + lo])
            stt[P, t0 + lo] += dt_l2m_inv_h * d
            snn[P, t0 + lo] += dt_lam_inv_h * d
        if not open_hi:
            d = -0.5 * (vt_m[t0 + hi - 1] - vt[P, t0 + hi - 1])
            stt[P, t0 + hi] += dt_l2m_inv_h * d
            snn[P, t0 + hi] += dt_lam_inv_h * d
    for k in range(lo, hi):
        t = t0 + k
        snt[P - 1, t] += dt_mu_inv_h * (vt_m[t] - vt[P, t])


@kernel()
def _seen(S, i, transposed):
    """Field i of the stacked 2D fields S as a crack's kernels see it (normal first, tangent second)."""
    return S[i].T if transposed else S[i]


@kernel()
def cracks_velocity(S, meta, minus, scalars, has_u):
    """CrackFaces.velocity for every crack, from the packed rows (minus[c] = (vt, ut, stt) of the - face)."""
    for c in range(meta.shape[0]):
        m = meta[c]
        tr = m[C_TRANSPOSED] == 1
        crack_velocity(_seen(S, m[C_VT], tr), _seen(S, m[C_SNT], tr), _seen(S, m[C_STT], tr), minus[c, 0], minus[c, 2],
                       minus[c, 1], has_u, m[C_P], m[C_T0], m[C_LO], m[C_HI], m[C_FIRST], m[C_LAST], scalars[0], scalars[1])


@kernel()
def cracks_end_ghosts_and_save(S, meta, minus, saved, modes, vals, has_u, G, dt):
    """CrackFaces.end_ghosts, then CrackFaces.save, for every crack (one step's modes and vals)."""
    for c in range(meta.shape[0]):
        m = meta[c]
        tr = m[C_TRANSPOSED] == 1
        vt = _seen(S, m[C_VT], tr)
        ut = _seen(S, m[C_UT], tr) if m[C_UT] >= 0 else vt
        for side in range(2):
            e = m[C_END_LO + side]
            if e >= 0:
                crack_end_ghosts(vt, ut, minus[c, 0], minus[c, 1], has_u, m[C_P], m[C_P_LO + side], side, modes[e, 0],
                                 vals[e, 0], vals[e, 1], G, dt)
    for c in range(meta.shape[0]):
        m = meta[c]
        stt = _seen(S, m[C_STT], m[C_TRANSPOSED] == 1)
        for i in range(m[C_LAST] - m[C_FIRST] + 1):
            saved[c, i] = stt[m[C_P], m[C_T0] + m[C_FIRST] + i]


@kernel()
def cracks_stress(S, meta, minus, saved, modes, scalars):
    """CrackFaces.stress for every crack."""
    for c in range(meta.shape[0]):
        m = meta[c]
        tr = m[C_TRANSPOSED] == 1
        free_lo = m[C_END_LO] >= 0 and modes[m[C_END_LO], 0] == TRACTION
        free_hi = m[C_END_HI] >= 0 and modes[m[C_END_HI], 0] == TRACTION
        crack_stress(_seen(S, m[C_STT], tr), _seen(S, m[C_SNN], tr), _seen(S, m[C_SNT], tr), _seen(S, m[C_VT], tr),
                     minus[c, 0], minus[c, 2], saved[c], m[C_P], m[C_T0], m[C_LO], m[C_HI], m[C_FIRST], m[C_LAST],
                     free_lo, free_hi, m[C_OPEN_LO] == 1, m[C_OPEN_HI] == 1, scalars[2], scalars[3], scalars[4],
                     scalars[5])
