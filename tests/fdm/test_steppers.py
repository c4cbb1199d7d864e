"""The FDM's time loops: every registered stepper (fdm.steppers.STEPPERS) against the numpy
reference step, and each numba loop against the per-step calls of the same numba kernels bit for bit.

The scene catalogue covers every rule a loop carries: all edge conditions and their corners,
drives switching mode, point forces, CPML strips, a layered body, internal and surface-breaking
cracks in both orientations, surface loads in 2D and 3D, 3D boxes. A stepper added to the
registry is tested here on every catalogue scene it applies to, without a new test."""
from dataclasses import replace

import numpy as np
import pytest
from catalogue import ABSORBING, CATALOGUE

from fdm import FDMConfig, FDMRun
from fdm.steppers import STEPPERS
from mpsfdm.bench import python_calls_per_step
from scene import Boundaries, Boundary, Layer, Material, Output, PointForce, Receivers, load_scene


def _seeded_pair(scene, config, n0, seed, backends=("numba", "numba")):
    """Two runs of one scene from the same random fields at step n0."""
    runs = [FDMRun(scene, config, backend=b) for b in backends]
    rng = np.random.default_rng(seed)
    for name in runs[0].F:
        a = rng.standard_normal(runs[0].F[name].shape)
        for r in runs:
            r.F[name][:] = a
    for r in runs:
        r.n = n0
    return runs


def _state(run):
    """Every body field, the CPML memory variables and the crack faces' buffers of a run."""
    out = {name: run.grid.valid(f, name) for name, f in run.F.items()}
    if run.pml is not None:
        out.update({f"psi {p} {k}": t.psi for p in ("velocity", "stress") for k, t in enumerate(run.pml.terms[p])})
    if run.cracks is not None:
        out.update(crack_minus=run.cracks.minus_all, crack_saved=run.cracks.saved_all)
    return out


@pytest.mark.parametrize("name", list(STEPPERS))
def test_every_registered_stepper_equals_the_numpy_reference(name):
    """Each registered stepper, on every catalogue scene it applies to, gives the numpy reference
    step's result (fdm.reference with fdm/_reference.py's numpy kernels, edge rules and surface
    loads; the crack rules' kernels run as plain Python, their physics checked by the exact crack
    tests in tests/fdm/test_fdm_cracks.py) after 7 to 23 steps from random fields: every body
    field, the CPML memory variables and the crack faces' buffers, to rounding (relative 1e-11 of
    the field's largest value). Every stepper must meet at least two scenes, so that the
    catalogue keeps covering it."""
    met = []
    for label, scene, config, n0, k in CATALOGUE:
        probe = FDMRun(scene, config)
        if not STEPPERS[name].applies(probe.model, config):
            continue
        run, ref = _seeded_pair(scene, config, n0, 7, ("numba", "numpy"))
        run.use_stepper(name)
        assert run.stepper == name and ref.stepper == "per step"
        run.advance(k)
        ref.advance(k)
        got, want = _state(run), _state(ref)
        for key in want:
            scale = max(float(np.abs(want[key]).max()), 1e-300)
            np.testing.assert_allclose(got[key], want[key], rtol=1e-11, atol=1e-11 * scale, err_msg=f"{label}: {key}")
        met.append(label)
    assert len(met) >= 2, met


def test_each_scene_takes_the_preferred_stepper():
    """The registry's order is the order of preference: uniform 2D plates take the blocked stepper,
    uniform 3D boxes the wavefront, every other scene (CPML, layers, cracks, loads) the two-pass loop."""
    expected = {"2D uniform plate, tiles": "blocked", "3D box, force": "wavefront", "2D CPML and a force": "two-pass",
                "2D layered": "two-pass", "2D internal vertical crack": "two-pass", "2D surface load, CPML": "two-pass",
                "3D surface load": "two-pass", "3D CPML and a force": "two-pass"}
    for label, scene, config, *_ in CATALOGUE:
        if label in expected:
            assert FDMRun(scene, config).stepper == expected[label], label


