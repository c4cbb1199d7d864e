"""Traction-free cracks in both solvers: exact checks that need no reference solution.

A crack along the whole plate makes two plates; a zero-length crack opens nothing; a crack on the
mid-plane keeps the plate's mirror symmetry; the FDM's discrete energy stays invariant through
crack faces and tips; a vertical crack is the transposed horizontal one."""
from dataclasses import replace

import numpy as np
import pytest

import fdm
import mps
from fdm.run import FDMRun
from mps.run import MPSRun
from scene import Boundaries, Boundary, Crack, Geometry, InputError, Output, Receivers, SceneError, load_scene, read_toml, scene_from_dict

PLATE = load_scene("uenishi2009_smooth")
SCHEMES = ("paper", "n0_i", "corrected", "tlsph")


def _plain(scene, duration=0.4, **kw):
    return replace(scene, **{"receivers": Receivers(), "output": Output(), "duration": duration, **kw})


def _mps_config(scheme, spacing=0.01):
    extra = {"n0": "local"} if scheme == "n0_i" else {}
    return mps.MPSConfig(spacing=spacing, scheme="paper" if scheme == "n0_i" else scheme, **extra)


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


def test_zero_length_crack_changes_nothing():
    """A crack whose ends coincide opens no segment: both solvers' snapshots equal the uncracked
    plate's, to rounding (the FDM run takes the two-pass step instead of the blocked stepper)."""
    scene = _plain(PLATE, output=Output(snapshot_steps=(90,), fields=("ux", "uz")))
    cracked = replace(scene, cracks=(Crack((0.5, 0.1), (0.5, 0.1)),))
    for solve, cfg in ((fdm.solve, fdm.FDMConfig(spacing=0.01)), (mps.solve, mps.MPSConfig(spacing=0.01))):
        a, b = solve(scene, cfg), solve(cracked, cfg)
        for f in ("ux", "uz"):
            ref = a[f].values
            np.testing.assert_allclose(b[f].values, ref, atol=1e-13 * np.abs(ref).max(), err_msg=f)


def _mirror_error(ds):
    """Largest departure from the plate's mirror symmetry about z = Lz/2 (ux even, uz odd),
    relative to the field's peak."""
    worst = 0.0
    for f, parity in (("ux", 1.0), ("uz", -1.0)):
        u = ds[f].isel(time=-1).values
        worst = max(worst, np.abs(u - parity * u[::-1]).max() / np.abs(u).max())
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["fdm"] + list(SCHEMES))
def test_crack_on_the_mid_plane_keeps_the_symmetry(solver):
    """A horizontal crack on the mid-plane z = 0.095 m from x = 0.2 to 0.5 m (interior tips) in the
    plate driven uniformly from the left: ux stays even and uz odd about the mid-plane, to rounding,
    so the two faces and both tips are treated alike. The wave has passed the crack (0.6 s)."""
    scene = _plain(PLATE, duration=0.6, cracks=(Crack((0.2, 0.095), (0.5, 0.095)),),
                   output=Output(snapshot_times=(0.6,), fields=("ux", "uz")))
    if solver == "fdm":
        ds = fdm.solve(scene, fdm.FDMConfig(spacing=0.005))
    else:
        ds = mps.solve(scene, _mps_config(solver, 0.005))
    uncracked = (fdm.solve if solver == "fdm" else mps.solve)(
        replace(scene, cracks=()), fdm.FDMConfig(spacing=0.005) if solver == "fdm" else _mps_config(solver, 0.005))
    # the crack scatters: the fields differ from the uncracked plate's by far more than rounding
    assert np.abs(ds.uz.values - uncracked.uz.values).max() > 0.05 * np.abs(uncracked.ux.values).max()
    assert _mirror_error(ds) < 1e-10


