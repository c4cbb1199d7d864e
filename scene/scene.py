"""The plate (or box), its boundaries, sources, receivers and output plan: one definition for both solvers."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError
from .material import Material
from .wavelets import WAVELETS

BOUNDARY_KINDS = ("free", "fixed", "driven", "absorbing", "symmetry")
MAX_RECEIVERS = 1_000_000  # receivers of one scene (points and line points together)
# edge name -> (axis, side); x = 0 is "left", z = 0 "bottom", y = 0 "front"
EDGES = {"left": ("x", 0), "right": ("x", 1), "bottom": ("z", 0), "top": ("z", 1),
         "front": ("y", 0), "back": ("y", 1)}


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

    def evaluate(self, t, cp: float) -> tuple[np.ndarray, np.ndarray]:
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
           "absorbing" (CPML), "symmetry" (mirror plane: zero normal displacement and shear traction)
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


@dataclass(frozen=True)
class Boundaries:
    """One Boundary per edge; front/back (the y faces) only in 3D."""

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
    """Rectangle [0, Lx] x [0, Lz] (2D) or box [0, Lx] x [0, Ly] x [0, Lz] (3D) [m]."""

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
    """Point (2D: line) force at (x, z[, y]) [m] along the unit vector (fx, fz[, fy])."""

    x: float
    z: float
    wavelet: Wavelet
    y: float | None = None
    fx: float = 0.0
    fz: float = 1.0
    fy: float = 0.0


@dataclass(frozen=True)
class PlaneWave:
    """Initial plane wave travelling in +x: u_c(x, 0) = A exp(-((x - x0)/width)^2), v = -c du/dx.

    component "x" makes a P wave (c = cp), "z" an S wave (c = cs); the exact solution is
    u_c(x, t) = A exp(-((x - x0 - c t)/width)^2) until the pulse meets an edge.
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

    def profile(self, x, t, material: Material, dim: int) -> tuple[np.ndarray, np.ndarray]:
        """The exact solution and its x-derivative at positions x [m] and time t [s]."""
        xi = (np.asarray(x, float) - self.x0 - self.speed(material, dim) * t) / self.width
        u = self.amplitude * np.exp(-xi ** 2)
        return u, -2 * xi / self.width * u


@dataclass(frozen=True)
class Layer:
    """A slab lo <= coordinate `axis` <= hi [m] made of `material` instead of the scene's base
    material (later layers win where they overlap). Layers are how a material interface is set."""

    axis: str
    lo: float
    hi: float
    material: Material

    def __post_init__(self):
        if self.axis not in ("x", "z", "y"):
            raise SceneError("layers.axis", f"got {self.axis!r}", "use \"x\", \"z\" or \"y\"")
        if not self.hi > self.lo:
            raise SceneError("layers.hi", f"must exceed lo ({self.lo}), got {self.hi}", "give lo < hi in m")


@dataclass(frozen=True)
class Line:
    """n receivers evenly from start to end (reference coordinates, [m])."""

    start: tuple[float, ...]
    end: tuple[float, ...]
    n: int
    name: str = ""


