"""Discretisation and model switches of the MPS solver."""
from __future__ import annotations

from dataclasses import dataclass

from scene import ConfigError, Scene

from .layout import LAYOUTS
from .schemes import SCHEMES

PRESSURE_FORMS = ("pij", "pj")   # eq. 13 with p_ij = (p_i + p_j)/2 (default) or the printed p_j
N0_FORMS = ("global", "local")   # n0 of an interior particle (eq. 11) or each particle's own n0_i


@dataclass(frozen=True)
class MPSConfig:
    """MPS discretisation.

    spacing : particle spacing l0 [m]
    re : influence radius in units of l0 (the paper: 2.1)
    courant : cp dt / l0, used when dt is not given (the paper: 0.5)
    dt : time step [s] (overrides courant)
    pressure : "pij" (Navier limit, the default) or "pj" (eq. 13 as printed)
    n0 : "global" or "local" (each particle's own n0_i in eqs. 10 and 13)
    dtype : "float64" or "float32"
    check_stability : refuse a dt above `stable_dt`
    force : skip the memory and step-count checks made before a run allocates (mpsfdm.shared.timeloop.check_work)
    scheme : "paper" (eqs. 1-21), "corrected" (renormalised pressure and pressure gradient),
        "tlsph" (Ganzenmüller 2015); see `mps._schemes`; or "lsmps" (least squares MPS, second
        order at free faces, node layout; see `mps.lsmps`). The remedies and lsmps are 2D.
    hourglass : the hourglass-control coefficient alpha of "tlsph"
    layout : "node" (a particle on each FDM node, the paper's) or "cell" (a particle at each cell
        centre, whose volumes tile the body exactly); see `mps.layout`
    hyperviscosity : the "lsmps" scheme's stabilisation zeta in -zeta (l0/cp)^3 K^2 v, in [0, 0.2];
        unset (None, the default): the scene's own, the smallest that removes the corner modes'
        growth for its material and layout with a margin (mps.modes.corner_mode_zeta: 0.0029 at
        nu = 0.3, 0.074 at nu = 0.45 on the node layout; a body none up to 0.133 damps, lsmps at a high
        Poisson's ratio, is refused); the stable dt includes it
        (mps.timestep.damped_limit: Courant 0.83 at 0.05, 0.50 at 0.2)
    absorbing_width : rows of particles in each absorbing edge's sponge layer (mps.edges); 0 (the
        default) takes 1.75 dominant P wavelengths, cp x the scene's longest source period
    """

    spacing: float = 0.01
    re: float = 2.1
    courant: float = 0.5
    dt: float | None = None
    pressure: str = "pij"
    n0: str = "global"
    dtype: str = "float64"
    check_stability: bool = True
    force: bool = False
    scheme: str = "paper"
    hourglass: float = 1.0
    layout: str = "node"
    hyperviscosity: float | None = None
    absorbing_width: int = 0

    def __post_init__(self):
        if not self.spacing > 0:
            raise ConfigError("config.spacing", f"must be > 0, got {self.spacing}", "give the particle spacing in m")
        if not 1.0 < self.re < 6.0:
            raise ConfigError("config.re", f"must lie in (1, 6) spacings, got {self.re}", "the paper uses re = 2.1")
        if self.pressure not in PRESSURE_FORMS:
            raise ConfigError("config.pressure", f"got {self.pressure!r}", f"use one of {PRESSURE_FORMS}")
        if self.n0 not in N0_FORMS:
            raise ConfigError("config.n0", f"got {self.n0!r}", f"use one of {N0_FORMS}")
        if self.scheme not in SCHEMES:
            raise ConfigError("config.scheme", f"got {self.scheme!r}", f"use one of {sorted(SCHEMES)}")
        if self.layout not in LAYOUTS:
            raise ConfigError("config.layout", f"got {self.layout!r}", f"use one of {LAYOUTS}")
        if self.hyperviscosity is not None and not 0.0 <= self.hyperviscosity <= 0.2:
            raise ConfigError("config.hyperviscosity", f"must lie in [0, 0.2], got {self.hyperviscosity}",
                              "leave it unset for the scene's own value, or use 0.05 (the stable Courant number falls "
                              "from 0.83 at 0.05 to 0.50 at 0.2)")
        if not (isinstance(self.absorbing_width, int) and 0 <= self.absorbing_width <= 100_000):
            raise ConfigError("config.absorbing_width", f"must be a whole number of rows in [0, 100000], got "
                              f"{self.absorbing_width!r}", "use 0 for one dominant P wavelength, or e.g. 40")
        if not self.hourglass >= 0:
            raise ConfigError("config.hourglass", f"must be >= 0, got {self.hourglass}", "use e.g. 1.0")
        if self.dtype not in ("float64", "float32"):
            raise ConfigError("config.dtype", f"got {self.dtype!r}", "use \"float64\" or \"float32\"")
        if self.dt is not None and not self.dt > 0:
            raise ConfigError("config.dt", f"must be > 0, got {self.dt}", "give a positive time step")
        if not self.courant > 0:
            raise ConfigError("config.courant", f"must be > 0, got {self.courant}", "give a positive Courant number")


def refuse_unserved(scene: Scene, config: MPSConfig) -> None:
    """One line naming the setting a scheme does not serve, before any work: the dimension, the
    layout, cracks (lsmps's Poisson's ratio: mps.modes.corner_mode_zeta)."""
    scheme = SCHEMES[config.scheme]
    if scene.dim not in scheme.dims:
        raise ConfigError("config.scheme", f"the {config.scheme!r} scheme is {'/'.join(map(str, scheme.dims))}D only",
                          f"use one of {sorted(k for k, v in SCHEMES.items() if scene.dim in v.dims)} for this scene")
    if config.layout not in scheme.layouts:
        raise ConfigError("config.layout", f"the {config.scheme!r} scheme runs on the {' or '.join(scheme.layouts)} "
                          "layout", f"use layout = \"{scheme.layouts[0]}\" or another scheme")
    if scene.cracks and not scheme.cracks:
        raise ConfigError("config.scheme", f"the {config.scheme!r} scheme does not model cracks",
                          f"use one of {sorted(k for k, v in SCHEMES.items() if v.cracks)} for a cracked scene")
