"""The half (or, in 3D, the quarter) of a scene that is mirror-symmetric about its mid-planes.

A scene whose body, edges, loads and material are their own mirror images about z = Lz/2 has
displacements with ux (and uy) even and uz odd about that plane; its upper half, with a symmetry
edge in place of the mid-plane, holds the whole field at about half the cost (both solvers: the
FDM's mirror images, the MPS's mirror rows, mps.edges). In 3D the same holds about y = Ly/2 (uy
odd, ux and uz even), and a body symmetric about both planes runs as its quarter. `mirror_half`
returns one half, shifted to z' = z - Lz/2 (y' = y - Ly/2), with every receiver of the whole scene
mapped to its image in the half, in the whole scene's order, so that a run of the half can be
unfolded into the whole scene's Dataset (mpsfdm.shared.unfold); `mirror_model` takes every half
a scene has. The plane must be a node row at the run's spacing (L / (2 h) an integer), where the
FDM's symmetry nodes and the MPS's plane row sit.
"""
from __future__ import annotations

from dataclasses import replace

from .parts import Boundary, PointForce, Receivers
from .scene import Scene

# spacings from the plane within which a mirrored pair of forces is not served by the half: the
# sources' spread over the nodes (the order-4 FDM's reaches two nodes) crosses the plane, and the
# half then differs from the whole run (by 16-41 % at 0.5 h for every method, 2.5-3.1 % at 1.6 h
# for the FDM o4; exact from 2.6 h: generated pairs in 2D and 3D)
NEAR_PLANE = 3.0


def _plane_row(L: float, spacing: float) -> bool:
    half = L / (2.0 * spacing)
    return abs(half - round(half)) < 1e-6 and round(half) >= 1


# per mirror axis: its two faces, the geometry's length along it, the receiver coordinate's index
AXES = {"z": ("bottom", "top", "Lz", 1), "y": ("front", "back", "Ly", 2)}
PLANE_NAMES = {"z": "upper half", "y": "back half"}  # the half each mirror keeps (its far side)


def _mirror_force(f: PointForce, axis: str, L: float) -> PointForce:
    if axis == "z":
        return replace(f, z=L - f.z, fz=-f.fz)
    return replace(f, y=L - f.y, fy=-f.fy)


def _position(f: PointForce, axis: str) -> float:
    return f.z if axis == "z" else f.y


def _same_force(f: PointForce, g: PointForce, axis: str, L: float) -> bool:
    moved = replace(f, z=g.z) if axis == "z" else replace(f, y=g.y)
    return abs(_position(f, axis) - _position(g, axis)) < 1e-9 * L and moved == g


def symmetric_about(scene: Scene, axis: str = "z") -> bool:
    """Whether the scene is its own mirror image about its mid-plane normal to `axis` ("z"; "y" in
    3D), one material, no cracks or plane waves: equal faces across the plane of a kind that images
    (free, fixed or absorbing), the other faces driven along their normal if at all (a symmetry
    face among them is its own image: the quarter's), and forces in mirror pairs or on the plane
    along it."""
    if scene.layers or scene.cracks or scene.plane_waves or (axis == "y" and scene.dim != 3):
        return False
    lo_face, hi_face, length, _ = AXES[axis]
    b = scene.boundaries
    if getattr(b, lo_face) != getattr(b, hi_face) or getattr(b, lo_face).kind not in ("free", "fixed", "absorbing"):
        return False
    if any(e.kind == "driven" and e.direction != "normal" for name, e in scene.edges() if name not in (lo_face, hi_face)):
        return False
    L = getattr(scene.geometry, length)
    for f in scene.forces:
        if abs(_position(f, axis) - 0.5 * L) < 1e-9 * L:
            if (f.fz if axis == "z" else f.fy) != 0.0:
                return False
        elif not any(_same_force(_mirror_force(f, axis, L), g, axis, L) for g in scene.forces):
            return False
    return True


def mirror_half(scene: Scene, spacing: float, axis: str = "z") -> Scene | None:
    """The far half of a scene symmetric about its mid-plane normal to `axis` (z' = z - Lz/2 or
    y' = y - Ly/2, a symmetry face at 0), or None when the scene is not symmetric, the plane is not
    a node row at `spacing`, or a force off the plane lies within NEAR_PLANE spacings of it."""
    lo_face, _, length, index = AXES[axis]
    if not symmetric_about(scene, axis):
        return None
    L = getattr(scene.geometry, length)
    if not _plane_row(L, spacing):
        return None
    mid = 0.5 * L
    if any(1e-9 * L < abs(_position(f, axis) - mid) < NEAR_PLANE * spacing for f in scene.forces):
        return None
    fold = lambda p: tuple(abs(c - mid) if k == index else c for k, c in enumerate(p))
    shift = (lambda f: replace(f, z=f.z - mid)) if axis == "z" else (lambda f: replace(f, y=f.y - mid))
    forces = tuple(shift(f) for f in scene.forces if _position(f, axis) >= mid - 1e-9 * L)
    return replace(scene, name=f"{scene.name}_{PLANE_NAMES[axis].replace(' ', '_')}",
                   geometry=replace(scene.geometry, **{length: mid}),
                   boundaries=replace(scene.boundaries, **{lo_face: Boundary("symmetry")}), forces=forces,
                   receivers=Receivers(points=tuple(fold(p) for p in scene.receivers.coordinates()),
                                       interval=scene.receivers.interval))


def mirror_model(scene: Scene, spacing: float) -> tuple[Scene, list[tuple[str, Scene]]]:
    """The smallest model of a scene its mirror planes allow at `spacing`: its upper half where it
    has one, then (3D) that model's back half; with the steps [(axis, the scene before that mirror)]
    in the order they were taken (unfold in reverse: mpsfdm.shared.unfold.unfold_model). No step:
    the scene itself."""
    steps: list[tuple[str, Scene]] = []
    for axis in ("z", "y"):
        half = mirror_half(scene, spacing, axis)
        if half is not None:
            steps.append((axis, scene))
            scene = half
    return scene, steps


def mirrored_rows(L: float, spacing: float) -> list[tuple[int, bool]]:
    """Per node row k of the whole body along a mirror axis (k h), (the half's row, whether it lies
    below the plane and so is the mirror image: the normal components flip there)."""
    K = int(round(L / (2.0 * spacing)))
    n = 2 * K + 1
    return [(abs(k - K), k < K) for k in range(n)]
