"""Discretisation of the FDM solver and its stable time step."""
from __future__ import annotations

import math
from dataclasses import dataclass

from scene import ConfigError, Scene

# Staggered first-derivative weights: order 2 (Virieux 1986), order 4 (Levander 1988, eq. 3)
STENCILS = {2: (1.0, 0.0), 4: (9.0 / 8.0, -1.0 / 24.0)}


@dataclass(frozen=True)
class FDMConfig:
    """FDM discretisation.

    spacing : grid spacing h [m]
    order : spatial order, 2 or 4
    courant : cp dt / h, used when dt is not given
    dt : time step [s] (overrides courant)
    dtype : "float64" or "float32"
    check_stability : refuse a dt above `stable_dt`
    force : skip the memory and step-count checks made before a run allocates (mpsfdm.shared.timeloop.check_work)
    pml_width : cells of CPML beyond each absorbing edge
    pml_reflection : the CPML's target normal-incidence reflection coefficient R
    time_block : steps each cache-resident tile advances per sweep (uniform 2D bodies without CPML)
    tile_bytes : rows of state per tile of that stepper [bytes]; 0: TILE_L2_MULTIPLE times the L2 cache of
        one core as read on the machine (fdm.steppers.tile_budget)
    """

    spacing: float = 0.01
    order: int = 2
    courant: float = 0.5
    dt: float | None = None
    dtype: str = "float64"
    check_stability: bool = True
    force: bool = False
    pml_width: int = 20
    pml_reflection: float = 1e-4
    time_block: int = 4
    tile_bytes: int = 0

    def __post_init__(self):
        if not self.spacing > 0:
            raise ConfigError("config.spacing", f"must be > 0, got {self.spacing}", "give the grid spacing in m")
        if self.order not in STENCILS:
            raise ConfigError("config.order", f"must be 2 or 4, got {self.order}", "set order = 2 or 4")
        if self.dtype not in ("float64", "float32"):
            raise ConfigError("config.dtype", f"got {self.dtype!r}", "use \"float64\" or \"float32\"")
        if self.dt is not None and not self.dt > 0:
            raise ConfigError("config.dt", f"must be > 0, got {self.dt}", "give a positive time step")
        if self.pml_width < 4:
            raise ConfigError("config.pml_width", f"must be >= 4 cells, got {self.pml_width}", "use 10 to 30 cells")
        if not 0 < self.pml_reflection < 1:
            raise ConfigError("config.pml_reflection", f"must be in (0, 1), got {self.pml_reflection}", "use 1e-3 to 1e-6")
        if self.time_block < 1:
            raise ConfigError("config.time_block", f"must be >= 1, got {self.time_block}", "use 1 to 8 steps")
        if self.tile_bytes < 0:
            raise ConfigError("config.tile_bytes", f"must be >= 0, got {self.tile_bytes}",
                              "use 0 (from the machine's L2) or about 1 MB")
        if not self.courant > 0:
            raise ConfigError("config.courant", f"must be > 0, got {self.courant}", "give a positive Courant number")


def stable_dt(scene: Scene, config: FDMConfig) -> float:
    """Largest stable dt of the staggered leapfrog scheme in a uniform medium [s].

    dt_max = h / (cp sqrt(d) sum_k |c_k|)  (von Neumann analysis; Virieux 1986 eq. 13 for order 2,
    Levander 1988 eq. 7 for order 4: sum |c_k| = 7/6), d the dimension.
    """
    c1, c2 = STENCILS[config.order]
    cp = scene.fastest_cp()  # layered bodies: the fastest layer bounds dt
    return config.spacing / (cp * math.sqrt(scene.dim) * (abs(c1) + abs(c2)))


def time_step(scene: Scene, config: FDMConfig, limit: float | None = None) -> float:
    """The run's dt: config.dt or courant h / cp (cp of the fastest material), checked against
    `stable_dt` (limit: that bound, where the caller has it already)."""
    dt = config.dt if config.dt is not None else scene.courant_step(config.courant, config.spacing)
    limit = stable_dt(scene, config) if limit is None else limit
    if config.check_stability and dt > limit:
        raise ConfigError("config.dt", f"dt = {dt:.6g} s exceeds the stable limit {limit:.6g} s of the order-{config.order} "
                         f"FDM", f"use courant <= {limit * scene.fastest_cp() / config.spacing:.4f} or a smaller dt")
    return dt
