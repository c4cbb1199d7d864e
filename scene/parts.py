"""The parts of a scene: source time functions, edge conditions, geometry, sources, layers,
receivers and the output plan (frozen dataclasses, each validated where it is built)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .errors import SceneError
from .material import Material
from .wavelets import WAVELETS

BOUNDARY_KINDS = ("free", "fixed", "driven", "absorbing", "symmetry")
MAX_RECEIVERS = 1_000_000  # receivers of one scene (points and line points together)
# edge name -> (axis, side); x = 0 is "left", z = 0 "bottom", y = 0 "front"
EDGES = {"left": ("x", 0), "right": ("x", 1), "bottom": ("z", 0), "top": ("z", 1),
         "front": ("y", 0), "back": ("y", 1)}


RICKER_CORNER = 2.5  # a Ricker's upper corner frequency in units of its f0


@dataclass(frozen=True)
class Wavelet:
    """A source time function from the registry in `scene.wavelets`.

    Parameters
    ----------
    kind : registry name ("sine", "sine_hann4", "ricker")
    amplitude : displacement [m] for a drive, force per unit length [N/m] (2D) or force [N] (3D)
    wavelength : [m]; the period is wavelength / cp of the material (used when period is unset)
    period : [s]; overrides wavelength
    cycles : number of periods of a sine drive
    delay : Ricker centre time [s] (default 1.5 period)
    """

    kind: str = "sine"
    amplitude: float = 1e-4
    wavelength: float | None = None
    period: float | None = None
    cycles: float = 1.0
    delay: float | None = None

    def __post_init__(self):
        if self.kind not in WAVELETS:
            raise SceneError("wavelet.kind", f"unknown wavelet {self.kind!r}", f"use one of {sorted(WAVELETS)}")
        if self.wavelength is None and self.period is None:
            raise SceneError("wavelet.period", "neither period nor wavelength is set", "give one of them")
        for name in ("wavelength", "period", "cycles"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise SceneError(f"wavelet.{name}", f"must be > 0, got {v}", "give a positive value")

    def resolved_period(self, cp: float) -> float:
        return self.period if self.period is not None else self.wavelength / cp

    def shortest_period(self, cp: float) -> float:
        """The shortest period the wavelet carries with weight: its period, and for a Ricker the
        period at its upper corner frequency RICKER_CORNER f0, where its amplitude spectrum has fallen to
        3 % of the peak."""
        return self.resolved_period(cp) / (RICKER_CORNER if self.kind == "ricker" else 1.0)

    def evaluate(self, t: ArrayLike, cp: float) -> tuple[np.ndarray, np.ndarray]:
        """(value, d/dt value) at times t [s]."""
        return WAVELETS[self.kind](t, amplitude=self.amplitude, period=self.resolved_period(cp),
                                   cycles=self.cycles, delay=self.delay)

    def end_time(self, cp: float) -> float:
        """Time after which the wavelet is zero (inf for a Ricker, which only decays)."""
        return self.cycles * self.resolved_period(cp) if self.kind != "ricker" else math.inf


@dataclass(frozen=True)
class Boundary:
    """Condition on one edge (2D) or face (3D).

    kind : "free" (traction-free), "fixed" (u = 0), "driven" (prescribed displacement history),
           "absorbing" (the FDM: a CPML of config.pml_width cells, default 20; the MPS: a graded sponge
           of config.absorbing_width rows, default 1.75 dominant P wavelengths cp T of the scene's
           longest source period; reflections in the report's absorbing table), "symmetry" (mirror
           plane: zero normal displacement and shear traction; the MPS mirrors particles across it)
    wavelet : the displacement history of a driven edge (its amplitude in m)
    direction : driven component, "normal" or "tangential" (2D) to the edge
    others : the components not driven, "free" (traction-free) or "fixed" (zero displacement)
    after : once the wavelet has ended, "hold" keeps the edge at the wavelet's final value (zero),
            "free" releases it to traction-free
    """

    kind: str = "free"
    wavelet: Wavelet | None = None
    direction: str = "normal"
    others: str = "free"
    after: str = "hold"

    def __post_init__(self):
        if self.kind not in BOUNDARY_KINDS:
            raise SceneError("boundary.kind", f"unknown kind {self.kind!r}", f"use one of {BOUNDARY_KINDS}")
        if self.kind == "driven" and self.wavelet is None:
            raise SceneError("boundary.wavelet", "a driven edge needs a wavelet", "add a [boundaries.<edge>.wavelet] table")
        if self.direction not in ("normal", "tangential"):
            raise SceneError("boundary.direction", f"got {self.direction!r}", "use \"normal\" or \"tangential\"")
        if self.others not in ("free", "fixed"):
            raise SceneError("boundary.others", f"got {self.others!r}", "use \"free\" or \"fixed\"")
        if self.after not in ("hold", "free"):
            raise SceneError("boundary.after", f"got {self.after!r}", "use \"hold\" or \"free\"")

    def driven_axis(self, edge_axis: str) -> str:
        """The axis the drive moves along on an edge normal to `edge_axis`: the normal itself, or for
        a tangential drive z (x on a z edge)."""
        if self.direction == "normal":
            return edge_axis
        return "z" if edge_axis != "z" else "x"


@dataclass(frozen=True)
class Boundaries:
    """One Boundary per edge; front/back (the y faces) only in 3D.

    left : the edge x = 0
    right : the edge x = Lx
    bottom : the edge z = 0
    top : the edge z = Lz
    front : the face y = 0 (3D only)
    back : the face y = Ly (3D only)
    """

    left: Boundary = field(default_factory=Boundary)
    right: Boundary = field(default_factory=Boundary)
    bottom: Boundary = field(default_factory=Boundary)
    top: Boundary = field(default_factory=Boundary)
    front: Boundary | None = None
    back: Boundary | None = None

    def items(self, dim: int) -> list[tuple[str, Boundary]]:
        names = ("left", "right", "bottom", "top") + (("front", "back") if dim == 3 else ())
        return [(n, getattr(self, n)) for n in names]


@dataclass(frozen=True)
class Geometry:
    """Rectangle [0, Lx] x [0, Lz] (2D) or box [0, Lx] x [0, Ly] x [0, Lz] (3D).

    Lx : length along x [m]
    Lz : height along z, the vertical axis [m]
    Ly : depth along y [m]; set it for a 3D box, leave it out for a 2D scene
    """

    Lx: float
    Lz: float
    Ly: float | None = None

    def __post_init__(self):
        for name in ("Lx", "Lz", "Ly"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise SceneError(f"geometry.{name}", f"must be > 0, got {v}", "give a positive length in m")

    @property
    def dim(self) -> int:
        return 2 if self.Ly is None else 3

    def contains(self, x: float, z: float, y: float | None = None, tol: float = 1e-12) -> bool:
        ok = -tol <= x <= self.Lx + tol and -tol <= z <= self.Lz + tol
        if self.dim == 3:
            ok = ok and y is not None and -tol <= y <= self.Ly + tol
        return ok


@dataclass(frozen=True)
class PointForce:
    """Point (2D: line) force at (x, z[, y]) along the direction (fx, fz[, fy]).

    x : position [m]
    z : position [m]; on a free face the FDM applies it as a surface traction
    wavelet : its time function; wavelet.amplitude is the force [N/m in 2D, N in 3D]
    y : position [m] (3D only)
    fx : x component of the direction (normalised by the solvers)
    fz : z component of the direction
    fy : y component of the direction (3D only)
    """

    x: float
    z: float
    wavelet: Wavelet
    y: float | None = None
    fx: float = 0.0
    fz: float = 1.0
    fy: float = 0.0

    def __post_init__(self):
        if self.fx == 0 and self.fz == 0 and self.fy == 0:
            raise SceneError("forces.fz", "the force has no direction (fx = fz = fy = 0)", "give a nonzero direction")

    def components(self) -> dict[str, float]:
        """The unit direction per axis {"x", "z", "y"}: (fx, fz, fy) normalised."""
        size = math.sqrt(self.fx ** 2 + self.fz ** 2 + self.fy ** 2)
        return {"x": self.fx / size, "z": self.fz / size, "y": self.fy / size}


@dataclass(frozen=True)
class PlaneWave:
    """Initial plane wave travelling in +x: u_c(x, 0) = A exp(-((x - x0)/width)^2), v = -c du/dx.

    component "x" makes a P wave (c = cp), "z" an S wave (c = cs); the exact solution is
    u_c(x, t) = A exp(-((x - x0 - c t)/width)^2) until the pulse meets an edge.

    x0 : the pulse's centre at t = 0 [m]
    width : the Gaussian's width [m]
    amplitude : A, the displacement at the centre [m]
    component : "x" (a P wave), "z" or "y" (S waves)
    """

    x0: float
    width: float
    amplitude: float = 1e-4
    component: str = "x"

    def __post_init__(self):
        if self.component not in ("x", "z", "y"):
            raise SceneError("plane_wave.component", f"got {self.component!r}", "use \"x\", \"z\" or \"y\"")
        if not self.width > 0:
            raise SceneError("plane_wave.width", f"must be > 0, got {self.width}", "give a positive width in m")

    def speed(self, material: Material, dim: int) -> float:
        """cp for a P wave (component "x"), cs for an S wave."""
        return material.cp(dim) if self.component == "x" else material.cs()

    def profile(self, x: ArrayLike, t: float, material: Material, dim: int) -> tuple[np.ndarray, np.ndarray]:
        """The exact solution and its x-derivative at positions x [m] and time t [s]."""
        xi = (np.asarray(x, float) - self.x0 - self.speed(material, dim) * t) / self.width
        u = self.amplitude * np.exp(-xi ** 2)
        return u, -2 * xi / self.width * u


@dataclass(frozen=True)
class Line:
    """n receivers evenly from start to end.

    start : the first receiver (x, z[, y]) [m]
    end : the last receiver (x, z[, y]) [m]
    n : number of receivers (>= 1; 1 puts one at start)
    name : the line's name, kept with each receiver (receiver_line in the run file)
    """

    start: tuple[float, ...]
    end: tuple[float, ...]
    n: int
    name: str = ""


@dataclass(frozen=True)
class Receivers:
    """Receiver points and lines whose displacement traces a run records.

    points : single receivers (x, z[, y]) [m]
    lines : evenly spaced receivers along straight lines
    interval : sampling interval [s]; 0 samples every time step
    """

    points: tuple[tuple[float, ...], ...] = ()
    lines: tuple[Line, ...] = ()
    interval: float = 0.0  # 0: every time step

    def coordinates(self) -> list[tuple[float, ...]]:
        pts = [tuple(p) for p in self.points]
        for ln in self.lines:
            for k in range(ln.n):
                s = k / (ln.n - 1) if ln.n > 1 else 0.0
                pts.append(tuple(a + s * (b - a) for a, b in zip(ln.start, ln.end)))
        return pts


@dataclass(frozen=True)
class Output:
    """What to keep: snapshots of `fields` at steps or times, energy every `energy_interval` s.

    snapshot_times : times [s] of the field snapshots (between two steps, linearly interpolated
        from them: mpsfdm.shared.timeloop.Schedule)
    snapshot_steps : step numbers of further snapshots
    fields : "ux", "uz", "uy" (displacements), "vx", "vz", "vy" (velocities, FDM), "rotation"
        (MPS particle rotation), "curl" (receiver traces of the local rotation, 2D)
    energy : record the kinetic and strain energy
    energy_interval : energy sampling interval [s]; 0 samples every step

    "curl" (2D) adds receiver traces of the local rotation (du_z/dx - du_x/dz)/2 computed by both
    solvers with one operator from their node displacements (`mpsfdm.shared.lattice.node_curl`;
    sampled at the receivers from the nodes they read, `curl_operator`)."""

    snapshot_times: tuple[float, ...] = ()
    snapshot_steps: tuple[int, ...] = ()
    fields: tuple[str, ...] = ("ux", "uz")
    energy: bool = False
    energy_interval: float = 0.0  # 0: every time step
