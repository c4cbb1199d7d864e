"""The scene catalogue of the solvers' equivalence tests (tests/fdm/test_steppers.py, the lsmps
lattice operator's test in tests/mps/test_lsmps_lattice.py): every edge condition and its corners,
drives switching mode, point forces, absorbing strips, a layered body, internal and
surface-breaking cracks in both orientations, surface loads in 2D and 3D, 3D boxes."""
from dataclasses import replace

from fdm import FDMConfig
from scene import Boundaries, Boundary, Crack, Layer, Material, Output, PointForce, Receivers, load_scene

ABSORBING = Boundaries(left=Boundary("absorbing"), right=Boundary("absorbing"), bottom=Boundary("absorbing"),
                       top=Boundary("free"), front=Boundary("absorbing"), back=Boundary("fixed"))


def _plain(scene, **kw):
    return replace(scene, **{"receivers": Receivers(), "output": Output(), **kw})


def _catalogue():
    """(label, scene, config, first step, steps): each scene from random fields, displacement kept."""
    s2 = load_scene("uenishi2009")
    wav = s2.boundaries.left.wavelet
    cp2 = s2.material.cp(2)
    end = round(wav.end_time(cp2) / (0.3 * 0.005 / cp2))  # the drive's last step at courant 0.3, h = 0.005
    plate = _plain(s2, geometry=replace(s2.geometry, Lx=0.3, Lz=0.6))
    mixed = Boundaries(left=Boundary("symmetry"), right=Boundary("fixed"), bottom=Boundary("free"),
                       top=Boundary("driven", wav, after="free"))
    shear = Boundaries(left=Boundary("driven", wav, direction="tangential", others="fixed"), right=Boundary("symmetry"),
                       bottom=Boundary("fixed"), top=Boundary("free"))
    tiles = dict(spacing=0.005, courant=0.3, time_block=3, tile_bytes=20000)
    small = _plain(s2, geometry=replace(s2.geometry, Lx=0.12, Lz=0.2))
    smooth = load_scene("uenishi2009_smooth")
    lamb = load_scene("lamb")
    s3 = load_scene("uenishi2009_3d")
    box = _plain(s3, geometry=replace(s3.geometry, Lx=0.12, Ly=0.1, Lz=0.16),
                 forces=(PointForce(0.05, 0.04, wav, y=0.03, fy=1.0, fx=0.5),))
    box_mixed = Boundaries(left=Boundary("symmetry"), right=Boundary("fixed"), bottom=Boundary("free"),
                           top=Boundary("driven", wav, after="free"), front=Boundary("free"), back=Boundary("symmetry"))
    box_free = Boundaries(**{e: Boundary("free") for e in ("left", "right", "bottom", "top", "front", "back")})
    loaded_box = replace(box, boundaries=box_free, forces=(PointForce(0.06, 0.16, load_scene("lamb").forces[0].wavelet,
                                                                      y=0.05, fz=-1.0),))
    cp3 = s3.material.cp(3)
    peak = lambda f, dt: int(round(1.5 * f.wavelet.resolved_period(cp3 if f.y is not None else cp2) / dt))
    return [
        ("2D uniform plate, tiles", plate, FDMConfig(order=2, **tiles), end - 10, 23),
        ("2D mixed edges, drive released", replace(plate, boundaries=mixed), FDMConfig(order=4, **tiles), end - 10, 23),
        ("2D tangential drive and a force", replace(plate, boundaries=shear, forces=(PointForce(0.13, 0.31, wav, fx=0.6, fz=0.8),)),
         FDMConfig(order=2, **tiles), end - 10, 23),
        ("2D CPML and a force", replace(small, boundaries=replace(ABSORBING, front=None, back=None),
                                        forces=(PointForce(0.05, 0.1, wav, fx=0.6, fz=0.8),)),
         FDMConfig(spacing=0.01, order=4, courant=0.3, pml_width=5), 0, 7),
        ("2D layered", replace(small, layers=(Layer("z", 0.0, 0.09, Material(2000.0, 1e4, 0.25)),)),
         FDMConfig(spacing=0.01, order=4, courant=0.3), 0, 7),
        ("2D internal vertical crack", _plain(load_scene("crack_internal")), FDMConfig(spacing=0.01, courant=0.3), 0, 9),
        ("2D notch breaking the top face", _plain(load_scene("crack_notch")), FDMConfig(spacing=0.01, courant=0.3), 0, 9),
        ("2D horizontal crack to the left edge", _plain(smooth, cracks=(Crack((0.0, 0.1), (0.4, 0.1)),)),
         FDMConfig(spacing=0.01, courant=0.3), 0, 9),
        ("2D surface load, CPML", _plain(lamb), FDMConfig(spacing=0.05, courant=0.3, pml_width=5),
         peak(lamb.forces[0], 0.3 * 0.05 / cp2), 7),
        ("3D box, force", box, FDMConfig(spacing=0.01, order=2, courant=0.3, time_block=2), 0, 7),
        ("3D mixed edges, drive released", replace(box, boundaries=box_mixed),
         FDMConfig(spacing=0.01, order=4, courant=0.3, time_block=3), round(wav.end_time(cp3) / (0.3 * 0.01 / cp3)) - 3, 7),
        ("3D CPML and a force", replace(box, boundaries=ABSORBING), FDMConfig(spacing=0.02, order=4, courant=0.3, pml_width=5),
         0, 7),
        ("3D surface load", loaded_box, FDMConfig(spacing=0.01, courant=0.3), peak(loaded_box.forces[0], 0.3 * 0.01 / cp3), 7),
    ]


CATALOGUE = _catalogue()
