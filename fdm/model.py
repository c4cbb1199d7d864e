"""What the FDM time loops act on, apart from the run that builds it: the stacked fields on their
grid (`Fields`), the medium's coefficients (`Medium`), and `Model`, the fields with the step's
constants and the rules that act on them (edges, CPML, cracks, forces, surface loads).
fdm.run.FDMRun builds one Model per run; fdm.steppers, fdm.loads and fdm.energy take it."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scene import Scene

from .conditions import edge_conditions
from .config import STENCILS
from .cracks import CrackFaces
from .edges import EdgeRules
from .grid import Grid
from .pml import CPML


@dataclass
class Fields:
    """The staggered fields of one run: the grid, the stacked arrays S [field, *grid] and their
    names F (views of S), the array node (before ghosts) of the body's first node per axis, and
    the body's node counts (the grid less the CPML cells)."""

    grid: Grid
    S: np.ndarray
    F: dict[str, np.ndarray]
    origin: dict[str, int]
    body_n: dict[str, int]

    @property
    def has_displacement(self) -> bool:
        return "ux" in self.F

    def index(self) -> dict[str, int]:
        """Field name -> its index along S's first axis."""
        return {name: i for i, name in enumerate(self.F)}


@dataclass(frozen=True)
class Medium:
    """lam, mu (scalars, or per-point arrays of a layered body: lam and mu_n at the normal-stress
    nodes) and rho; `coef` holds a layered body's per-point coefficients (fdm.grid.layered_coefficients)."""

    lam: float | np.ndarray
    mu: float | np.ndarray
    rho: float
    coef: dict[str, np.ndarray] | None = None

    @property
    def layered(self) -> bool:
        return self.coef is not None


@dataclass
class Model:
    """The scene's discretisation: fields, medium and step constants with the rules that act on
    them each step.

    forces: body forces (field, index, scale, wavelet), fdm.loads.force_terms; loads: surface
    loads (edge slot, j, k, scale, wavelet) on the edges' planes, fdm.loads.surface_terms."""

    scene: Scene
    fields: Fields
    medium: Medium
    dt: float
    order: int
    cp: float                      # the P speed the wavelets' periods resolve with
    edges: EdgeRules
    pml: CPML | None = None
    cracks: CrackFaces | None = None
    forces: list = field(default_factory=list)
    loads: list = field(default_factory=list)

    def conditions(self, n0: int, k: int) -> tuple[np.ndarray, np.ndarray]:
        """fdm.conditions.edge_conditions of steps n0 ... n0+k-1, the offsets in the fields' precision."""
        modes, vals = edge_conditions(self.scene, self.dt, n0, k)
        return modes, vals.astype(self.grid.dtype)

    @property
    def grid(self) -> Grid:
        return self.fields.grid

    @property
    def h(self) -> float:
        return self.fields.grid.h

    @property
    def dim(self) -> int:
        return self.fields.grid.dim

    @property
    def stencil(self) -> tuple[float, float]:
        """The staggered first-derivative weights (c1, c2) of the order."""
        return STENCILS[self.order]

    @property
    def real(self) -> type:
        """The fields' scalar type (scalars are passed to the kernels in the fields' precision)."""
        return self.fields.grid.dtype.type

    @property
    def uniform(self) -> bool:
        """No per-point medium, no CPML, no crack and no surface load: what the blocked loops need."""
        return not self.medium.layered and self.pml is None and self.cracks is None and not self.loads
