"""The FDM edge rules by stress imaging, one numba implementation for every stepper.

The physics is stated in `fdm.grid`'s docstring (Levander 1988; Graves 1996, eq. 14). Each edge
is reached through a view A of the stacked fields S whose last axis is the edge normal:
A[component, j, k, normal]; in 2D the j axis has length 1 and carries no tangential component.
The two-pass steps (2D, 3D, CPML, layered, surface loads) call these kernels once per edge and
half-step; the temporally blocked 2D stepper calls the same kernels row range by row range.

Per-component condition codes (the one vocabulary of the FDM; `fdm.conditions` maps the scene's
edge kinds onto them):

    TRACTION  the traction is prescribed: zero on a free edge, a surface load where one acts
    VELOCITY  the velocity is prescribed (fixed or driven edges, the CPML's rigid outer plane)
    MIRROR    a symmetry plane: exact even/odd images

The edge table `table` holds one row of TABLE_COLUMNS per edge (fields as indices into S, -1 where absent);
`modes[e]` = (normal, tangential) codes, `vals[e]` = (2 vn, 2 un, vt, ut) of the current step
(vn, vt at t^{n+1/2}, un, ut at t^{n+1}); `plane[e]` = (lam, mu, s_nn load, its rate) on the
edge's plane nodes, shaped (4, J, K).
"""
from __future__ import annotations

from mpsfdm.shared.jit import kernel

TRACTION, VELOCITY, MIRROR = 0, 1, 2

# vn un snn: the edge's normal velocity, displacement and stress; vt* ut* st*: the tangential
# velocity, displacement and shear stress along the view's j and k axes; drive: 0 if the j
# tangential carries a tangential drive, 1 if the k one; across*: the edges whose planes cut
# this one along j (low, high) and k (low, high); oj ok: the array index of the first body line
# along j and k; Mj Mk: body lines along j and k; N: grid nodes along the normal; side: 0 low, 1 high
TABLE_COLUMNS = ("vn", "un", "snn", "vtj", "utj", "stj", "vtk", "utk", "stk", "drive",
                  "across_jlo", "across_jhi", "across_klo", "across_khi", "oj", "ok", "Mj", "Mk", "N", "side")
# the columns' indices, compile-time constants of the kernels
(VN, UN, SNN, VTJ, UTJ, STJ, VTK, UTK, STK, DRIVE, ACROSS_JLO, ACROSS_JHI, ACROSS_KLO, ACROSS_KHI,
 OJ, OK, MJ, MK, NODES, SIDE) = range(len(TABLE_COLUMNS))


@kernel()
def velocity_images(A, table, e, modes, vals, G, j0, j1, k0, k1):
    """Velocity (and displacement) images about edge e on the lines [j0, j1) x [k0, k1): odd about
    the prescribed normal value unless the normal traction is prescribed; tangential components
    even at a mirror, odd about the prescribed value (set on the plane) at a velocity edge."""
    r = table[e]
    nm, tm = modes[e, 0], modes[e, 1]
    vn, un, N, side = r[VN], r[UN], r[NODES], r[SIDE]
    p = G if side == 0 else G + N - 1
    for t in range(2):
        vt, ut = r[VTJ + 3 * t], r[UTJ + 3 * t]  # t = 0: the j tangential, 1: the k one
        if vt < 0 or tm == TRACTION:
            continue
        value_v = vals[e, 2] if t == r[DRIVE] else 0.0
        value_u = vals[e, 3] if t == r[DRIVE] else 0.0
        if tm == VELOCITY:
            for j in range(j0, j1):
                for k in range(k0, k1):
                    A[vt, j, k, p] = value_v
                    if ut >= 0:
                        A[ut, j, k, p] = value_u
        # ghost level outermost: the inner loop walks the view's k lines
        for m in range(1, G + 1):
            gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
            for j in range(j0, j1):
                for k in range(k0, k1):
                    if tm == MIRROR:
                        A[vt, j, k, gi] = A[vt, j, k, si]
                        if ut >= 0:
                            A[ut, j, k, gi] = A[ut, j, k, si]
                    else:
                        A[vt, j, k, gi] = 2.0 * value_v - A[vt, j, k, si]
                        if ut >= 0:
                            A[ut, j, k, gi] = 2.0 * value_u - A[ut, j, k, si]
    if nm == TRACTION:
        return
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        for j in range(j0, j1):
            for k in range(k0, k1):
                A[vn, j, k, gh] = vals[e, 0] - A[vn, j, k, sh]
                if un >= 0:
                    A[un, j, k, gh] = vals[e, 1] - A[un, j, k, sh]


