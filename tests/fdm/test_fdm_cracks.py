"""Traction-free cracks in the FDM: exact checks that need no reference solution. A crack along
the whole plate makes two plates; the discrete energy stays invariant through crack faces and
tips; a vertical crack is the transposed horizontal one."""
from dataclasses import replace

import numpy as np
from cases import CRACK_PLATE as PLATE
from cases import plain as _plain

import fdm
from fdm.run import FDMRun
from scene import Boundaries, Boundary, Crack, Geometry, Output, load_scene


def test_fdm_full_length_crack_is_two_plates():
    """A crack along the whole plate at z = 0.1 m, from the driven edge to the free one, leaves two
    plates 0.10 m and 0.09 m thick. Every stored field of the cracked run (+ faces in the ordinary
    arrays, - faces in the crack's own) equals that of the two plates run on their own, to rounding."""
    h = 0.01
    runs = {}
    for name, scene in (("cracked", _plain(PLATE, cracks=(Crack((0.0, 0.1), (1.0, 0.1)),))),
                        ("lower", _plain(PLATE, geometry=Geometry(1.0, 0.1))),
                        ("upper", _plain(PLATE, geometry=Geometry(1.0, 0.09)))):
        run = FDMRun(scene, fdm.FDMConfig(spacing=h, order=2))
        run.advance(300)
        runs[name] = run
    cracked, lower, upper = runs["cracked"], runs["lower"], runs["upper"]
    P = 2 + 10  # array row of the crack line (two ghost rows)
    for name, f in cracked.F.items():
        scale = np.abs(f).max()
        assert scale > 0, name
        # the rows strictly below the line belong to the lower plate, the line and above to the upper
        np.testing.assert_allclose(f[:P], lower.F[name][:P], atol=1e-12 * scale, err_msg=name)
        np.testing.assert_allclose(f[P:-2], upper.F[name][2:-2], atol=1e-12 * scale, err_msg=name)
    minus = cracked.cracks.minus[0]
    for key, name in (("vt", "vx"), ("ut", "ux"), ("stt", "sxx")):
        ref = lower.F[name][P]
        np.testing.assert_allclose(minus[key][2:-3], ref[2:-3], atol=1e-12 * np.abs(ref).max(), err_msg=key)


def test_fdm_vertical_crack_is_the_transposed_horizontal_one():
    """The plate turned by 90 degrees (driven at the bottom, crack along z) gives the transposed
    node fields of the horizontal case (ux <-> uz), to rounding: the vertical crack's transposed
    views, its end on the driven edge and its interior tip are the horizontal ones."""
    h = 0.01
    left = PLATE.boundaries.left
    flat = _plain(PLATE, duration=0.6, cracks=(Crack((0.3, 0.1), (1.0, 0.1)),),
                  output=Output(snapshot_steps=(135,), fields=("ux", "uz")))
    turned = replace(flat, geometry=Geometry(0.19, 1.0), cracks=(Crack((0.1, 0.3), (0.1, 1.0)),),
                     boundaries=Boundaries(bottom=left, left=Boundary("free"), right=Boundary("free"), top=Boundary("free")))
    a = fdm.solve(flat, fdm.FDMConfig(spacing=h))
    b = fdm.solve(turned, fdm.FDMConfig(spacing=h))
    for fa, fb in (("ux", "uz"), ("uz", "ux")):
        ref = a[fa].isel(time=0).values
        np.testing.assert_allclose(b[fb].isel(time=0).values.T, ref, atol=1e-12 * np.abs(ref).max(), err_msg=fa)


def test_fdm_energy_is_invariant_through_crack_faces_and_tips():
    """The closed free plate with an internal crack (two interior tips) and a surface-breaking one:
    after the drive is released the leapfrog energy, with each face copy at half weight, stays
    constant to round-off (theory: an exact discrete invariant, as without cracks)."""
    base = load_scene("closed_plate")
    scene = replace(base, duration=4.0, cracks=(Crack((0.3, 0.09), (0.6, 0.09)), Crack((0.8, 0.0), (0.8, 0.1))))
    T = base.boundaries.left.wavelet.resolved_period(base.material.cp(2))
    ds = fdm.solve(scene, fdm.FDMConfig(spacing=0.01, order=2))
    E = (ds.kinetic_energy + ds.strain_energy).where(ds.energy_time > T + 0.02, drop=True).values
    assert E.size > 50 and E[0] > 0
    assert (E.max() - E.min()) / E.mean() < 1e-11






