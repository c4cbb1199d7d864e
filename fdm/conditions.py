"""Per-step edge condition codes of a scene (one definition for every stepper) and its sources' frequency."""
from __future__ import annotations

import numpy as np

from scene import Scene

from ._edges import MIRROR, TRACTION, VELOCITY

# the scene's edge kinds as (normal, tangential) codes; absorbing: the CPML closed by a rigid outer plane
CONDITION_CODES = {"free": (TRACTION, TRACTION), "fixed": (VELOCITY, VELOCITY), "symmetry": (MIRROR, MIRROR),
                   "absorbing": (VELOCITY, VELOCITY)}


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
        other = TRACTION if b.others == "free" else VELOCITY
        u, _ = b.wavelet.evaluate(t_u, cp)
        _, v = b.wavelet.evaluate(t_v, cp)
        if b.direction == "normal":
            modes[:, e] = (VELOCITY, other)
            vals[:, e, 0], vals[:, e, 1] = 2.0 * v, 2.0 * u
        else:
            modes[:, e] = (other, VELOCITY)
            vals[:, e, 2], vals[:, e, 3] = v, u
        if b.after == "free":
            released = t_v > b.wavelet.end_time(cp)
            modes[released, e] = (TRACTION, TRACTION)
            vals[released, e] = 0.0
    return modes, vals


def source_frequency(scene: Scene) -> float:
    """Dominant frequency of the scene's sources [Hz] (the CPML's alpha_max = pi f0)."""
    cp = scene.material.cp(scene.dim)
    wavelets = [f.wavelet for f in scene.forces] + [b.wavelet for _, b in scene.edges() if b.kind == "driven"]
    if wavelets:
        return 1.0 / wavelets[0].resolved_period(cp)
    return cp / (10.0 * min(pw.width for pw in scene.plane_waves)) if scene.plane_waves else 1.0