@dataclass(frozen=True)
class Receivers:
    """Receiver points (x, z[, y]) and lines; traces are sampled every `interval` seconds."""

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

    "curl" (2D) adds receiver traces of the local rotation (du_z/dx - du_x/dz)/2 computed by both
    solvers with one operator from their node displacements (`mpsfdm.lattice.node_curl`)."""

    snapshot_times: tuple[float, ...] = ()
    snapshot_steps: tuple[int, ...] = ()
    fields: tuple[str, ...] = ("ux", "uz")
    energy: bool = False
    energy_interval: float = 0.0  # 0: every time step


@dataclass(frozen=True)
class Scene:
    """The whole problem; discretisation (spacing, order, radius, time step) lives in solver configs."""

    name: str
    material: Material
    geometry: Geometry
    duration: float
    boundaries: Boundaries = field(default_factory=Boundaries)
    forces: tuple[PointForce, ...] = ()
    plane_waves: tuple[PlaneWave, ...] = ()
    receivers: Receivers = field(default_factory=Receivers)
    output: Output = field(default_factory=Output)
    layers: tuple[Layer, ...] = ()

    def __post_init__(self):
        _require_finite(self, "")
        dim = self.geometry.dim
        n_receivers = len(self.receivers.points) + sum(ln.n for ln in self.receivers.lines)
        for k, ln in enumerate(self.receivers.lines):
            if ln.n < 1:
                raise SceneError(f"receivers.lines[{k}].n", f"must be >= 1, got {ln.n}", "give the number of receivers")
        if n_receivers > MAX_RECEIVERS:
            raise SceneError("receivers", f"{n_receivers} receivers, more than {MAX_RECEIVERS}",
                             "use fewer line points (traces of every point are kept in memory)")
        if self.receivers.interval < 0:
            raise SceneError("receivers.interval", f"must be >= 0, got {self.receivers.interval}",
                             "give the sampling interval in s (0: every step)")
        if self.output.energy_interval < 0:
            raise SceneError("output.energy_interval", f"must be >= 0, got {self.output.energy_interval}",
                             "give the interval in s (0: every step)")
        if any(k < 0 for k in self.output.snapshot_steps):
            raise SceneError("output.snapshot_steps", f"negative step in {self.output.snapshot_steps}",
                             "give step numbers >= 0")
        for k, layer in enumerate(self.layers):
            if layer.material.plane != self.material.plane:
                raise SceneError(f"layers[{k}].material.plane", "differs from the base material's",
                                 f"use plane = {self.material.plane!r} in every layer")
            if layer.axis == "y" and dim == 2:
                raise SceneError(f"layers[{k}].axis", "a 2D scene has no y axis", "use \"x\" or \"z\"")
        if not self.duration > 0:
            raise SceneError("duration", f"must be > 0, got {self.duration}", "give the simulated time in s")
        if dim == 3 and (self.boundaries.front is None or self.boundaries.back is None):
            raise SceneError("boundaries.front", "a 3D box needs front and back faces", "add [boundaries.front] and [boundaries.back]")
        if dim == 2 and (self.boundaries.front is not None or self.boundaries.back is not None):
            raise SceneError("boundaries.front", "front/back faces exist only in 3D", "remove them or set geometry.Ly")
        for k, p in enumerate(self.receivers.coordinates()):
            if len(p) != dim or not self.geometry.contains(*self._xzy(p)):
                raise SceneError(f"receivers[{k}]", f"point {p} is outside the body or has the wrong dimension",
                                 f"give (x, z{', y' if dim == 3 else ''}) inside [0, Lx] x [0, Lz]")
        for k, f in enumerate(self.forces):
            if not self.geometry.contains(f.x, f.z, f.y):
                raise SceneError(f"forces[{k}]", f"point ({f.x}, {f.z}) is outside the body", "move it inside")
        allowed = {"ux", "uz", "uy", "vx", "vz", "vy", "rotation", "curl"}
        for f in self.output.fields:
            if f not in allowed:
                raise SceneError("output.fields", f"unknown field {f!r}", f"use some of {sorted(allowed)}")
        if "curl" in self.output.fields and dim == 3:
            raise SceneError("output.fields", "curl traces are 2D only", "drop \"curl\" from a 3D scene's fields")
        for t in self.output.snapshot_times:
            if not 0 <= t <= self.duration * (1 + 1e-9):
                raise SceneError("output.snapshot_times", f"{t} s is outside [0, duration]", "drop it or extend duration")

    def warnings(self) -> list[str]:
        """Things that are allowed but probably not meant: one line each."""
        out = []
        drives = [(n, b) for n, b in self.edges() if b.kind == "driven"]
        if not drives and not self.forces and not self.plane_waves:
            out.append("the scene has no source (no driven edge, force or plane wave): every field stays zero")
        size = min(v for v in (self.geometry.Lx, self.geometry.Lz, self.geometry.Ly) if v is not None)
        for n, b in drives:
            if abs(b.wavelet.amplitude) > 0.01 * size:
                out.append(f"boundaries.{n}.wavelet.amplitude = {b.wavelet.amplitude:g} m is over 1 % of the body's "
                           f"smallest size ({size:g} m): the linear models assume small displacements")
        return out

    @staticmethod
    def _xzy(p):
        return (p[0], p[1], p[2]) if len(p) == 3 else (p[0], p[1])

    @property
    def dim(self) -> int:
        return self.geometry.dim

    def edges(self) -> list[tuple[str, Boundary]]:
        """[(edge name, Boundary)] for this dimension."""
        return self.boundaries.items(self.dim)

    def materials(self) -> tuple[Material, ...]:
        """The base material, then each layer's (index 0, 1, ...)."""
        return (self.material,) + tuple(layer.material for layer in self.layers)

    def material_index(self, coords: dict) -> np.ndarray:
        """Index into `materials()` at points {"x": array, "z": array[, "y"]} (arrays broadcast)."""
        shape = np.broadcast(*coords.values()).shape
        idx = np.zeros(shape, dtype=np.int64)
        for k, layer in enumerate(self.layers):
            c = np.broadcast_to(coords[layer.axis], shape)
            idx = np.where((c >= layer.lo - 1e-12) & (c <= layer.hi + 1e-12), k + 1, idx)
        return idx

    def fastest_cp(self) -> float:
        return max(m.cp(self.dim) for m in self.materials())

    def scale_displacement(self) -> float:
        """A displacement scale [m] of the loading, used to recognise a run that blows up."""
        amps = [abs(b.wavelet.amplitude) for _, b in self.edges() if b.wavelet is not None]
        amps += [abs(p.amplitude) for p in self.plane_waves]
        amps += [abs(f.wavelet.amplitude) / self.material.E for f in self.forces]
        return max(amps, default=1.0)


def _require_finite(obj, path: str) -> None:
    """Every number in a scene (nested dataclasses and tuples) must be finite."""
    import dataclasses
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            _require_finite(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(obj, (tuple, list)):
        for k, v in enumerate(obj):
            _require_finite(v, f"{path}[{k}]")
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise SceneError(path, f"must be a finite number, got {obj}", "give a finite value")
