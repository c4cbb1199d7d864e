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
