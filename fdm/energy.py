"""The energy the staggered leapfrog scheme conserves: kinetic 1/2 rho v^{n-1/2} . v^{n+1/2} and
strain W(sigma^n), trapezoidal weights on each field's points [J, per unit thickness in 2D]."""
from __future__ import annotations

import numpy as np

from .grid import VELOCITY_NAME
from .model import Model


def kinetic_energy(model: Model, v_old: dict) -> float:
    """1/2 rho v^{n-1/2} . v^{n+1/2} with trapezoidal weights: with W(sigma^n) the energy that
    the leapfrog scheme conserves [J, per unit thickness in 2D]."""
    g, F, medium = model.grid, model.fields.F, model.medium
    ke = 0.0
    for a in g.axes:
        name = VELOCITY_NAME[a]
        rho = 1.0 / g.valid(medium.coef["b" + a], name) if medium.layered else medium.rho
        ke += 0.5 * float(np.sum(rho * g.quadrature_weights(name) * g.valid(v_old[name], name) * g.valid(F[name], name)))
    if model.cracks is not None:
        ke += model.cracks.kinetic_share(v_old)
    return ke


def strain_energy(model: Model) -> float:
    """W(sigma^n) with trapezoidal weights, the faces' share on cracks included [J, per unit
    thickness in 2D]."""
    g, F, medium = model.grid, model.fields.F, model.medium
    lam, mu = medium.lam, medium.mu
    if g.dim == 2:
        mu_s = mu
        if medium.layered:
            lam, mu, mu_s = g.valid(lam, "sxx"), g.valid(mu, "sxx"), g.valid(medium.coef["mu_s"], "sxz")
        sxx, szz = g.valid(F["sxx"], "sxx"), g.valid(F["szz"], "szz")
        wn = g.quadrature_weights("sxx")
        w = np.sum(wn * ((sxx + szz) ** 2 / (8 * (lam + mu)) + (sxx - szz) ** 2 / (8 * mu)))
        w += np.sum(g.quadrature_weights("sxz") * g.valid(F["sxz"], "sxz") ** 2 / (2 * mu_s))
        return float(w) + (model.cracks.strain_share() if model.cracks is not None else 0.0)
    E = mu * (3 * lam + 2 * mu) / (lam + mu)
    nu = lam / (2 * (lam + mu))
    s = {n: g.valid(F[n], n) for n in ("sxx", "syy", "szz")}
    wn = g.quadrature_weights("sxx")
    w = np.sum(wn * ((s["sxx"] ** 2 + s["syy"] ** 2 + s["szz"] ** 2)
                     - 2 * nu * (s["sxx"] * s["syy"] + s["syy"] * s["szz"] + s["sxx"] * s["szz"])) / (2 * E))
    for n in ("sxy", "sxz", "syz"):
        w += np.sum(g.quadrature_weights(n) * g.valid(F[n], n) ** 2) / (2 * mu)
    return float(w)
