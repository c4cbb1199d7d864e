"""Registry of named scenes, each with the discretisation its source used."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from .bodies import Crack
from .errors import SceneError
from .material import Material
from .parts import Boundaries, Boundary, Geometry, Line, Output, PlaneWave, PointForce, Receivers, Wavelet
from .scene import Scene


@dataclass(frozen=True)
class Preset:
    name: str
    build: Callable[[], Scene]
    config: dict          # suggested discretisation for either solver (spacing, courant)
    summary: str


PRESETS: dict[str, Preset] = {}


def preset(name: str, summary: str, **config: object) -> Callable:
    def deco(fn):
        PRESETS[name] = Preset(name, fn, config, summary)
        return fn
    return deco


def get_preset(name: str) -> Preset:
    if name not in PRESETS:
        raise SceneError("SCENE", f"no preset or file named {name!r}", f"use one of {sorted(PRESETS)} or a .toml path")
    return PRESETS[name]


PAPER_MATERIAL = Material(rho=1000.0, E=1000.0, nu=0.3, plane="strain")
PAPER_STEPS = (10, 30, 50, 70, 90, 110, 130, 150, 170, 270)


def paper_times(spacing: float = 0.01, courant: float = 0.5) -> tuple[float, ...]:
    """The paper's snapshot times: steps 10, 30, ..., 170 and 270 of dt = 0.5 l0/cp (l0 = 0.01 m)."""
    dt = courant * spacing / PAPER_MATERIAL.cp(2)
    return tuple(round(k * dt, 10) for k in PAPER_STEPS)


def plate_receivers(Lx: float, Lz: float, h: float) -> Receivers:
    """Lines along the free surface, one, three and five rows in (where the head wave trails the P
    front by d cos(theta_c)/cs), the mid-line, and across the plate at x = 0.5 Lx, sampled every
    quarter of the paper's time step (1.08 ms): at courant 0.5 every run from h = 2.5 mm down samples
    the same instants, so that picks on a spacing ladder compare sample for sample (a run whose step
    is longer samples every step)."""
    n_along = int(round(Lx / h)) + 1
    n_across = int(round(Lz / h)) + 1
    return Receivers(lines=(
        Line((0.0, Lz), (Lx, Lz), n_along, "top"),
        Line((0.0, Lz - h), (Lx, Lz - h), n_along, "top_1"),
        Line((0.0, Lz - 3 * h), (Lx, Lz - 3 * h), n_along, "top_3"),
        Line((0.0, Lz - 5 * h), (Lx, Lz - 5 * h), n_along, "top_5"),
        Line((0.0, 0.5 * Lz), (Lx, 0.5 * Lz), n_along, "middle"),
        Line((0.5 * Lx, 0.0), (0.5 * Lx, Lz), n_across, "across"),
    ), interval=0.25 * 0.5 * 0.01 / PAPER_MATERIAL.cp(2))  # a quarter of the paper step, courant 0.5 at 0.01 m


@preset("uenishi2009", "the paper's 0.19 m x 1 m plate driven by one 0.64 m sine from the left edge",
        spacing=0.01, courant=0.5)
def uenishi2009() -> Scene:
    """Uenishi (2009) sec. 3. Choices the paper leaves open (each a scene option):

    - the driven edge prescribes ux = A sin(2 pi t/T), T = 0.64 m / cp, for one period, and then
      holds ux = 0 (boundaries.left.after = "hold"; "free" releases it);
    - its tangential motion is free (boundaries.left.others = "free"; "fixed" clamps uz);
    - the edge lies on the first column of points x = 0 (20 x 101 points; the 20 x 100 MPS
      particles of the paper are the 100 columns the drive does not prescribe).
    """
    return Scene(
        name="uenishi2009",
        material=PAPER_MATERIAL,
        geometry=Geometry(Lx=1.0, Lz=0.19),
        duration=paper_times()[-1],
        boundaries=Boundaries(
            left=Boundary("driven", Wavelet("sine", amplitude=1e-4, wavelength=0.64)),
            right=Boundary("free"), bottom=Boundary("free"), top=Boundary("free")),
        receivers=plate_receivers(1.0, 0.19, 0.01),
        output=Output(snapshot_times=paper_times(), fields=("ux", "uz", "curl"), energy=True, energy_interval=0.02),
    )


