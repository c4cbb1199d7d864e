"""A run's cracks: the - face arrays, the views the crack kernels take (fdm/_cracks.py), the calls
per two-pass step, and the faces' share of node outputs and energy."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mpsfdm.shared.cracks import CrackNodes, crack_nodes
from scene import EDGES, ConfigError, Scene, SceneError

from . import _cracks
from ._cracks import META_COLUMNS
from .grid import DISPLACEMENT_NAME, VELOCITY_NAME, G, Grid, shear_name

MINUS_ROWS = ("vt", "ut", "stt")  # the rows of CrackFaces.minus_all, as fdm/_cracks.py indexes them


class CrackFaces:
    """The cracks of one order-2 2D run (see fdm._cracks for the rules)."""

    def __init__(self, scene: Scene, grid: Grid, F: dict[str, np.ndarray], origin: dict[str, int],
                 body_n: dict[str, int], lam: float, mu: float, rho: float, backend: str = "numba"):
        """backend "numpy": the crack rules run as plain Python over numpy arrays (the reference)."""
        if scene.layers:
            raise SceneError("cracks", "cracks in layered bodies are not modelled", "drop the layers or the cracks")
        if grid.order != 2:
            raise ConfigError("config.order", "cracks are modelled at order 2 only (a free face lowers the "
                             "stencil to order 2 anyway)", "use order = 2 for a scene with cracks")
        self.grid, self.F, self.h = grid, F, grid.h
        self.lam, self.mu, self.rho = lam, mu, rho
        self.has_u = "ux" in F
        kinds = {EDGES[name]: b.kind for name, b in scene.edges()}
        self.edge_index = {EDGES[name]: e for e, (name, _) in enumerate(scene.edges())}
        self.cracks: list[CrackNodes] = crack_nodes(scene, grid.h, body_n)
        self.names, self.views, self.meta = [], [], []
        for k, c in enumerate(self.cracks):
            for side, is_open in ((0, c.open_lo), (1, c.open_hi)):
                if is_open and kinds[(c.tangent, side)] == "absorbing":
                    raise SceneError(f"cracks[{k}]", "it ends on an absorbing edge", "end it inside the body or on another edge")
            turn = (lambda a: a) if c.normal == "z" else (lambda a: a.T)
            names = {"vt": VELOCITY_NAME[c.tangent], "vn": VELOCITY_NAME[c.normal], "stt": "s" + 2 * c.tangent,
                     "snn": "s" + 2 * c.normal, "snt": shear_name("x", "z")}
            if self.has_u:
                names["ut"] = DISPLACEMENT_NAME[c.tangent]
            self.names.append(names)
            self.views.append({key: turn(F[name]) for key, name in names.items()})
            t0 = G + origin[c.tangent]
            self.meta.append({"P": G + origin[c.normal] + c.line, "t0": t0, "p": (t0, t0 + body_n[c.tangent] - 1),
                              "ends": [self.edge_index[(c.tangent, s)] if o else -1
                                       for s, o in ((0, c.open_lo), (1, c.open_hi))]})
        # the - faces' (vt, ut, stt) along the padded tangent, and the + faces' saved s_tt, each in one
        # buffer shared by these methods and the numba loop (fdm/_sweeps.py); one row per crack
        lengths = [grid.n[c.tangent] + 2 * G for c in self.cracks]
        self.minus_all = np.zeros((len(self.cracks), 3, max(lengths, default=0)), grid.dtype)
        self.minus = [{key: self.minus_all[k, q, :n] for q, key in enumerate(MINUS_ROWS)} for k, n in enumerate(lengths)]
        spans = [max(c.last - c.first + 1, 0) for c in self.cracks]
        self.saved_all = np.zeros((len(self.cracks), max(spans, default=0)), grid.dtype)
        self.saved = [self.saved_all[k, :n] for k, n in enumerate(spans)]
        self.kern = _cracks if backend == "numba" else SimpleNamespace(
            **{name: getattr(_cracks, name).py_func for name in ("crack_velocity", "crack_end_ghosts", "crack_stress")})

    def scalars(self, dt: float) -> np.ndarray:
        """The crack kernels' step scalars in the fields' precision, as the methods below round them:
        (dt/rho 1/h, dt, dt plate/h, dt (lam + 2 mu)/h, dt lam/h, dt mu/h), plate = 4 mu (lam + mu)/(lam + 2 mu)."""
        r, inv_h, lam, mu = self.grid.dtype.type, 1.0 / self.h, self.lam, self.mu
        plate = 4.0 * mu * (lam + mu) / (lam + 2.0 * mu)
        return np.array([r(dt / self.rho) * r(inv_h), r(dt), r(dt * plate * inv_h), r(dt * (lam + 2 * mu) * inv_h),
                         r(dt * lam * inv_h), r(dt * mu * inv_h)], dtype=self.grid.dtype)

    def pack(self, index: dict[str, int]) -> np.ndarray:
        """One row of fdm._cracks.META_COLUMNS per crack for the numba loop; index maps a field name
        onto the stacked fields' first axis."""
        rows = []
        for c, names, meta in zip(self.cracks, self.names, self.meta):
            row = {"transposed": int(c.normal != "z"), "vt": index[names["vt"]], "stt": index[names["stt"]],
                   "snn": index[names["snn"]], "snt": index[names["snt"]],
                   "ut": index[names["ut"]] if "ut" in names else -1, "P": meta["P"], "t0": meta["t0"],
                   "lo": c.lo, "hi": c.hi, "first": c.first, "last": c.last, "open_lo": int(c.open_lo),
                   "open_hi": int(c.open_hi), "end_lo": meta["ends"][0], "end_hi": meta["ends"][1],
                   "p_lo": meta["p"][0], "p_hi": meta["p"][1]}
            rows.append([row[k] for k in META_COLUMNS])
        return np.array(rows, dtype=np.int64).reshape(-1, len(META_COLUMNS))

    def velocity(self, dt: float) -> None:
        """After the velocity update (before the displacements are integrated)."""
        b_inv_h, dt_r = self.scalars(dt)[:2]
        for c, v, m, meta in zip(self.cracks, self.views, self.minus, self.meta):
            self.kern.crack_velocity(v["vt"], v["snt"], v["stt"], m["vt"], m["stt"], m["ut"], self.has_u, meta["P"],
                                     meta["t0"], c.lo, c.hi, c.first, c.last, b_inv_h, dt_r)

    def end_ghosts(self, modes: np.ndarray, vals: np.ndarray, dt: float) -> None:
        """After the outer edges' velocity rules: the ghosts beyond ends that break the surface."""
        for v, m, meta in zip(self.views, self.minus, self.meta):
            ut = v.get("ut", v["vt"])
            for side, e in enumerate(meta["ends"]):
                if e >= 0:
                    self.kern.crack_end_ghosts(v["vt"], ut, m["vt"], m["ut"], self.has_u, meta["P"], meta["p"][side], side,
                                             modes[e, 0], vals[e, 0], vals[e, 1], G, self.grid.dtype.type(dt))

    def save(self) -> None:
        """Before the stress update: the + faces' s_tt on the duplicated nodes."""
        for c, v, meta, s in zip(self.cracks, self.views, self.meta, self.saved):
            s[:] = v["stt"][meta["P"], meta["t0"] + c.first: meta["t0"] + c.last + 1]

    def stress(self, modes: np.ndarray, dt: float) -> None:
        """After the stress update, before the outer edges' stress images."""
        plate, l2m, lam, mu = self.scalars(dt)[2:]
        for c, v, m, meta, s in zip(self.cracks, self.views, self.minus, self.meta, self.saved):
            free = [e >= 0 and modes[e, 0] == _cracks.TRACTION for e in meta["ends"]]
            self.kern.crack_stress(v["stt"], v["snn"], v["snt"], v["vt"], m["vt"], m["stt"], s, meta["P"], meta["t0"],
                                   c.lo, c.hi, c.first, c.last, free[0], free[1], c.open_lo, c.open_hi, plate, l2m, lam, mu)

    # ---- outputs -------------------------------------------------------------------------------
    def averaged_nodes(self, name: str, origin: dict[str, int]) -> list[tuple[int, int, np.ndarray]]:
        """(crack number, the crack line's node row, its tangential node columns) on the grid's
        nodes, of each crack whose duplicated nodes node_mean averages for this field."""
        return [(k, origin[c.normal] + c.line, origin[c.tangent] + np.arange(c.first, c.last + 1))
                for k, c in enumerate(self.cracks)
                if name in (VELOCITY_NAME[c.tangent], DISPLACEMENT_NAME[c.tangent]) and c.last >= c.first]

    def averages(self, name: str, nodes: np.ndarray, origin: dict[str, int]) -> bool:
        """Whether node_mean changes the field at any of these grid nodes (rows of node indices)."""
        mask = np.zeros(tuple(self.grid.n[a] for a in self.grid.axes), bool)
        for k, row, col in self.averaged_nodes(name, origin):
            (mask if self.cracks[k].normal == "z" else mask.T)[row, col] = True
        return bool(mask[tuple(np.asarray(nodes).T)].any())

    def node_mean(self, name: str, nodes: np.ndarray, origin: dict[str, int]) -> np.ndarray:
        """A body node field with the tangential velocity or displacement on duplicated nodes replaced
        by the mean of the two faces (the normal component's node value already straddles the line)."""
        for k, row, col in self.averaged_nodes(name, origin):
            c, minus = self.cracks[k], self.minus[k]["vt" if name.startswith("v") else "ut"]
            t0 = G + origin[c.tangent]
            i = np.arange(c.first, c.last + 1)
            face_m = 0.5 * (minus[t0 + i - 1] + minus[t0 + i])
            view = nodes if c.normal == "z" else nodes.T
            view[row, col] = 0.5 * (view[row, col] + face_m)
        return nodes

    def kinetic_share(self, v_old: dict[str, np.ndarray]) -> float:
        """The faces' kinetic energy on the open segments, counted as half weight per face: the
        + face's half-weight excess in the ordinary sum is removed, the - face's half added [J/m]."""
        out = 0.0
        for c, v, m, meta, old_m in zip(self.cracks, self.views, self.minus, self.meta, v_old["crack_vt"]):
            k = meta["t0"] + np.arange(c.lo, c.hi)
            name = VELOCITY_NAME[c.tangent]
            old = v_old[name] if c.normal == "z" else v_old[name].T
            plus = old[meta["P"], k].astype(float) * v["vt"][meta["P"], k]
            minus = old_m[k].astype(float) * m["vt"][k]
            out += 0.25 * self.rho * self.h ** 2 * float(np.sum(minus - plus))
        return out

    def old_velocities(self) -> list[np.ndarray]:
        """Copies of the - faces' tangential velocities (for the kinetic energy one step later)."""
        return [m["vt"].copy() for m in self.minus]

    def strain_share(self) -> float:
        """The faces' strain energy on duplicated nodes, half weight per face (s_nn = 0 there) [J/m]."""
        out = 0.0
        lam, mu = self.lam, self.mu
        w = lambda s: s ** 2 * (1.0 / (8 * (lam + mu)) + 1.0 / (8 * mu))  # W of (s_tt, s_nn = 0)
        for c, v, m, meta in zip(self.cracks, self.views, self.minus, self.meta):
            t = meta["t0"] + np.arange(c.first, c.last + 1)
            weight = np.where((t - meta["t0"] == 0) | (t - meta["t0"] == self.grid.n[c.tangent] - 1), 0.5, 1.0)
            plus = v["stt"][meta["P"], t].astype(float)
            out += 0.5 * self.h ** 2 * float(np.sum(weight * (w(m["stt"][t].astype(float)) - w(plus))))
        return out
