"""The energy the staggered leapfrog scheme conserves: kinetic 1/2 rho v^{n-1/2} . v^{n+1/2} and
strain W(sigma^n), trapezoidal weights on each field's points [J, per unit thickness in 2D]."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .grid import VELOCITY_NAME

if TYPE_CHECKING:  # annotations only: fdm.run imports this module
    from .run import FDMRun


def kinetic_energy(run: FDMRun, v_old: dict) -> float:
    """1/2 rho v^{n-1/2} . v^{n+1/2} with trapezoidal weights: with W(sigma^n) the energy that
    the leapfrog scheme conserves [J, per unit thickness in 2D]."""
    g, F = run.grid, run.F
    ke = 0.0
    for a in g.axes:
        name = VELOCITY_NAME[a]
        rho = 1.0 / g.valid(run.coef["b" + a], name) if run.layered else run.rho
        ke += 0.5 * float(np.sum(rho * g.quadrature_weights(name) * g.valid(v_old[name], name) * g.valid(F[name], name)))
    if run.cracks is not None:
        ke += run.cracks.kinetic_share(v_old)
    return ke

def strain_energy(run: FDMRun) -> float:
    g, F, lam, mu = run.grid, run.F, run.lam, run.mu
    if run.dim == 2:
        mu_s = mu
        if run.layered:
            lam, mu, mu_s = g.valid(lam, "sxx"), g.valid(mu, "sxx"), g.valid(run.coef["mu_s"], "sxz")
        sxx, szz = g.valid(F["sxx"], "sxx"), g.valid(F["szz"], "szz")
        wn = g.quadrature_weights("sxx")
        w = np.sum(wn * ((sxx + szz) ** 2 / (8 * (lam + mu)) + (sxx - szz) ** 2 / (8 * mu)))
        w += np.sum(g.quadrature_weights("sxz") * g.valid(F["sxz"], "sxz") ** 2 / (2 * mu_s))
        return float(w) + (run.cracks.strain_share() if run.cracks is not None else 0.0)
    E = mu * (3 * lam + 2 * mu) / (lam + mu)
    nu = lam / (2 * (lam + mu))
    s = {n: g.valid(F[n], n) for n in ("sxx", "syy", "szz")}
    wn = g.quadrature_weights("sxx")
    w = np.sum(wn * ((s["sxx"] ** 2 + s["syy"] ** 2 + s["szz"] ** 2)
                     - 2 * nu * (s["sxx"] * s["syy"] + s["syy"] * s["szz"] + s["sxx"] * s["szz"])) / (2 * E))
    for n in ("sxy", "sxz", "syz"):
        w += np.sum(g.quadrature_weights(n) * g.valid(F[n], n) ** 2) / (2 * mu)
    return float(w)
