"""Isotropic linear elastic material and its conversions, written once (Achenbach 1973, ch. 4)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError

PLANES = ("strain", "stress")


@dataclass(frozen=True)
class Material:
    """Isotropic linear elastic solid.

    Parameters
    ----------
    rho : float, mass density [kg/m3]
    E : float, Young's modulus [Pa]
    nu : float, Poisson's ratio [-], -1 < nu < 0.5
    plane : "strain" or "stress", the 2D idealisation (ignored in 3D)
    """

    rho: float
    E: float
    nu: float
    plane: str = "strain"

    def __post_init__(self):
        if not self.rho > 0:
            raise SceneError("material.rho", f"must be > 0, got {self.rho}", "give a positive density in kg/m3")
        if not self.E > 0:
            raise SceneError("material.E", f"must be > 0, got {self.E}", "give a positive Young's modulus in Pa")
        if not -1.0 < self.nu < 0.5:
            raise SceneError("material.nu", f"must lie in (-1, 0.5), got {self.nu}",
                             "use a Poisson's ratio below 0.5 (0.5 is incompressible)")
        if self.plane not in PLANES:
            raise SceneError("material.plane", f"must be one of {PLANES}, got {self.plane!r}",
                             "set plane = \"strain\" or \"stress\"")

    @classmethod
    def from_lame(cls, rho: float, lam: float, mu: float, plane: str = "strain") -> "Material":
        """Material from 3D Lame constants lam, mu [Pa]."""
        if not mu > 0:
            raise SceneError("material.mu", f"must be > 0, got {mu}", "give a positive shear modulus")
        E = mu * (3 * lam + 2 * mu) / (lam + mu)
        nu = lam / (2 * (lam + mu))
        return cls(rho=rho, E=E, nu=nu, plane=plane)

    @property
    def mu(self) -> float:
        """Shear modulus [Pa]."""
        return self.E / (2 * (1 + self.nu))

    @property
    def lam3d(self) -> float:
        """Lame's first constant of the 3D solid [Pa]."""
        return self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))

    def lam(self, dim: int = 2) -> float:
        """Lame constant that governs in-plane motion [Pa].

        Plane stress replaces lam by lam* = 2 lam mu / (lam + 2 mu) (Timoshenko & Goodier, sec. 98).
        """
        if dim == 2 and self.plane == "stress":
            return 2 * self.lam3d * self.mu / (self.lam3d + 2 * self.mu)
        return self.lam3d

    def cp(self, dim: int = 2) -> float:
        """P-wave speed [m/s]: sqrt((lam + 2 mu)/rho) with the in-plane lam."""
        return math.sqrt((self.lam(dim) + 2 * self.mu) / self.rho)

    def cs(self) -> float:
        """S-wave speed [m/s]: sqrt(mu/rho)."""
        return math.sqrt(self.mu / self.rho)

    def cR(self, dim: int = 2) -> float:
        """Rayleigh wave speed [m/s], the root of the Rayleigh equation (Achenbach 1973, eq. 5.58).

        (2 - xi)^2 = 4 sqrt(1 - xi k^2) sqrt(1 - xi), xi = (c/cs)^2, k = cs/cp. Squared, it is the
        cubic xi^3 - 8 xi^2 + (24 - 16 k^2) xi - 16 (1 - k^2) = 0, whose real root in (0, 1) that
        satisfies the unsquared equation is the Rayleigh root; two Newton steps on the unsquared
        equation polish it to rounding.
        """
        k2 = (self.cs() / self.cp(dim)) ** 2
        f = lambda xi: (2 - xi) ** 2 - 4 * math.sqrt(1 - xi * k2) * math.sqrt(1 - xi)
        df = lambda xi: -2 * (2 - xi) + 2 * k2 * math.sqrt((1 - xi) / (1 - xi * k2)) + 2 * math.sqrt((1 - xi * k2) / (1 - xi))
        roots = [r.real for r in np.roots([1.0, -8.0, 24.0 - 16.0 * k2, -16.0 * (1.0 - k2)])
                 if abs(r.imag) < 1e-9 and 0.0 < r.real < 1.0]
        xi = min(roots, key=lambda r: abs(f(r)))
        for _ in range(2):
            xi -= f(xi) / df(xi)
        return self.cs() * math.sqrt(xi)
