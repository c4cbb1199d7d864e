"""Point forces of a scene on the staggered grid: body forces on velocity nodes, and loads on a
free face as normal tractions on its stress plane (fdm._edges applies them with the images)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from scene import EDGES, PointForce, SceneError

from .grid import VELOCITY_NAME, G

if TYPE_CHECKING:  # annotations only: fdm.run imports this module
    from .run import FDMRun


def free_face_of(run: FDMRun, f: PointForce, i: int) -> tuple[str, int] | None:
    """(axis, side) of the free face a point force lies on, or None for a force inside the body
    (or on a face that is not free, where it stays a body force)."""
    L = {"x": run.scene.geometry.Lx, "z": run.scene.geometry.Lz, "y": run.scene.geometry.Ly}
    pos = {"x": f.x, "z": f.z, "y": f.y}
    kinds = {EDGES[name]: b.kind for name, b in run.scene.edges()}
    faces = [(a, side) for a in run.grid.axes for side in (0, 1)
             if abs(pos[a] - side * L[a]) <= 1e-9 * L[a] and kinds[(a, side)] == "free"]
    if not faces:
        return None
    if len(faces) > 1:
        raise SceneError(f"forces[{i}]", "a load on an edge or corner where free faces meet is not supported",
                         "move the force along the face, away from the corner")
    axis = faces[0][0]
    comps = {"x": f.fx, "z": f.fz, "y": f.fy}
    if any(comps[a] != 0.0 for a in run.grid.axes if a != axis):
        raise SceneError(f"forces[{i}]", "a load on a free face must be normal to it (tangential surface "
                         "tractions are not modelled)", f"set the force's components other than f{axis} to 0")
    return faces[0]


def force_terms(run: FDMRun) -> tuple[list, list]:
    """Body forces: (field, flat index, scale, wavelet) per point-force component, applied to the
    nearest velocity node as a force density. Surface loads (a point force on a free face):
    (axis, side, plane index, scale, wavelet), the normal traction s_nn = scale * wavelet on the
    face's stress plane (fdm.grid), scale = f_n / h^(d-1)."""
    body, surface = [], []
    for i, f in enumerate(run.scene.forces):
        comps = {"x": f.fx, "z": f.fz, "y": f.fy}
        pos = {"x": f.x, "z": f.z, "y": f.y}
        face = free_face_of(run, f, i)
        if face is not None:
            axis, side = face
            plane = tuple(int(round(pos[b] / run.h)) + run.origin[b] + G for b in run.grid.axes if b != axis)
            surface.append((axis, side, plane, comps[axis] / run.h ** (run.dim - 1), f.wavelet))
            continue
        for a in run.grid.axes:
            if comps[a] == 0.0:
                continue
            name = VELOCITY_NAME[a]
            idx = []
            for b in run.grid.axes:
                shift = 0.5 if b in run.grid.stagger[name] else 0.0
                k = int(round(pos[b] / run.h - shift)) + run.origin[b]
                k = min(max(k, 0), run.grid.n[b] - 1 - (1 if shift else 0))
                idx.append(k + G)
            rho = 1.0 / float(run.coef["b" + a][tuple(idx)]) if run.layered else run.rho
            scale = comps[a] / (rho * run.h ** run.dim)
            body.append((name, tuple(idx), scale, f.wavelet))
    return body, surface


def surface_loads(run: FDMRun) -> None:
    """This step's surface tractions T(t^{n+1}) and rates (T^{n+1} - T^n)/dt into the loaded edges'
    plane arrays (fdm.edges.EdgeRules.plane[e, 2:4])."""
    cp = run.scene.material.cp(run.dim)
    t = np.array([run.n, run.n + 1]) * run.dt
    rules = run.edge_rules
    for e in {rules.edges.index((axis, side)) for axis, side, *_ in run.loads}:
        rules.plane[e, 2:4] = 0.0
    for axis, side, plane, scale, wav in run.loads:
        e = rules.edges.index((axis, side))
        j, k = rules.plane_index(e, plane)
        now, nxt = scale * wav.evaluate(t, cp)[0]
        rules.plane[e, 2, j, k] += nxt
        rules.plane[e, 3, j, k] += (nxt - now) / run.dt if run.dt > 0 else 0.0  # dt = 0: warm_up
