"""The MPS receivers' sampler (mps.receivers) against the whole-field path it replaces: the node
fields of every particle (run.node_values) interpolated at the receivers (lattice_interpolator)."""
from dataclasses import replace

import numpy as np
import pytest

import mps
from mps.receivers import node_operator
from mpsfdm.shared.lattice import lattice_interpolator
from scene import load_scene
from scene.symmetry import mirror_half

CASES = [("uenishi2009_smooth", dict(scheme=s, layout=lay), 0.01) for s in ("paper", "corrected", "tlsph", "lsmps")
         for lay in ("node", "cell")]
CASES += [("crack_internal", dict(scheme="paper"), 0.01), ("crack_notch", dict(scheme="lsmps"), 0.01),
          ("lamb_half_block", dict(scheme="lsmps"), 0.05), ("lamb_half_block", dict(scheme="paper", layout="cell"), 0.05)]


def _perturbed(scene, cfg, h, seed=1):
    run = mps.MPSRun(scene, mps.MPSConfig(spacing=h, **cfg))
    rng = np.random.default_rng(seed)
    run.pos[:] = run.x0 + 1e-4 * rng.standard_normal(run.pos.shape)
    if run.theta is not None:
        run.theta[:] = 1e-3 * rng.standard_normal(run.theta.shape)
    run.accelerations()  # TLSPH's deformation gradient, read by its rotation
    return run


HALF = "uenishi2009_smooth half"  # the plate's upper half at 5 mm: receivers on its symmetry edge
HALF_CASES = [(HALF, dict(scheme=s, layout=lay), 0.005) for s in ("paper", "lsmps") for lay in ("node", "cell")]


@pytest.mark.parametrize("name, cfg, h", CASES + HALF_CASES)
def test_the_sampler_gives_the_whole_field_interpolation(name, cfg, h):
    """From random displacements and rotations, every receiver field the sampler gives (ux, uz,
    the scheme's rotation of the particles it reads, curl from the few particles its differences
    reach) equals the whole node field interpolated at the receivers, to rounding (1e-14 of the
    field's largest value): node and cell layouts, every scheme, cracked plates (their face
    copies), the half block's symmetry halo and the half plate's mid-plane receivers (the curl's
    difference across the plane)."""
    scene = mirror_half(load_scene("uenishi2009_smooth"), h) if name == HALF else load_scene(name)
    run = _perturbed(scene, cfg, h)
    points = list(scene.receivers.coordinates())
    names, sample = run.receiver_traces(points)
    idx, w = lattice_interpolator(points, run.l0, run.body_n, run.axes)
    got = sample()
    for f in names:
        want = np.sum(w * run.node_field(f).ravel()[idx], axis=1)
        np.testing.assert_allclose(got[f], want, rtol=0, atol=1e-14 * np.abs(want).max(), err_msg=f)


@pytest.mark.parametrize("name, cfg, h", CASES[::3] + [("uenishi2009_smooth", dict(scheme="paper"), 0.005)])
def test_the_node_operator_is_node_values(name, cfg, h):
    """node_operator(run) @ v equals run.node_values(v) for random per-particle values (to
    rounding): the crack nodes' face means, the cell layout's Kronecker product of its per-axis
    operators, the body's nodes out of a symmetry halo (the smooth plate's half at 5 mm)."""
    scene = load_scene(name)
    if h == 0.005:
        scene = mirror_half(scene, h)
        assert scene is not None and any(b.kind == "symmetry" for _, b in scene.edges())
    run = mps.MPSRun(scene, mps.MPSConfig(spacing=h, **cfg))
    v = np.random.default_rng(2).standard_normal(len(run.x0))
    np.testing.assert_allclose(node_operator(run) @ v, run.node_values(v), rtol=0, atol=1e-14)



@pytest.mark.parametrize("seed", range(8))
def test_the_sampler_on_generated_cases(seed):
    """Coverage over 8 drawn cases: the smooth plate (whole or its half at 5 mm) or the half block
    (a symmetry edge), a scheme and layout drawn, curl among the fields, eight receivers anywhere in
    the body (off the nodes, corners too): every sampled field equals the whole node field
    interpolated there, to 1e-14 of its largest value."""
    rng = np.random.default_rng(seed)
    name = ["uenishi2009_smooth", HALF, "lamb_half_block"][seed % 3]
    h = {"uenishi2009_smooth": 0.01, HALF: 0.005, "lamb_half_block": 0.05}[name]
    base = mirror_half(load_scene("uenishi2009_smooth"), h) if name == HALF else load_scene(name)
    g = base.geometry
    points = tuple((float(rng.uniform(0, g.Lx)), float(rng.uniform(0, g.Lz))) for _ in range(6)) + ((0.0, g.Lz), (g.Lx, 0.0))
    scene = replace(base, receivers=replace(base.receivers, points=points, lines=()),
                    output=replace(base.output, fields=("ux", "uz", "curl")))
    cfg = dict(scheme=str(rng.choice(["paper", "corrected", "tlsph", "lsmps"])), layout=str(rng.choice(["node", "cell"])))
    run = _perturbed(scene, cfg, h, seed)
    names, sample = run.receiver_traces(list(points))
    assert "curl" in names
    idx, w = lattice_interpolator(list(points), run.l0, run.body_n, run.axes)
    got = sample()
    for f in names:
        want = np.sum(w * run.node_field(f).ravel()[idx], axis=1)
        np.testing.assert_allclose(got[f], want, rtol=0, atol=1e-14 * np.abs(want).max(), err_msg=f"{f} {cfg}")