@preset("uenishi2009_smooth", "the paper's plate with a smooth (sin^4-windowed) drive, for order tests",
        spacing=0.01, courant=0.5)
def uenishi2009_smooth() -> Scene:
    s = uenishi2009()
    left = Boundary("driven", Wavelet("sine_hann4", amplitude=1e-4, wavelength=0.64))
    return replace(s, name="uenishi2009_smooth", boundaries=replace(s.boundaries, left=left))


@preset("plate_s0", "a long paper plate driven by a 3-cycle smooth burst: the guided S0 wave for speed checks",
        spacing=0.01, courant=0.5)
def plate_s0() -> Scene:
    """The paper's plate section (0.19 m, same material) lengthened to 6 m and driven by three
    sin^4-windowed cycles of the paper's period (f0 = cp / 0.64 m = 1.81 Hz), so that a narrow band
    of the S0 mode crosses the receiver lines at x = 1 ... 2 m long before the right-end reflection
    returns (t > 9 s) and the whole burst has passed by the end (6.5 s)."""
    mat = PAPER_MATERIAL
    Lz = 0.19
    drive = Wavelet("sine_hann4", amplitude=1e-4, wavelength=0.64, cycles=3)
    return Scene(
        name="plate_s0", material=mat, geometry=Geometry(Lx=6.0, Lz=Lz), duration=6.5,
        boundaries=Boundaries(left=Boundary("driven", drive), right=Boundary("free"),
                              bottom=Boundary("free"), top=Boundary("free")),
        receivers=Receivers(lines=(Line((1.0, 0.5 * Lz), (2.0, 0.5 * Lz), 11, "middle"),
                                   Line((1.0, Lz), (2.0, Lz), 11, "top"))),
    )


@preset("plane_wave", "a Gaussian P pulse between mirror walls: exact solution u = f(x - cp t)",
        spacing=0.01, courant=0.5)
def plane_wave() -> Scene:
    """A 1D problem in a 2D strip: symmetry planes top and bottom keep the wave plane, so
    ux(x, t) = A exp(-((x - x0 - cp t)/w)^2) holds exactly until the pulse reaches x = Lx."""
    mat = PAPER_MATERIAL
    Lx = 2.0
    return Scene(
        name="plane_wave", material=mat, geometry=Geometry(Lx=Lx, Lz=0.1),
        duration=0.8 / mat.cp(2),
        boundaries=Boundaries(left=Boundary("fixed"), right=Boundary("fixed"),
                              bottom=Boundary("symmetry"), top=Boundary("symmetry")),
        plane_waves=(PlaneWave(x0=0.5, width=0.1, amplitude=1e-4, component="x"),),
        output=Output(snapshot_times=(0.8 / mat.cp(2),)),
    )


@preset("closed_plate", "the paper's plate with all edges free after the drive: energy must stay",
        spacing=0.01, courant=0.5)
def closed_plate() -> Scene:
    s = uenishi2009_smooth()
    left = replace(s.boundaries.left, after="free")
    return replace(s, name="closed_plate", duration=20.0, boundaries=replace(s.boundaries, left=left),
                   receivers=Receivers(), output=Output(energy=True, energy_interval=0.05))


@preset("uenishi2009_3d", "the paper's plate as a 3D slab 0.19 m x 0.19 m x 1 m, driven on x = 0",
        spacing=0.01, courant=0.5)
def uenishi2009_3d() -> Scene:
    s = uenishi2009()
    b = s.boundaries
    return replace(s, name="uenishi2009_3d", geometry=Geometry(Lx=1.0, Lz=0.19, Ly=0.19),
                   boundaries=replace(b, front=Boundary("free"), back=Boundary("free")),
                   receivers=Receivers(lines=(Line((0.0, 0.19, 0.095), (1.0, 0.19, 0.095), 101, "top"),)),
                   output=Output(snapshot_times=s.output.snapshot_times[:3]))


@preset("uenishi2009_3d_smooth", "the 3D slab with the smooth (sin^4-windowed) drive, for order tests in 3D",
        spacing=0.01, courant=0.5)
