"""A scene's cracks on a solver's lattice of spacing h: one discrete definition for both solvers.

A crack on the node line `line` (along its normal) from node `lo` to node `hi` (along its tangent):
* the nodes strictly between the ends are duplicated, one copy per face; an end on the outer
  boundary is duplicated too (the crack breaks the surface there), an end inside the body is a
  tip and stays one node (the material closes there);
* every segment between two successive nodes of the crack, lo .. hi, is open: nothing couples
  its two faces (the FDM's tangential velocity sample on it is duplicated; no MPS bond crosses it);
* a zero-length crack (lo == hi) opens nothing, so it changes nothing.
The copy kept in a solver's ordinary arrays is the face on the + side of the normal (above a
horizontal crack, right of a vertical one); on duplicated nodes, node outputs are the mean of
the two faces.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from scene import Scene, SceneError

ALIGN_TOLERANCE = 1e-6  # in spacings


@dataclass(frozen=True)
class CrackNodes:
    """One crack on the lattice (node indices; see the module docstring)."""

    normal: str
    tangent: str
    line: int
    lo: int
    hi: int
    open_lo: bool
    open_hi: bool

    @property
    def first(self) -> int:
        """The first duplicated node along the tangent."""
        return self.lo if self.open_lo else self.lo + 1

    @property
    def last(self) -> int:
        """The last duplicated node (last < first: none)."""
        if self.lo == self.hi:
            return self.first - 1
        return self.hi if self.open_hi else self.hi - 1

    def duplicated(self) -> range:
        return range(self.first, self.last + 1)

    def segments(self) -> range:
        """Open segments k (between nodes k and k + 1 along the tangent)."""
        return range(self.lo, self.hi)

    def is_open(self, t: ArrayLike) -> np.ndarray:
        """Whether tangential positions t [in spacings] lie on the open crack (tips excluded,
        surface-breaking ends included, and beyond them, where a layout's ghost rows lie)."""
        t = np.asarray(t, float)
        if self.lo == self.hi:
            return np.zeros(t.shape, bool)
        eps = 1e-9
        return ((t > self.lo + eps) | self.open_lo) & ((t < self.hi - eps) | self.open_hi)


def _whole(value: float, h: float, field: str) -> int:
    s = value / h
    if abs(s - round(s)) > ALIGN_TOLERANCE * max(1.0, abs(s)):
        raise SceneError(field, f"{value} m is not a whole number of spacings {h} m",
                         "put the crack's line and ends on the nodes (or choose a spacing that divides them)")
    return int(round(s))


def crack_nodes(scene: Scene, h: float, n: dict[str, int]) -> list[CrackNodes]:
    """The scene's cracks on the lattice of spacing h with n nodes per axis; refuses cracks off the
    nodes, two cracks closer than two spacings, and receivers whose interpolation cell touches an
    open crack (they would mix the two faces)."""
    out = []
    for k, c in enumerate(scene.cracks):
        line, lo, hi = c.span()
        i_line = _whole(line, h, f"cracks[{k}].start")
        i_lo, i_hi = _whole(lo, h, f"cracks[{k}].start"), _whole(hi, h, f"cracks[{k}].end")
        out.append(CrackNodes(c.normal, c.tangent, i_line, i_lo, i_hi, i_lo == 0, i_hi == n[c.tangent] - 1))
    for k, a in enumerate(out):
        for m, b in enumerate(out[:k]):
            ca, cb = _box(a), _box(b)
            gap = max(max(p[0] - q[1], q[0] - p[1]) for p, q in zip(ca, cb))
            if gap < 2:
                raise SceneError(f"cracks[{k}]", f"lies within two spacings ({h} m) of cracks[{m}]",
                                 "move the cracks apart or refine the spacing")
    for r, p in enumerate(scene.receivers.coordinates()):
        pos = {"x": p[0] / h, "z": p[1] / h}
        for k, c in enumerate(out):
            if abs(pos[c.normal] - c.line) < 1 - 1e-9 and (c.is_open(pos[c.tangent]) or c.lo < pos[c.tangent] < c.hi):
                raise SceneError(f"receivers[{r}]", f"point {p} lies within one spacing of cracks[{k}]'s open faces",
                                 "move it at least one spacing off the crack line (it would mix the two faces)")
    return out


def _box(c: CrackNodes) -> tuple[tuple[int, int], tuple[int, int]]:
    """((x lo, x hi), (z lo, z hi)) node box of a crack."""
    t, n = (c.lo, c.hi), (c.line, c.line)
    return (t, n) if c.tangent == "x" else (n, t)
