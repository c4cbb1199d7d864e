"""Lattice helpers both solvers share: node counts, multilinear receiver interpolation, the
receiver block of the Dataset and the curl operator."""
from __future__ import annotations

import math

import numpy as np

from scene import Scene, SceneError

AXES = {2: ("z", "x"), 3: ("z", "y", "x")}  # array order of both solvers' node fields, last fastest


def node_counts(scene: Scene, h: float) -> dict[str, int]:
    """Nodes per axis; every length must be a whole number (>= 2) of spacings."""
    n = {}
    for a, L in (("x", scene.geometry.Lx), ("z", scene.geometry.Lz), ("y", scene.geometry.Ly)):
        if L is None:
            continue
        cells = L / h
        if abs(cells - round(cells)) > 1e-6 * max(1.0, cells) or round(cells) < 2:
            raise SceneError(f"geometry.L{a}", f"{L} m is not a whole number (>= 2) of spacings {h} m",
                             "choose config.spacing that divides every length")
        n[a] = int(round(cells)) + 1
    return n


def lattice_interpolator(points: list[tuple[float, ...]], h: float, n: dict[str, int],
                         axes: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(indices, weights), each (n_points, 2^d): value = sum(w * f.ravel()[idx], 1) interpolates
    a node field (array order `axes`, last fastest) multilinearly at reference points (x, z[, y])."""
    rows_i, rows_w = [], []
    shape = tuple(n[a] for a in axes)
    for p in points:
        pos = dict(zip(("x", "z", "y"), p))
        corners = [((), 1.0)]
        for a in axes:
            s = pos[a] / h
            i0 = min(int(math.floor(s)), n[a] - 2)
            fr = s - i0
            corners = [(c + (i0,), w * (1 - fr)) for c, w in corners] + [(c + (i0 + 1,), w * fr) for c, w in corners]
        rows_i.append([np.ravel_multi_index(c, shape) for c, _ in corners])
        rows_w.append([w for _, w in corners])
    return np.array(rows_i), np.array(rows_w)


def receiver_line_names(scene: Scene) -> list[str]:
    names = ["" for _ in scene.receivers.points]
    for ln in scene.receivers.lines:
        names += [ln.name] * ln.n
    return names


def receiver_block(scene: Scene, times: list, traces: dict[str, list]) -> dict | None:
    """The `receivers` argument of schema.build_dataset from per-sample lists of trace values
    (None for a scene without receivers)."""
    points = scene.receivers.coordinates()
    if not points:
        return None
    rc = np.array(points)
    coords = {"receiver_x": rc[:, 0], "receiver_z": rc[:, 1]}
    if scene.dim == 3:
        coords["receiver_y"] = rc[:, 2]
    return {"coords": coords, "line": receiver_line_names(scene), "time": times,
            "traces": {k: np.array(v).T for k, v in traces.items()}}


def node_curl(ux: np.ndarray, uz: np.ndarray, h: float) -> np.ndarray:
    """(du_z/dx - du_x/dz)/2 on (z, x) node arrays: the local rotation, positive from x towards z,
    with numpy.gradient (second-order central inside, one-sided second-order on the edges). Both
    solvers use this one operator, so their curl traces differ only by their displacements."""
    return 0.5 * (np.gradient(uz, h, axis=1, edge_order=2) - np.gradient(ux, h, axis=0, edge_order=2))