def uenishi2009_3d_smooth() -> Scene:
    """The slab until the whole drive has entered it (0.55 s, three crossings of its 0.19 m section),
    with every displacement component at three times that both the MPS's and the order-4 FDM's
    steps reach exactly at 0.01 m and its halvings (whole multiples of 4 dt at Courant 0.5 = 5 dt at 0.4)."""
    s = uenishi2009_3d()
    step = 4 * 0.5 * 0.01 / PAPER_MATERIAL.cp(2)
    times = tuple(round(k * step, 10) for k in (12, 22, 32))
    return replace(s, name="uenishi2009_3d_smooth", duration=times[-1],
                   boundaries=replace(s.boundaries, left=uenishi2009_smooth().boundaries.left),
                   output=Output(snapshot_times=times, fields=("ux", "uz", "uy")))


@preset("plane_wave_3d", "the plane P pulse in a 3D bar between mirror walls", spacing=0.01, courant=0.5)
def plane_wave_3d() -> Scene:
    s = plane_wave()
    b = s.boundaries
    return replace(s, name="plane_wave_3d", geometry=Geometry(Lx=2.0, Lz=0.1, Ly=0.1),
                   boundaries=replace(b, front=Boundary("symmetry"), back=Boundary("symmetry")))


@preset("lamb", "vertical line force on the free surface of a half-space (Lamb 1904), absorbing elsewhere",
        spacing=0.01, courant=0.5)
def lamb() -> Scene:
    mat = PAPER_MATERIAL
    Lx, Lz, xs = 1.6, 0.6, 0.5
    # a 2 Hz Ricker: ~11 grid points per Rayleigh wavelength at 2.5 f0 with the default spacing;
    # P and S waves reach the absorbing edges and would be back at the receivers within the
    # duration, so the CPML is part of what the analytical comparison checks
    return Scene(
        name="lamb", material=mat, geometry=Geometry(Lx=Lx, Lz=Lz), duration=2.6,
        boundaries=Boundaries(left=Boundary("absorbing"), right=Boundary("absorbing"),
                              bottom=Boundary("absorbing"), top=Boundary("free")),
        forces=(PointForce(x=xs, z=Lz, wavelet=Wavelet("ricker", amplitude=1.0, period=0.5), fz=-1.0),),
        receivers=Receivers(points=((xs + 0.2, Lz), (xs + 0.4, Lz), (xs + 0.6, Lz), (xs + 0.4, Lz - 0.2))),
    )


@preset("lamb_block", "Lamb's line load on a free block large enough that no edge reflection reaches a receiver "
        "before the run ends: the scene both solvers run", spacing=0.0125, courant=0.5)
def lamb_block() -> Scene:
    # the lamb scene's load, receivers and duration; the block is sized by lamb_block_reflection_margin
    mat = PAPER_MATERIAL
    Lx, Lz, xs = 3.1, 1.55, 1.35
    return Scene(
        name="lamb_block", material=mat, geometry=Geometry(Lx=Lx, Lz=Lz), duration=2.6,
        boundaries=Boundaries(left=Boundary("free"), right=Boundary("free"), bottom=Boundary("free"),
                              top=Boundary("free")),
        forces=(PointForce(x=xs, z=Lz, wavelet=Wavelet("ricker", amplitude=1.0, period=0.5), fz=-1.0),),
        receivers=Receivers(points=((xs + 0.2, Lz), (xs + 0.4, Lz), (xs + 0.6, Lz), (xs + 0.4, Lz - 0.2))),
    )


@preset("lamb_half", "Lamb's line load on the half-space the way a scene needs it: a symmetry edge through the load "
        "line, absorbing far edges (the MPS sponge, the FDM's CPML) just beyond the receivers", spacing=0.0125,
        courant=0.5)
def lamb_half() -> Scene:
    # the lamb scene's load, receivers and duration; the receivers 0.1 m inside the absorbing edges
    mat = PAPER_MATERIAL
    Lx, Lz = 0.7, 0.3
    return Scene(
        name="lamb_half", material=mat, geometry=Geometry(Lx=Lx, Lz=Lz), duration=2.6,
        boundaries=Boundaries(left=Boundary("symmetry"), right=Boundary("absorbing"), bottom=Boundary("absorbing"),
                              top=Boundary("free")),
        forces=(PointForce(x=0.0, z=Lz, wavelet=Wavelet("ricker", amplitude=1.0, period=0.5), fz=-1.0),),
        receivers=Receivers(points=((0.2, Lz), (0.4, Lz), (0.6, Lz), (0.4, Lz - 0.2))),
    )