@kernel()
def traction_ghosts(A, table, e, modes, plane, cj, ck, h, dt, j0, j1, k0, k1, G):
    """Ghost normal velocity beyond edge e (normal traction prescribed) on the body lines
    [j0, j1) x [k0, k1): chosen so that the order-2 update of s_nn on the plane equals the load's
    rate, D_n v_n = (dT/dt - lam K) / (2 mu + |F| lam), K the divergence along the tangential
    axes whose own free plane the node does not lie on, |F| the free planes through the node
    (Graves 1996, eq. 14). cj, ck: the stress update's (c1, c2) per body line along j and k."""
    r = table[e]
    vn, un, N, side = r[VN], r[UN], r[NODES], r[SIDE]
    vtj, vtk, oj, ok, Mj, Mk = r[VTJ], r[VTK], r[OJ], r[OK], r[MJ], r[MK]
    free_jlo = r[ACROSS_JLO] >= 0 and modes[r[ACROSS_JLO], 0] == TRACTION
    free_jhi = r[ACROSS_JHI] >= 0 and modes[r[ACROSS_JHI], 0] == TRACTION
    free_klo = r[ACROSS_KLO] >= 0 and modes[r[ACROSS_KLO], 0] == TRACTION
    free_khi = r[ACROSS_KHI] >= 0 and modes[r[ACROSS_KHI], 0] == TRACTION
    p = G if side == 0 else G + N - 1
    g1, s1, g2, s2 = (G - 1, G, G - 2, G + 1) if side == 0 else (p, p - 1, p + 1, p - 2)
    sign = -1.0 if side == 0 else 1.0
    lam, mu, rate = plane[e, 0], plane[e, 1], plane[e, 3]
    for j in range(j0, j1):
        jj = j - oj
        on_j = vtj >= 0 and ((jj == 0 and free_jlo) or (jj == Mj - 1 and free_jhi))
        for k in range(k0, k1):
            kk = k - ok
            on_k = vtk >= 0 and ((kk == 0 and free_klo) or (kk == Mk - 1 and free_khi))
            n_free = 1.0 + (1.0 if on_j else 0.0) + (1.0 if on_k else 0.0)
            K = 0.0
            if vtj >= 0 and not on_j:
                K += (cj[0, jj] * (A[vtj, j, k, p] - A[vtj, j - 1, k, p])
                      + cj[1, jj] * (A[vtj, j + 1, k, p] - A[vtj, j - 2, k, p])) / h
            if vtk >= 0 and not on_k:
                K += (ck[0, kk] * (A[vtk, j, k, p] - A[vtk, j, k - 1, p])
                      + ck[1, kk] * (A[vtk, j, k + 1, p] - A[vtk, j, k - 2, p])) / h
            stiff = 2.0 * mu[j, k] + n_free * lam[j, k]
            e_n = -lam[j, k] * K / stiff + rate[j, k] / stiff
            A[vn, j, k, g1] = A[vn, j, k, s1] + sign * h * e_n
            A[vn, j, k, g2] = A[vn, j, k, s2]
            if un >= 0:
                A[un, j, k, g1] += dt * A[vn, j, k, g1]
                A[un, j, k, g2] += dt * A[vn, j, k, g2]


@kernel()
def stress_images(A, table, e, modes, plane, G, j0, j1, k0, k1):
    """Stress images about edge e on the lines [j0, j1) x [k0, k1): s_nn set to the load T on the
    plane and imaged odd about it where the normal traction is prescribed, even elsewhere; shear
    stresses even beside a prescribed tangential velocity, odd (zero on the plane) otherwise."""
    r = table[e]
    nm, tm = modes[e, 0], modes[e, 1]
    snn, stj, stk, N, side = r[SNN], r[STJ], r[STK], r[NODES], r[SIDE]
    p = G if side == 0 else G + N - 1
    parity = 1.0 if tm == VELOCITY else -1.0
    load = plane[e, 2]
    if nm == TRACTION:
        for j in range(j0, j1):
            for k in range(k0, k1):
                A[snn, j, k, p] = load[j, k]
    for m in range(1, G + 1):
        gh, sh = (G - m, G + m - 1) if side == 0 else (p + m - 1, p - m)
        gi, si = (G - m, G + m) if side == 0 else (p + m, p - m)
        for j in range(j0, j1):
            for k in range(k0, k1):
                if nm == TRACTION:
                    A[snn, j, k, gi] = 2.0 * load[j, k] - A[snn, j, k, si]
                else:
                    A[snn, j, k, gi] = A[snn, j, k, si]
                if stj >= 0:
                    A[stj, j, k, gh] = parity * A[stj, j, k, sh]
                if stk >= 0:
                    A[stk, j, k, gh] = parity * A[stk, j, k, sh]


@kernel()
def surface_loads(plane, n, slots, T, dt):
    """Step n's surface tractions into the loaded edges' planes: plane[e, 2] = T^{n+1} and
    plane[e, 3] = (T^{n+1} - T^n) / dt (0 at dt = 0) summed over the loads on each node; slots
    [load] = (edge, j, k), T [step, load] the normal tractions at t^n ... (fdm.loads)."""
    for q in range(slots.shape[0]):
        plane[slots[q, 0], 2:4] = 0.0
    for q in range(slots.shape[0]):
        e, j, k = slots[q, 0], slots[q, 1], slots[q, 2]
        plane[e, 2, j, k] += T[n + 1, q]
        plane[e, 3, j, k] += (T[n + 1, q] - T[n, q]) / dt if dt > 0 else 0.0
