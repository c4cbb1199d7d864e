"""Symmetry and absorbing edges of the MPS: rows of particles beyond the body (the halo).

"symmetry": 2 x reach rows of mirror particles beyond the plane (reach: the lattice rows within
re l0), each set after every step to the mirror image of its partner inside: the normal component
of displacement and velocity odd, the tangential ones even, the rotation (an axial vector) odd in
its in-plane components. A body particle's neighbours then see the full model's neighbourhood
through both of a scheme's neighbour passes (pressure then force; LSMPS's K v then K y), so the
half model equals the full model's half to rounding. On the node layout the plane's own row is
projected onto the symmetric states (zero normal displacement and rotation).

"absorbing": `width` rows of the body's material beyond the edge (a graded sponge in the manner of
Cerjan et al. 1985, Geophysics 50, 705, applied as a velocity damping): after every step the
velocities and rotation rates of a layer particle at depth s (spacings beyond the edge) are
multiplied by exp(-d(s) dt), d(s) = d_max (s / width)^POWER, the rates of two layers adding at a corner.
A wave in u'' = c^2 u_xx - d u' decays in space at d / (2c) whatever its frequency, so d_max =
(POWER + 1) cp ln(1/R) / (width l0) gives the P wave the round trip amplitude R through the layer (the S
wave, slower, is damped more); the layer's outer end is a free edge. The grading's own
reflection falls as the layer widens in wavelengths (the reflection table of studies.absorbing).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from scene import EDGES, Scene, SceneError

from . import _edges

# the design round-trip amplitude of a P wave through the layer (the grading's reflection, not this, dominates)
ROUND_TRIP = 1e-2
POWER = 2  # the profile's power: d(s) = d_max (s / width)^POWER
# the layer's width in dominant P wavelengths cp T of the scene's longest source period when
# config.absorbing_width is 0: the reflection table's choice for <= 1 % body and <= 2 % Rayleigh
DEFAULT_WAVELENGTHS = 1.75


@dataclass
class Mirror:
    """Mirror particles of one symmetry edge: `ghost[k]` is set to the image of `partner[k]` across
    the plane normal to column `normal`; plane[k] = 1 on the plane's own row (ghost == partner),
    which is projected onto its symmetric part."""

    ghost: np.ndarray
    partner: np.ndarray
    normal: int
    plane: np.ndarray


@dataclass
class Halo:
    """The rows beyond the body: extra rows per axis below (lo) and above (hi) the body's, the
    mirrors in edge order, the damped layer particles with their damping rates [1/s], which
    particles lie in the body, and each particle's share of the body in the energies (0 beyond it,
    1/2 on a symmetry plane's own row in the node layout: the row the whole body holds once)."""

    lo: dict[str, int]
    hi: dict[str, int]
    mirrors: list[Mirror] = field(default_factory=list)
    damped: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    rate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inside: np.ndarray | None = None
    share: np.ndarray | None = None

    @property
    def empty(self) -> bool:
        return not any(self.lo.values()) and not any(self.hi.values())


def reach(re: float) -> int:
    """Lattice rows within re l0 of a particle (distance k l0 < re l0)."""
    return max(1, math.ceil(re - 1e-9) - 1)


def halo_edges(scene: Scene) -> list[tuple[str, str]]:
    return [(n, b.kind) for n, b in scene.edges() if b.kind in ("symmetry", "absorbing")]


def default_width(scene: Scene, l0: float) -> int:
    """Layer rows of DEFAULT_WAVELENGTHS dominant P wavelengths (cp x the longest source period)."""
    cp = scene.material.cp(scene.dim)
    periods = [f.wavelet.resolved_period(cp) for f in scene.forces]
    periods += [b.wavelet.resolved_period(cp) for _, b in scene.edges() if b.wavelet is not None]
    periods += [4.0 * pw.width / pw.speed(scene.material, scene.dim) for pw in scene.plane_waves]  # ~ the full width
    period = max(periods) if periods else 20 * l0 / cp
    return max(4, math.ceil(DEFAULT_WAVELENGTHS * cp * period / l0))


def check_halo(scene: Scene) -> None:
    """Refuse the scenes a halo cannot serve: a driven or fixed edge meeting an absorbing edge at a
    corner, a crack with a halo (a load or a drive across a symmetry plane is refused by the scene).
    A symmetry edge meeting a driven or fixed edge is served: its mirror rows span the driven
    column, whose constraint then holds them too (node layout), or the ghost rows, whose corner
    particles are images of images whichever image is taken last (cell layout).
    A layer wider than the body is served: a sponge must span about 1.75 dominant P wavelengths,
    often more than the region a scene looks at."""
    kinds = {n: b.kind for n, b in scene.edges()}
    for name, kind in halo_edges(scene):
        axis, _ = EDGES[name]
        if kind == "symmetry":
            continue
        for other, k in kinds.items():
            if k in ("driven", "fixed") and EDGES[other][0] != axis:
                raise SceneError(f"boundaries.{name}.kind", f"the {kind} edge meets the {k} edge {other!r} at a corner, "
                                 "where the MPS cannot serve both", f"make {name!r} free or {other!r} free")
    if scene.cracks and halo_edges(scene):
        raise SceneError("cracks", "cracks do not run with symmetry or absorbing MPS edges",
                         "use free, fixed or driven edges for a cracked MPS scene")