@pytest.mark.parametrize("scheme", SCHEMES)
def test_mps_full_length_crack_is_two_plates(scheme):
    """MPS, every scheme: the plate cracked along its whole length at z = 0.1 m has the bonds of the
    two plates 0.10 m and 0.09 m thick, no more, and each particle moves as in the two plates run
    on their own, to rounding (the - face copies of the line take the lower plate's top row)."""
    cfg = _mps_config(scheme)
    cracked = MPSRun(_plain(PLATE, cracks=(Crack((0.0, 0.1), (1.0, 0.1)),)), cfg)
    lower = MPSRun(_plain(PLATE, geometry=Geometry(1.0, 0.1)), cfg)
    upper = MPSRun(_plain(PLATE, geometry=Geometry(1.0, 0.09)), cfg)
    assert cracked.bonds.n_bonds == lower.bonds.n_bonds + upper.bonds.n_bonds
    for run in (cracked, lower, upper):
        run.advance(150)
    u, z, n = cracked.displacement(), cracked.x0[:, 1], cracked.n_lattice
    below = np.r_[np.flatnonzero(z[:n] < 0.1 - 1e-9), np.arange(n, len(z))]
    above = np.flatnonzero(z[:n] > 0.1 - 1e-9)
    for part, plate, shift in ((below, lower, 0.0), (above, upper, 0.1)):
        mine = np.lexsort((cracked.x0[part, 0], cracked.x0[part, 1]))
        theirs = np.lexsort((plate.x0[:, 0], plate.x0[:, 1] + shift))
        scale = np.abs(plate.displacement()).max()
        assert scale > 0
        np.testing.assert_allclose(u[part][mine], plate.displacement()[theirs], atol=1e-9 * scale)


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


@pytest.mark.parametrize("start, end, field", [
    ((0.1, 0.1), (0.2, 0.12), "cracks.end"),
    ((0.1, 0.19), (0.5, 0.19), "cracks[0]"),
    ((0.5, 0.1), (1.2, 0.1), "cracks[0]"),
])
def test_bad_cracks_are_refused_with_the_field_named(start, end, field):
    """A crack neither along x nor z, on an outer edge, or reaching outside the body is refused."""
    with pytest.raises(SceneError) as err:
        replace(PLATE, cracks=(Crack(start, end),))
    assert err.value.field == field


def test_solver_level_crack_checks():
    """Off the nodes, too close to another crack, a receiver on the faces, order 4, a crack ending on
    an absorbing edge: each refused with the field named before any stepping."""
    cases = [
        (replace(PLATE, cracks=(Crack((0.2, 0.105), (0.5, 0.105)),)), fdm.FDMConfig(spacing=0.01), "cracks[0].start"),
        (replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1)), Crack((0.2, 0.11), (0.5, 0.11)))),
         mps.MPSConfig(spacing=0.01), "cracks[1]"),
        (replace(PLATE, cracks=(Crack((0.0, 0.1), (0.6, 0.1)),)), fdm.FDMConfig(spacing=0.01), "receivers"),
        (replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1)),)), fdm.FDMConfig(spacing=0.01, order=4), "config.order"),
    ]
    lamb = load_scene("lamb")
    cases.append((replace(lamb, cracks=(Crack((0.0, 0.3), (0.5, 0.3)),), receivers=Receivers()),
                  fdm.FDMConfig(spacing=0.05), "cracks[0]"))
    for scene, cfg, field in cases:
        with pytest.raises(InputError) as err:
            (FDMRun if isinstance(cfg, fdm.FDMConfig) else MPSRun)(scene, cfg)
        assert err.value.field.startswith(field), (err.value.field, field)


def test_cracks_round_trip_through_toml_and_json(tmp_path):
    """A crack written in a scene file loads to the same scene, and survives the run file's JSON."""
    from scene import scene_from_json, to_json
    s = replace(PLATE, cracks=(Crack((0.2, 0.1), (0.5, 0.1), name="notch"),))
    assert scene_from_json(to_json(s)) == s
    path = tmp_path / "cracked.toml"
    path.write_text('name = "c"\nduration = 1.0\n[material]\nrho = 1000.0\nE = 1000.0\nnu = 0.3\n'
                    '[geometry]\nLx = 1.0\nLz = 0.19\n[[cracks]]\nstart = [0.2, 0.1]\nend = [0.5, 0.1]\n')
    assert scene_from_dict(read_toml(path)).cracks == (Crack((0.2, 0.1), (0.5, 0.1)),)
