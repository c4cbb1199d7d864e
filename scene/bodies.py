"""What a body holds besides its base material: layers of other materials and cracks (frozen
dataclasses, each validated where it is built)."""
from __future__ import annotations

from dataclasses import dataclass

from .errors import SceneError
from .material import Material


@dataclass(frozen=True)
class Layer:
    """A slab lo <= coordinate `axis` <= hi [m] made of `material` instead of the scene's base
    material (later layers win where they overlap). Layers are how a material interface is set.

    axis : "x", "z" or "y", the coordinate that bounds the slab
    lo : the slab's lower bound [m]
    hi : the slab's upper bound [m]
    material : the slab's material
    """

    axis: str
    lo: float
    hi: float
    material: Material

    def __post_init__(self):
        if self.axis not in ("x", "z", "y"):
            raise SceneError("layers.axis", f"got {self.axis!r}", "use \"x\", \"z\" or \"y\"")
        if not self.hi > self.lo:
            raise SceneError("layers.hi", f"must exceed lo ({self.lo}), got {self.hi}", "give lo < hi in m")


@dataclass(frozen=True)
class Crack:
    """A straight traction-free crack: a slit of zero width from `start` to `end` (x, z) [m], along x
    (horizontal) or along z (vertical). Its line must lie strictly inside the body; an end on the
    outer boundary breaks the surface there (the crack is open up to it), an end inside the body is
    a tip where the material closes. In both solvers the line and its ends lie on the nodes (a
    whole number of spacings from the origin); both faces are free surfaces (2D only).

    start : one end (x, z) [m]
    end : the other end (x, z) [m]; the same z as start (horizontal) or the same x (vertical)
    name : a label
    """

    start: tuple[float, float]
    end: tuple[float, float]
    name: str = ""

    def __post_init__(self):
        if len(self.start) != 2 or len(self.end) != 2:
            raise SceneError("cracks.start", "a crack's ends are (x, z) points", "give start = [x, z], end = [x, z]")
        if self.start[0] != self.end[0] and self.start[1] != self.end[1]:
            raise SceneError("cracks.end", f"crack from {self.start} to {self.end} is neither along x nor along z",
                             "give start and end the same z (horizontal) or the same x (vertical)")

    @property
    def normal(self) -> str:
        """The axis normal to the crack's line ("z" for a horizontal crack; a zero-length one is horizontal)."""
        return "z" if self.start[1] == self.end[1] else "x"

    @property
    def tangent(self) -> str:
        return "x" if self.normal == "z" else "z"

    def span(self) -> tuple[float, float, float]:
        """(line coordinate along the normal, low end, high end along the tangent) [m]."""
        n, t = ("xz".index(self.normal), "xz".index(self.tangent))
        lo, hi = sorted((self.start[t], self.end[t]))
        return self.start[n], lo, hi

    @property
    def length(self) -> float:
        _, lo, hi = self.span()
        return hi - lo