def halo_rows(scene: Scene, re: float, width: int) -> tuple[dict[str, int], dict[str, int]]:
    """(rows below, rows above) the body per axis: 2 reach(re) per symmetry edge, `width` per absorbing edge."""
    axes = ("x", "z") if scene.dim == 2 else ("x", "y", "z")
    lo, hi = {a: 0 for a in axes}, {a: 0 for a in axes}
    for name, kind in halo_edges(scene):
        axis, side = EDGES[name]
        (hi if side else lo)[axis] = 2 * reach(re) if kind == "symmetry" else width
    return lo, hi


def build_halo(scene: Scene, counts: dict[str, int], lo: dict[str, int], hi: dict[str, int], axes: tuple[str, ...],
               cell: bool, l0: float, re: float, width: int) -> Halo:
    """The halo of a lattice with `counts` particles per axis (array order `axes`), of which lo[a] and
    hi[a] rows lie beyond the body below and above (node or cell layout; the cell layout's ghost
    rows of driven and fixed edges included)."""
    halo = Halo(dict(lo), dict(hi))
    shape = tuple(counts[a] for a in axes)
    flat = np.arange(int(np.prod(shape))).reshape(shape)
    index = np.indices(shape)
    inside = np.ones(shape, bool)  # the cell layout's ghost rows of driven and fixed edges count as inside, as before
    for name, _ in halo_edges(scene):
        axis, side = EDGES[name]
        k = axes.index(axis)
        inside &= index[k] >= lo[axis] if side == 0 else index[k] < counts[axis] - hi[axis]
    halo.inside = inside.ravel()
    cols = ("x", "z") if scene.dim == 2 else ("x", "y", "z")
    rate = np.zeros(shape)
    cp = scene.material.cp(scene.dim)
    d_max = (POWER + 1) * cp * math.log(1.0 / ROUND_TRIP) / (max(width, 1) * l0)
    for name, kind in halo_edges(scene):
        axis, side = EDGES[name]
        k = axes.index(axis)
        first, last = lo[axis], counts[axis] - 1 - hi[axis]  # the body's outer rows
        rows = lambda i: np.take(flat, i, axis=k).ravel()
        if kind == "symmetry":
            need = 2 * reach(re) + (0 if cell else 1)  # the mirror rows' partners lie inside the body
            if last - first + 1 < need:
                raise SceneError(f"boundaries.{name}.kind", f"a symmetry edge mirrors {need} rows of the body, and it is "
                                 f"{last - first + 1} rows deep along {axis} at spacing {l0:g} m",
                                 f"make the body at least {need - (0 if cell else 1)} spacings deep along {axis}, or use a finer spacing")
            pairs = [] if cell else [(first if side == 0 else last,) * 2]  # the node layout's plane row
            for j in range(1, 2 * reach(re) + 1):
                inner = j - 1 if cell else j
                pairs.append((first - j, first + inner) if side == 0 else (last + j, last - inner))
            ghost = np.concatenate([rows(g) for g, _ in pairs])
            partner = np.concatenate([rows(q) for _, q in pairs])
            halo.mirrors.append(Mirror(ghost, partner, cols.index(axis), (ghost == partner).astype(np.uint8)))
        else:
            depth = (first - index[k] if side == 0 else index[k] - last).astype(float)
            if cell:
                depth -= 0.5  # the cell layout's edge is the face l0/2 beyond its outer row
            rate += np.where(depth > 0, d_max * (np.clip(depth, 0, None) / width) ** POWER, 0.0)
    halo.share = halo.inside.astype(float)
    for m in halo.mirrors:  # a plane row's own share, a quarter where two planes meet
        halo.share[m.ghost[m.plane == 1]] *= 0.5
    halo.damped = np.flatnonzero(rate.ravel() > 0)
    halo.rate = rate.ravel()[halo.damped]
    return halo


class Sponge:
    """The absorbing layers' damping: per damped particle the step's decay exp(-d dt)."""

    def __init__(self, halo: Halo, dt: float, dtype: np.dtype):
        self.index = halo.damped
        self.decay = np.exp(-halo.rate * dt).astype(dtype)

    def warm_up(self, vel: np.ndarray, omega: np.ndarray) -> None:
        """Compile or load the damping kernel (on no particle) outside the timed loop."""
        _edges.damp(vel, omega, self.index[:0], self.decay[:0])

    def damp(self, vel: np.ndarray, omega: np.ndarray) -> None:
        """The velocity damping of the step just taken: v <- exp(-d dt) v (and the rotation rates)."""
        if len(self.index):
            _edges.damp(vel, omega, self.index, self.decay)


def set_mirrors(halo: Halo, pos: np.ndarray, vel: np.ndarray, x0: np.ndarray, theta: np.ndarray | None,
                omega: np.ndarray, quat: np.ndarray | None) -> None:
    """Each mirror particle set to the image of its partner (mps._edges), in edge order: a corner's
    ghosts, set by the first edge from stale partners, are set again by the second from fresh ones."""
    for m in halo.mirrors:
        _edges.mirror_translations(pos, vel, x0, m.ghost, m.partner, m.plane, m.normal)
        if theta is not None:
            _edges.mirror_rotations_2d(theta, omega, m.ghost, m.partner, m.plane)
        else:
            _edges.mirror_rotations_3d(quat, omega, m.ghost, m.partner, m.plane, m.normal)