@preset("lamb_half_block", "Lamb's line load on the symmetry edge of half the free block: the block's fields "
        "on its half at half its cost, for both solvers", spacing=0.0125, courant=0.5)
def lamb_half_block() -> Scene:
    # lamb_block cut at the load line, which becomes a symmetry edge; the right and bottom edges stay
    block = lamb_block()
    xs = block.forces[0].x
    return replace(block, name="lamb_half_block", geometry=replace(block.geometry, Lx=round(block.geometry.Lx - xs, 9)),
                   boundaries=replace(block.boundaries, left=Boundary("symmetry")),
                   forces=(replace(block.forces[0], x=0.0),),
                   receivers=Receivers(points=tuple((round(x - xs, 9), z) for x, z in block.receivers.points)))


CRACK_X = 0.4  # m: the line of the cracked plates' cracks, across the incident P wave's path
GAUGE = 0.01   # m: the strain gauges' half length and their distance beyond a crack tip


def crack_receivers(tips: tuple[float, ...], gauge_side: tuple[int, ...]) -> Receivers:
    """Receivers of the cracked plates: ahead of the crack (x = 0.2 m; back-scattered waves) and
    behind it (x = 0.6 and 0.8 m), each on the top surface, the mid-plane and the bottom surface;
    then a pair at x = CRACK_X -/+ GAUGE a distance GAUGE beyond each tip along the crack line
    (gauge_side -1: below the tip, +1: above), whose ux difference / (2 GAUGE) is the tip gauge
    strain exx."""
    points = [(x, z) for x in (0.2, 0.6, 0.8) for z in (0.19, 0.095, 0.0)]
    for zt, side in zip(tips, gauge_side):
        points += [(CRACK_X - GAUGE, zt + side * GAUGE), (CRACK_X + GAUGE, zt + side * GAUGE)]
    return Receivers(points=tuple(points), interval=0.002)


def _cracked_plate(name: str, crack: Crack, tips: tuple[float, ...], gauge_side: tuple[int, ...]) -> Scene:
    s = uenishi2009_smooth()
    return replace(s, name=name, cracks=(crack,), receivers=crack_receivers(tips, gauge_side),
                   output=Output(snapshot_times=paper_times(), fields=("ux", "uz")))


@preset("crack_internal", "the paper's plate (smooth drive) with an internal crack across the P wave's path: "
        "x = 0.4 m, z = 0.05-0.14 m", spacing=0.01, courant=0.5)
def crack_internal() -> Scene:
    return _cracked_plate("crack_internal", Crack((CRACK_X, 0.05), (CRACK_X, 0.14)), (0.05, 0.14), (-1, 1))


@preset("crack_notch", "the paper's plate (smooth drive) with a surface-breaking notch across the P wave's path: "
        "x = 0.4 m, from the top face down to z = 0.10 m", spacing=0.01, courant=0.5)
def crack_notch() -> Scene:
    return _cracked_plate("crack_notch", Crack((CRACK_X, 0.10), (CRACK_X, 0.19)), (0.10,), (-1,))


def lamb_block_reflection_margin(scene: Scene) -> float:
    """Time [s] from the end of the run to the first P wave reflected by an edge reaching any
    receiver (image sources mirrored in each edge the force does not lie on, a symmetry edge
    excepted, whose image is the other half of the body; the Ricker load taken to start 1.2
    periods before its centre, where it is below 2e-5 of its peak). Positive: no reflection inside
    the run; double reflections travel farther. Serves a surface load (Lamb's problem) and a
    buried one (the full space) alike."""
    f, g = scene.forces[0], scene.geometry
    onset = 1.5 * f.wavelet.period - 1.2 * f.wavelet.period
    cp = scene.material.cp(2)
    b = scene.boundaries
    mirrors = {"left": (-f.x, f.z, f.x), "right": (2 * g.Lx - f.x, f.z, g.Lx - f.x),
               "bottom": (f.x, -f.z, f.z), "top": (f.x, 2 * g.Lz - f.z, g.Lz - f.z)}
    images = [(ix, iz) for name, (ix, iz, gap) in mirrors.items()
              if getattr(b, name).kind != "symmetry" and gap > 1e-12 * max(g.Lx, g.Lz)]
    first = min((math.hypot(x - ix, z - iz) for x, z in scene.receivers.coordinates() for ix, iz in images),
                default=math.inf)
    return onset + first / cp - scene.duration
