"""The leapfrog step as Python calls of the kernels, one step per call: with the numpy kernels
(fdm/_reference.py) the reference that every numba time loop (fdm.steppers) is tested against,
with the numba kernels the same step without a loop around it. No run uses it for speed."""
from __future__ import annotations

from types import ModuleType

from . import _edges, _reference
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G
from .loads import load_slots, load_tractions
from .model import Model
from .pml import as_3d


def step(model: Model, n: int, kern: ModuleType, dt: float | None = None) -> None:
    """Step n -> n+1: velocities to n+1/2, displacements and stresses to n+1; kern is fdm._kernels
    or fdm._reference; dt = 0 (a warm-up) changes nothing but the boundary images."""
    fields, med = model.fields, model.medium
    F, g, r = fields.F, fields.grid, model.real
    dt = model.dt if dt is None else dt
    c1, c2 = model.stencil
    order2 = model.order == 2
    inv_h = 1.0 / model.h
    if med.layered:
        kern.velocity_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], med.coef["bx"], med.coef["bz"], r(dt),
                             r(inv_h), r(c1), r(c2), G, g.n["z"], g.n["x"])
    elif g.dim == 2:
        kern.velocity_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], r(dt / med.rho), r(inv_h), r(c1),
                         r(c2), G, g.n["z"], g.n["x"], order2)
    else:
        kern.velocity_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                         r(dt / med.rho), r(inv_h), r(c1), r(c2), G, g.n["z"], g.n["y"], g.n["x"], order2)
    for name, idx, scale, wav in model.forces:
        val, _ = wav.evaluate(n * dt, model.cp)
        F[name][idx] += dt * scale * float(val)
    dl, dm = (0.0, 0.0) if med.layered else (dt * med.lam, dt * med.mu)
    scales = {"bdt": dt / med.rho, "dt_lam": dl, "dt_mu": dm, "dt_l2m": dl + 2 * dm}
    if model.pml is not None:
        model.pml.apply("velocity", F, scales, inv_h, kern)
    if model.cracks is not None:
        model.cracks.velocity(dt)
    if fields.has_displacement:  # u^{n+1} = u^n + dt v^{n+1/2} on the valid points (ghosts follow the images)
        for a in g.axes:
            v, u = F[VELOCITY_NAME[a]], F[DISPLACEMENT_NAME[a]]
            counts = [g.n[b] - (1 if b == a else 0) for b in g.axes]
            if g.dim == 2:
                kern.integrate(as_3d(u), as_3d(v), r(dt), G, counts[0], 0, 1, G, counts[1])
            else:
                kern.integrate(u, v, r(dt), G, counts[0], G, counts[1], G, counts[2])
    modes, vals = (c[0] for c in model.conditions(n, 1))
    rules = model.edges
    if model.loads:
        T = load_tractions(model.loads, model.cp, dt, n, 1)
        if kern is _reference:
            _reference.surface_loads(rules.plane, load_slots(model.loads), T, dt)
        else:
            _edges.surface_loads(rules.plane, 0, load_slots(model.loads), T, dt)
    if kern is _reference:
        edges = _reference.edge_states(g, rules.edges, modes, vals, rules.plane)
        _reference.velocity_bc(g, F, edges, med.lam, med.mu, dt)
    else:
        rules.velocity(modes, vals, dt)
    if model.cracks is not None:
        model.cracks.end_ghosts(modes, vals, dt)
        model.cracks.save()
    C = g.coeffs
    dl, dm, inv_h = r(dl), r(dm), r(inv_h)
    if med.layered:
        kern.stress_2d_var(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], med.coef["lam"], med.coef["mu_n"],
                           med.coef["mu_s"], r(dt), inv_h, *C["x"]["int"], *C["z"]["int"], *C["x"]["half"],
                           *C["z"]["half"], G, g.n["z"], g.n["x"])
    elif g.dim == 2:
        kern.stress_2d(F["vx"], F["vz"], F["sxx"], F["szz"], F["sxz"], dl, dm, inv_h,
                       *C["x"]["int"], *C["z"]["int"], *C["x"]["half"], *C["z"]["half"], G, g.n["z"], g.n["x"], order2)
    else:
        kern.stress_3d(F["vx"], F["vy"], F["vz"], F["sxx"], F["syy"], F["szz"], F["sxy"], F["sxz"], F["syz"],
                       dl, dm, inv_h, *C["x"]["int"], *C["y"]["int"], *C["z"]["int"],
                       *C["x"]["half"], *C["y"]["half"], *C["z"]["half"], G, g.n["z"], g.n["y"], g.n["x"], order2)
    if model.pml is not None:
        model.pml.apply("stress", F, scales, inv_h, kern)
    if model.cracks is not None:
        model.cracks.stress(modes, dt)
    if kern is _reference:
        _reference.stress_bc(g, F, edges)
    else:
        rules.stress(modes)
