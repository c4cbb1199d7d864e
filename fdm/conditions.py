"""Per-step edge conditions of a scene (one definition for both steppers) and its sources' frequency."""
from __future__ import annotations

import numpy as np

from scene import EDGES, Scene

from ._blocked import MIRROR, TRACTION
from ._blocked import VELOCITY as VELOCITY_BC
from .grid import EdgeState, Grid

CONDITION_CODES = {"free": (TRACTION, TRACTION), "fixed": (VELOCITY_BC, VELOCITY_BC), "symmetry": (MIRROR, MIRROR),
                   "absorbing": (VELOCITY_BC, VELOCITY_BC)}  # absorbing: the CPML closed by a rigid outer plane
CONDITION_NAMES = {TRACTION: "traction", VELOCITY_BC: "velocity", MIRROR: "mirror"}


def edge_conditions(scene: Scene, dt: float, n0: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Per step n0 ... n0+k-1 and edge of scene.edges(): the (normal, tangential) condition codes
    [k, edges, 2] and the offsets (2 vn, 2 un, vt, ut) [k, edges, 4], vn and vt at t^{n+1/2}, un and
    ut at t^{n+1}; a driven edge with after = "free" turns traction-free once its wavelet has ended."""
    steps = np.arange(n0, n0 + k)
    t_v, t_u = (steps + 0.5) * dt, (steps + 1.0) * dt
    cp = scene.material.cp(scene.dim)
    edges = scene.edges()
    modes = np.zeros((k, len(edges), 2), dtype=np.int64)
    vals = np.zeros((k, len(edges), 4))
    for e, (_, b) in enumerate(edges):
        if b.kind != "driven":
            modes[:, e] = CONDITION_CODES[b.kind]
            continue
        other = TRACTION if b.others == "free" else VELOCITY_BC
        u, _ = b.wavelet.evaluate(t_u, cp)
        _, v = b.wavelet.evaluate(t_v, cp)
        if b.direction == "normal":
            modes[:, e] = (VELOCITY_BC, other)
            vals[:, e, 0], vals[:, e, 1] = 2.0 * v, 2.0 * u
        else:
            modes[:, e] = (other, VELOCITY_BC)
            vals[:, e, 2], vals[:, e, 3] = v, u
        if b.after == "free":
            released = t_v > b.wavelet.end_time(cp)
            modes[released, e] = (TRACTION, TRACTION)
            vals[released, e] = 0.0
    return modes, vals


def edge_states(scene: Scene, grid: Grid, dt: float, n: int) -> list[EdgeState]:
    """The conditions of step n as the two-pass step's EdgeStates (see edge_conditions)."""
    modes, vals = edge_conditions(scene, dt, n, 1)
    states = []
    for e, (name, _) in enumerate(scene.edges()):
        axis, side = EDGES[name]
        (vn2, un2, vt, ut), (normal, tangential) = vals[0, e], modes[0, e]
        states.append(EdgeState(axis, side, CONDITION_NAMES[normal], CONDITION_NAMES[tangential],
                                tuple(a for a in grid.axes if a != axis), vn=vn2 / 2, un=un2 / 2, vt=vt, ut=ut,
                                drive_axis="z" if axis != "z" else "x"))
    return states


def source_frequency(scene: Scene) -> float:
    """Dominant frequency of the scene's sources [Hz] (the CPML's alpha_max = pi f0)."""
    cp = scene.material.cp(scene.dim)
    wavelets = [f.wavelet for f in scene.forces] + [b.wavelet for _, b in scene.edges() if b.kind == "driven"]
    if wavelets:
        return 1.0 / wavelets[0].resolved_period(cp)
    return cp / (10.0 * min(pw.width for pw in scene.plane_waves)) if scene.plane_waves else 1.0