# ---- each numba loop against the per-step calls of the same numba kernels ------------------------
def _blocked_scenes():
    """Plates tall enough for several tiles, with every edge condition, a tangential drive, a
    drive released to free and a point force."""
    base = load_scene("uenishi2009")
    wav = base.boundaries.left.wavelet
    base = replace(base, geometry=replace(base.geometry, Lx=0.3, Lz=0.6), receivers=Receivers(), output=Output())
    mixed = Boundaries(left=Boundary("symmetry"), right=Boundary("fixed"), bottom=Boundary("free"),
                       top=Boundary("driven", wav, after="free"))
    shear = Boundaries(left=Boundary("driven", wav, direction="tangential", others="fixed"), right=Boundary("symmetry"),
                       bottom=Boundary("fixed"), top=Boundary("free"))
    return [base, replace(base, boundaries=mixed),
            replace(base, boundaries=shear, forces=(PointForce(0.13, 0.31, wav, fx=0.6, fz=0.8),))]


@pytest.mark.parametrize("order,time_block", [(2, 1), (2, 3), (4, 2), (4, 4)])
def test_blocked_stepper_equals_the_two_pass_step(order, time_block):
    """The temporally blocked stepper (fdm/_blocked.py: cache tiles advanced time_block steps,
    then the seam trapezoids) gives the two-pass `step` result on every body point to round-off
    (relative 1e-13) after 23 steps from random fields with displacement kept: all edge
    conditions, corners, drives switching mode, point forces, several tiles, a partial block."""
    for scene in _blocked_scenes():
        cfg = FDMConfig(spacing=0.005, order=order, courant=0.3, time_block=time_block, tile_bytes=20000)
        blocked, two_pass = FDMRun(scene, cfg), FDMRun(scene, cfg)
        assert blocked.blocked and blocked.tiles is not None and len(blocked.tiles) > 3
        two_pass.use_stepper("per step")
        rng = np.random.default_rng(4)
        for name in blocked.F:
            a = rng.standard_normal(blocked.F[name].shape)
            blocked.F[name][:], two_pass.F[name][:] = a, a
        end = round(load_scene("uenishi2009").boundaries.left.wavelet.end_time(scene.material.cp(2)) / blocked.dt)
        blocked.n = two_pass.n = end - 10  # the drive's last steps, then (mixed) its release to free
        if scene.boundaries.top.kind == "driven":
            assert len(np.unique(blocked.model.conditions(blocked.n, 23)[0][:, 3, 0])) == 2
        blocked.advance(23)
        two_pass.advance(23)
        for name in blocked.F:
            body = blocked.grid.valid(blocked.F[name], name)
            np.testing.assert_allclose(body, two_pass.grid.valid(two_pass.F[name], name), rtol=1e-13, atol=1e-13)


def _sweep_scenes():
    """A 2D plate with CPML on three sides and a point force, a layered 2D plate, 3D boxes with
    and without CPML, every one with displacement kept; and the catalogue's cracked plates and
    surface loads (order 2 only: cracks are modelled at order 2)."""
    s2 = load_scene("uenishi2009")
    wav = s2.boundaries.left.wavelet
    s2 = replace(s2, geometry=replace(s2.geometry, Lx=0.12, Lz=0.2), receivers=Receivers(), output=Output())
    s3 = load_scene("uenishi2009_3d")
    s3 = replace(s3, geometry=replace(s3.geometry, Lx=0.12, Ly=0.06, Lz=0.08), receivers=Receivers(), output=Output())
    return [(replace(s2, boundaries=replace(ABSORBING, front=None, back=None),
                     forces=(PointForce(0.05, 0.1, wav, fx=0.6, fz=0.8),)), 0.01),
            (replace(s2, layers=(Layer("z", 0.0, 0.09, Material(2000.0, 1e4, 0.25)),)), 0.01),
            (replace(s3, boundaries=ABSORBING, forces=(PointForce(0.05, 0.04, wav, y=0.03, fy=1.0),)), 0.02), (s3, 0.02)]


