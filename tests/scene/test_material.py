"""The material's wave speeds (scene.material) against closed forms."""
import math

from scene.material import Material


def test_rayleigh_speed_of_a_poisson_solid_is_the_closed_form():
    """Exact (Rayleigh 1885): for lam = mu (nu = 1/4, plane strain) the Rayleigh equation's root is
    (c/cs)^2 = 2 - 2/sqrt(3), so cR/cs = 0.919402; the cubic's root and its Newton polish give it to
    1e-12. A root of the unpolished cubic with a coefficient off by 1e-3 misses by 1e-4."""
    m = Material(rho=2700.0, E=70e9, nu=0.25, plane="strain")
    assert abs(m.cR(2) / m.cs() - math.sqrt(2 - 2 / math.sqrt(3))) < 1e-12
