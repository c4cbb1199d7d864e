"""The whole problem: the plate (or box), its boundaries, sources, receivers and output plan, validated
together; one definition for both solvers. Its parts are in scene.parts and scene.bodies."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .bodies import Crack, Layer
from .errors import SceneError
from .material import Material
from .parts import EDGES, MAX_RECEIVERS, Boundaries, Boundary, Geometry, Output, PlaneWave, PointForce, Receivers


@dataclass(frozen=True)
class Scene:
    """The whole problem; discretisation (spacing, order, radius, time step) lives in solver configs.

    name : the scene's name (a preset's name, or any label)
    material : the body's material (the base material where layers are set)
    geometry : the body's size
    duration : simulated time [s]
    boundaries : the condition on each edge (2D) or face (3D)
    forces : point (2D: line) forces
    plane_waves : initial plane waves travelling in +x
    receivers : where displacement traces are recorded
    output : snapshots, fields and energy to keep
    layers : slabs of other materials (material interfaces)
    cracks : straight traction-free cracks (2D)
    """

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
    cracks: tuple[Crack, ...] = ()

    def __post_init__(self):
        _require_finite(self, "")
        self._check_cracks()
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
        self._check_symmetric_forces()
        self._check_symmetric_drives()
        allowed = {"ux", "uz", "uy", "vx", "vz", "vy", "rotation", "curl"}
        for f in self.output.fields:
            if f not in allowed:
                raise SceneError("output.fields", f"unknown field {f!r}", f"use some of {sorted(allowed)}")
        if "curl" in self.output.fields and dim == 3:
            raise SceneError("output.fields", "curl traces are 2D only", "drop \"curl\" from a 3D scene's fields")
        for t in self.output.snapshot_times:
            if not 0 <= t <= self.duration * (1 + 1e-9):
                raise SceneError("output.snapshot_times", f"{t} s is outside [0, duration]", "drop it or extend duration")

    def _check_symmetric_forces(self) -> None:
        """A force on a symmetry plane stands for itself and its mirror image: a component across
        the plane would be cancelled by its image, so the scene is refused (one rule for both solvers)."""
        L = {"x": self.geometry.Lx, "z": self.geometry.Lz, "y": self.geometry.Ly}
        for name, b in self.edges():
            if b.kind != "symmetry":
                continue
            axis, side = EDGES[name]
            for k, f in enumerate(self.forces):
                at = {"x": f.x, "z": f.z, "y": f.y}[axis]
                if abs(at - side * L[axis]) < 1e-9 * max(L[axis], 1.0) and getattr(f, "f" + axis) != 0.0:
                    raise SceneError(f"forces[{k}].f{axis}", f"the force on the symmetry plane {name!r} pushes across it, "
                                     "which is not symmetric", f"set f{axis} = 0 or make {name!r} free")

    def _check_symmetric_drives(self) -> None:
        """A driven edge meeting a symmetry edge at a corner must move along the plane: a drive across
        it (a tangential drive on an edge normal to the plane) is its own mirror image only when zero."""
        for name, b in self.edges():
            if b.kind != "symmetry":
                continue
            axis = EDGES[name][0]
            for other, d in self.edges():
                if d.kind == "driven" and EDGES[other][0] != axis and d.driven_axis(EDGES[other][0]) == axis:
                    raise SceneError(f"boundaries.{other}.direction", f"the drive of {other!r} moves across the symmetry "
                                     f"plane {name!r}, which is not symmetric", f"drive along the plane or make {name!r} free")

    def _check_cracks(self) -> None:
        """Each crack lies inside the body with its line strictly inside; no two cracks touch."""
        L = {"x": self.geometry.Lx, "z": self.geometry.Lz}
        for k, c in enumerate(self.cracks):
            if self.dim != 2:
                raise SceneError(f"cracks[{k}]", "cracks are 2D only", "drop the cracks or use a 2D scene")
            line, lo, hi = c.span()
            if not 0 < line < L[c.normal]:
                raise SceneError(f"cracks[{k}]", f"its line {c.normal} = {line} m is not strictly inside (0, {L[c.normal]})",
                                 "an edge is already a free surface: move the crack inside the body")
            if lo < 0 or hi > L[c.tangent]:
                raise SceneError(f"cracks[{k}]", f"it runs from {c.tangent} = {lo} to {hi} m, outside [0, {L[c.tangent]}]",
                                 "keep both ends inside the body")
        for k, a in enumerate(self.cracks):
            for m, b in enumerate(self.cracks[:k]):
                if _segments_touch(a, b):
                    raise SceneError(f"cracks[{k}]", f"touches cracks[{m}]", "keep cracks apart (branching is not modelled)")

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

    def courant_step(self, courant: float, spacing: float) -> float:
        """A run's dt from its Courant number: courant h / cp (cp of the fastest material), shortened
        to land on every snapshot time where a step within 10 % of it does (`snapped_step`): a
        snapshot on a step is that step's state; off the steps the solvers interpolate it linearly
        between the two steps around it (mpsfdm.shared.timeloop.Schedule), an O(dt^2) error."""
        return self.snapped_step(courant * spacing / self.fastest_cp(), 1.1)

    def snapped_step(self, dt: float, slack: float) -> float:
        """The largest dt' <= dt on which every snapshot time falls on a step (to 1e-6 of a step),
        or dt when no such dt' >= dt / slack exists."""
        times = [t for t in self.output.snapshot_times if t > 0]
        if not times:
            return dt
        on_steps = lambda step: all(abs(t / step - round(t / step)) < 1e-6 for t in times)
        if on_steps(dt):  # already on every time (to their rounding): kept as it is
            return dt
        t_ref = max(times)
        n0 = math.ceil(t_ref / dt)
        for n in range(n0, math.floor(slack * n0) + 1):
            if all(abs(t * n / t_ref - round(t * n / t_ref)) < 1e-6 for t in times):
                return t_ref / n
        return dt

    def shortest_wavelength(self) -> float:
        """The shortest wavelength [m] the loading sends into the body: the slowest shear speed times
        the shortest period of any drive or force (Wavelet.shortest_period), and for a plane
        Gaussian pulse exp(-(x/w)^2) the wavelength 2 pi w / 3 at which its spectrum has fallen
        to 10 %."""
        cs = min(m.cs() for m in self.materials())
        cp = self.fastest_cp()
        periods = [b.wavelet.shortest_period(cp) for _, b in self.edges() if b.wavelet is not None]
        periods += [f.wavelet.shortest_period(cp) for f in self.forces]
        lengths = [cs * t for t in periods] + [2 * math.pi * p.width / 3 for p in self.plane_waves]
        if not lengths:
            raise SceneError("forces", "the scene has no drive, force or plane wave: no wavelength to resolve",
                             "add a source")
        return min(lengths)

    def scale_displacement(self) -> float:
        """A displacement scale [m] of the loading, used to recognise a run that blows up."""
        amps = [abs(b.wavelet.amplitude) for _, b in self.edges() if b.wavelet is not None]
        amps += [abs(p.amplitude) for p in self.plane_waves]
        amps += [abs(f.wavelet.amplitude) / self.material.E for f in self.forces]
        return max(amps, default=1.0)


def _segments_touch(a: Crack, b: Crack) -> bool:
    """Whether two axis-aligned crack segments share a point."""
    ax = sorted((a.start[0], a.end[0])), sorted((a.start[1], a.end[1]))
    bx = sorted((b.start[0], b.end[0])), sorted((b.start[1], b.end[1]))
    return all(p[0] <= q[1] and q[0] <= p[1] for p, q in zip(ax, bx))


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