@pytest.mark.parametrize("order", [2, 4])
def test_numba_time_loop_equals_the_python_step(order):
    """The two-pass loop in numba (fdm/_sweeps.py: many steps per call, CPML memory variables,
    point forces, crack faces and surface loads packed into arrays) equals k calls of the
    Python-orchestrated `step` bit for bit after 7 steps from random fields: CPML strips, a layered
    body, 3D boxes, point forces, cracks in both orientations and breaking a face, surface loads
    in 2D and 3D (with the crack faces' buffers)."""
    cases = [(scene, FDMConfig(spacing=h, order=order, courant=0.3, pml_width=5), 0) for scene, h in _sweep_scenes()]
    if order == 2:
        cases += [(scene, cfg, n0) for label, scene, cfg, n0, _ in CATALOGUE if "crack" in label or "load" in label]
    for scene, cfg, n0 in cases:
        loop, stepped = FDMRun(scene, cfg), FDMRun(scene, cfg)
        assert loop.stepper == "two-pass"
        stepped.use_stepper("per step")
        rng = np.random.default_rng(3)
        for name in loop.F:
            a = rng.standard_normal(loop.F[name].shape)
            loop.F[name][:], stepped.F[name][:] = a, a
        loop.n = stepped.n = n0
        loop.advance(7)
        stepped.advance(7)
        for name in loop.F:
            np.testing.assert_array_equal(loop.F[name], stepped.F[name], err_msg=name)
        if loop.cracks is not None:
            np.testing.assert_array_equal(loop.cracks.minus_all, stepped.cracks.minus_all)
            np.testing.assert_array_equal(loop.cracks.saved_all, stepped.cracks.saved_all)
        if loop.pml is not None:
            for phase in ("velocity", "stress"):
                for t0, t1 in zip(loop.pml.terms[phase], stepped.pml.terms[phase]):
                    np.testing.assert_array_equal(t0.psi, t1.psi)


def _wavefront_boxes():
    """3D boxes (Nz = 17, Ny = 11) with a point force and displacement kept: the embedded scene's
    edges, every kind of edge at once (mirror, fixed, free, a drive released to free), and each x
    or y edge fixed beside free z edges (the corners where the edges' rules meet)."""
    s3 = load_scene("uenishi2009_3d")
    wav = s3.boundaries.left.wavelet
    s3 = replace(s3, geometry=replace(s3.geometry, Lx=0.12, Ly=0.1, Lz=0.16), receivers=Receivers(), output=Output(),
                 forces=(PointForce(0.05, 0.04, wav, y=0.03, fy=1.0, fx=0.5),))
    mixed = Boundaries(left=Boundary("symmetry"), right=Boundary("fixed"), bottom=Boundary("free"),
                       top=Boundary("driven", wav, after="free"), front=Boundary("free"), back=Boundary("symmetry"))
    free = dict(left=Boundary("free"), right=Boundary("free"), bottom=Boundary("free"), top=Boundary("free"),
                front=Boundary("free"), back=Boundary("free"))
    fixed_one = [replace(s3, boundaries=Boundaries(**{**free, edge: Boundary("fixed")})) for edge in ("left", "back")]
    return [s3, replace(s3, boundaries=mixed)] + fixed_one


@pytest.mark.parametrize("order", [2, 4])
def test_3d_wavefront_equals_the_two_pass_step(order):
    """The 3D wavefront stepper (fdm/_wavefront.py: 2T half-steps moving through the z planes
    together, rows cut into one chunk per thread) gives the two-pass result on every body point
    bit for bit after 7 steps (several blocks, one partial) from random fields, for T = 1, 2, 3."""
    for scene in _wavefront_boxes():
        for T in (1, 2, 3):
            cfg = FDMConfig(spacing=0.01, order=order, courant=0.3, time_block=T)
            wave, two_pass = FDMRun(scene, cfg), FDMRun(scene, cfg)
            assert wave.stepper == "wavefront" and wave.time_block == T
            two_pass.use_stepper("two-pass")
            rng = np.random.default_rng(5)
            for name in wave.F:
                a = rng.standard_normal(wave.F[name].shape)
                wave.F[name][:], two_pass.F[name][:] = a, a
            end = round(scene.boundaries.top.wavelet.end_time(scene.material.cp(3)) / wave.dt) \
                if scene.boundaries.top.kind == "driven" else 0
            wave.n = two_pass.n = max(0, end - 3)  # the drive's last steps, then its release to free
            wave.advance(7)
            two_pass.advance(7)
            for name in wave.F:
                np.testing.assert_array_equal(wave.grid.valid(wave.F[name], name),
                                              two_pass.grid.valid(two_pass.F[name], name), err_msg=f"{name}, T={T}")












def test_every_scene_steps_in_numba_with_one_python_call_per_stretch():
    """On every catalogue scene (cracks and surface loads included) the run's own loop makes the
    same number of Python calls for 40 steps as for 4: the steps run inside numba, and the Python
    around a stretch (edge codes, force and load tables) does not grow with its length."""
    for label, scene, config, n0, _ in CATALOGUE:
        run = FDMRun(scene, config)
        run.n = n0
        calls = [round(k * python_calls_per_step(run, k)) for k in (40, 4)]  # compiles or loads first
        assert calls[0] == calls[1], (label, calls)
