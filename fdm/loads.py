"""Point forces of a scene on the staggered grid: body forces on velocity nodes, and loads on a
free face as normal tractions on its stress plane (fdm._edges applies them with the images)."""
from __future__ import annotations

import numpy as np

from scene import EDGES, PointForce, Scene, SceneError

from .edges import EdgeRules
from .grid import VELOCITY_NAME, G
from .model import Fields, Medium


def free_face_of(scene: Scene, f: PointForce, i: int) -> tuple[str, int] | None:
    """(axis, side) of the free face a point force lies on, or None for a force inside the body
    (or on a face that is not free, where it stays a body force)."""
    L = {"x": scene.geometry.Lx, "z": scene.geometry.Lz, "y": scene.geometry.Ly}
    pos = {"x": f.x, "z": f.z, "y": f.y}
    kinds = {EDGES[name]: b.kind for name, b in scene.edges()}
    axes = ("x", "z") if scene.dim == 2 else ("x", "y", "z")
    faces = [(a, side) for a in axes for side in (0, 1)
             if abs(pos[a] - side * L[a]) <= 1e-9 * L[a] and kinds[(a, side)] == "free"]
    if not faces:
        return None
    if len(faces) > 1:
        raise SceneError(f"forces[{i}]", "a load on an edge or corner where free faces meet is not supported",
                         "move the force along the face, away from the corner")
    axis = faces[0][0]
    comps = {"x": f.fx, "z": f.fz, "y": f.fy}
    if any(comps[a] != 0.0 for a in axes if a != axis):
        raise SceneError(f"forces[{i}]", "a load on a free face must be normal to it (tangential surface "
                         "tractions are not modelled)", f"set the force's components other than f{axis} to 0")
    return faces[0]


def force_terms(scene: Scene, fields: Fields, medium: Medium, edges: EdgeRules) -> tuple[list, list]:
    """Body forces: (field, index, scale, wavelet) per point-force component, applied to the
    nearest velocity node as a force density. Surface loads (a point force on a free face): (edge
    slot, j, k, scale, wavelet), the normal traction s_nn = scale * wavelet at node (j, k) of the
    edge's plane (fdm.edges.EdgeRules.plane), scale = f_n / h^(d-1)."""
    grid, origin = fields.grid, fields.origin
    body, surface = [], []
    for i, f in enumerate(scene.forces):
        comps = {"x": f.fx, "z": f.fz, "y": f.fy}
        pos = {"x": f.x, "z": f.z, "y": f.y}
        face = free_face_of(scene, f, i)
        if face is not None:
            axis, side = face
            plane = tuple(int(round(pos[b] / grid.h)) + origin[b] + G for b in grid.axes if b != axis)
            e = edges.edges.index(face)
            surface.append((e, *edges.plane_index(e, plane), comps[axis] / grid.h ** (grid.dim - 1), f.wavelet))
            continue
        for a in grid.axes:
            if comps[a] == 0.0:
                continue
            name = VELOCITY_NAME[a]
            idx = []
            for b in grid.axes:
                shift = 0.5 if b in grid.stagger[name] else 0.0
                k = int(round(pos[b] / grid.h - shift)) + origin[b]
                k = min(max(k, 0), grid.n[b] - 1 - (1 if shift else 0))
                idx.append(k + G)
            rho = 1.0 / float(medium.coef["b" + a][tuple(idx)]) if medium.layered else medium.rho
            scale = comps[a] / (rho * grid.h ** grid.dim)
            body.append((name, tuple(idx), scale, f.wavelet))
    return body, surface


def force_increments(forces: list, cp: float, dt: float, n0: int, k: int, dtype: np.dtype) -> np.ndarray:
    """Per step n0 ... n0+k-1 and body force, the velocity increment dt f(t^n) / (rho h^d), in the
    fields' precision."""
    times = (n0 + np.arange(k)) * dt
    famp = np.zeros((k, len(forces)))
    for f, (_, _, scale, wav) in enumerate(forces):
        famp[:, f] = dt * scale * wav.evaluate(times, cp)[0]
    return famp.astype(dtype)


def load_slots(loads: list) -> np.ndarray:
    """(edge, j, k) per surface load, as fdm._edges.surface_loads takes them."""
    return np.array([load[:3] for load in loads], dtype=np.int64).reshape(-1, 3)


def load_tractions(loads: list, cp: float, dt: float, n0: int, k: int) -> np.ndarray:
    """The surface loads' normal tractions at t^n0 ... t^(n0+k) [step, load] in double (steps n0 ...
    n0+k-1 each read T^n and T^{n+1})."""
    times = (n0 + np.arange(k + 1)) * dt
    T = np.zeros((k + 1, len(loads)))
    for q, (*_, scale, wav) in enumerate(loads):
        T[:, q] = scale * wav.evaluate(times, cp)[0]
    return T
