"""The half of a scene (2D or 3D) that is mirror-symmetric about its horizontal mid-plane z = Lz/2.

A scene whose body, edges, loads and material are their own mirror images about z = Lz/2 has
displacements with ux even and uz odd about that plane; its upper half, with a symmetry edge in
place of the mid-plane, holds the whole field at about half the cost (both solvers: the FDM's
mirror images, the MPS's mirror rows, mps.edges). `mirror_half` returns that half, shifted to
z' = z - Lz/2, with every receiver of the whole scene mapped to its image in the half, in the
whole scene's order, so that a run of the half can be unfolded into the whole scene's Dataset
(mpsfdm.shared.unfold). The plane must be a node row at the run's spacing (Lz / (2 h) an integer),
where the FDM's symmetry nodes and the MPS's plane row sit.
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


def _plane_row(Lz: float, spacing: float) -> bool:
    half = Lz / (2.0 * spacing)
    return abs(half - round(half)) < 1e-6 and round(half) >= 1


def _mirror_force(f: PointForce, Lz: float) -> PointForce:
    return replace(f, z=Lz - f.z, fz=-f.fz)


def _same_force(f: PointForce, g: PointForce, Lz: float) -> bool:
    return abs(f.z - g.z) < 1e-9 * Lz and replace(f, z=g.z) == g


def symmetric_about_mid_plane(scene: Scene) -> bool:
    """Whether the scene is its own mirror image about z = Lz/2 (2D or 3D, one material, no cracks or
    plane waves): equal bottom and top edges of a kind that images (free, fixed or absorbing), the
    other edges (faces) driven along their normal if at all and none a symmetry edge, and forces
    in mirror pairs or on the plane along it."""
    if scene.layers or scene.cracks or scene.plane_waves:
        return False
    b = scene.boundaries
    if b.bottom != b.top or b.bottom.kind not in ("free", "fixed", "absorbing"):
        return False
    sides = (b.left, b.right) + ((b.front, b.back) if scene.dim == 3 else ())
    if any((e.kind == "driven" and e.direction != "normal") or e.kind == "symmetry" for e in sides):
        return False
    Lz = scene.geometry.Lz
    mid = 0.5 * Lz
    for f in scene.forces:
        if abs(f.z - mid) < 1e-9 * Lz:
            if f.fz != 0.0:
                return False
        elif not any(_same_force(_mirror_force(f, Lz), g, Lz) for g in scene.forces):
            return False
    return True


def mirror_half(scene: Scene, spacing: float) -> Scene | None:
    """The upper half of a scene symmetric about z = Lz/2 (z' = z - Lz/2, a symmetry edge at z' = 0),
    or None when the scene is not symmetric, the plane is not a node row at `spacing`, or a force
    off the plane lies within NEAR_PLANE spacings of it."""
    Lz = scene.geometry.Lz
    if not symmetric_about_mid_plane(scene) or not _plane_row(Lz, spacing):
        return None
    mid = 0.5 * Lz
    if any(1e-9 * Lz < abs(f.z - mid) < NEAR_PLANE * spacing for f in scene.forces):
        return None
    points = tuple((p[0], abs(p[1] - mid)) + tuple(p[2:]) for p in scene.receivers.coordinates())
    forces = tuple(replace(f, z=f.z - mid) for f in scene.forces if f.z >= mid - 1e-9 * Lz)
    return replace(scene, name=f"{scene.name}_upper_half", geometry=replace(scene.geometry, Lz=mid),
                   boundaries=replace(scene.boundaries, bottom=Boundary("symmetry")), forces=forces,
                   receivers=Receivers(points=points, interval=scene.receivers.interval))


def mirrored_rows(Lz: float, spacing: float) -> list[tuple[int, bool]]:
    """Per node row k of the whole body (z = k h), (the half's row, whether it lies below the plane and
    so is the mirror image: uz, vz and rotations flip there)."""
    K = int(round(Lz / (2.0 * spacing)))
    n = 2 * K + 1
    return [(abs(k - K), k < K) for k in range(n)]


