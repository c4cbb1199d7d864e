"""The FDM's curl traces (FDMRun.curl_sampler: the few staggered values the receivers' nodes
read) against the whole-field path it replaces: node_curl of the node displacement fields
(node_field, with the cracks' face means), interpolated at the receivers."""
from dataclasses import replace

import numpy as np
import pytest

import fdm
from mpsfdm.shared.lattice import lattice_interpolator, node_curl, symmetry_planes
from scene import load_scene
from scene.presets import CRACK_X
from scene.symmetry import mirror_half

CASES = [("uenishi2009", dict(order=o, dtype=d), 0.01) for o in (2, 4) for d in ("float64", "float32")]
CASES += [("uenishi2009 half", dict(order=4), 0.005), ("crack_internal", dict(order=2), 0.01),
          ("crack_notch", dict(order=2), 0.01), ("crack_on_line", dict(order=2), 0.01)]


def _scene(name, h):
    if name == "uenishi2009 half":  # the mid-plane receivers' differences reach across the symmetry plane
        return mirror_half(load_scene("uenishi2009"), h)
    s = load_scene("crack_internal" if name == "crack_on_line" else name)
    points = tuple(s.receivers.points)
    if name == "crack_on_line":  # a receiver whose differences read the crack line's averaged nodes: the whole-field path
        points += ((CRACK_X + 1.5 * h, 0.1),)
    return replace(s, receivers=replace(s.receivers, points=points), output=replace(s.output, fields=("ux", "uz", "curl")))


@pytest.mark.parametrize("name, cfg, h", CASES)
def test_curl_traces_are_the_whole_field_curl(name, cfg, h):
    """From random displacement fields (CPML-free plates, the half plate's symmetry plane, a
    crack's duplicated nodes), the sampler's curl at every receiver equals node_curl of the node
    fields interpolated there, to 1e-13 of its largest value, orders 2 and 4, float32 and float64."""
    scene = _scene(name, h)
    run = fdm.FDMRun(scene, fdm.FDMConfig(spacing=h, **cfg))
    rng = np.random.default_rng(3)
    for k in ("ux", "uz"):
        run.F[k][:] = rng.standard_normal(run.F[k].shape)
    if run.cracks is not None:
        for m in run.cracks.minus:
            m["ut"][:] = rng.standard_normal(m["ut"].shape)
    points = list(scene.receivers.coordinates())
    names, traces = run.receiver_traces(points)
    assert "curl" in names
    idx, w = lattice_interpolator(points, run.h, run.body_n, run.grid.axes)
    want = np.sum(w * node_curl(run.node_field("ux"), run.node_field("uz"), run.h, symmetry_planes(scene)).ravel()[idx], axis=1)
    np.testing.assert_allclose(traces()["curl"], want, rtol=0, atol=1e-13 * np.abs(want).max())


def _generated(seed):
    """A drawn case: a scene (the paper plate, its half, Lamb's half-space with absorbing edges and
    a CPML, the half block with a symmetry edge), an order, a dtype, a spacing, and eight receivers
    anywhere in the body (off the nodes, on edges and corners too)."""
    rng = np.random.default_rng(seed)
    name = ["uenishi2009", "uenishi2009 half", "lamb", "lamb_half_block"][seed % 4]
    h = {"uenishi2009": 0.01, "uenishi2009 half": 0.005, "lamb": 0.02, "lamb_half_block": 0.05}[name]
    base = mirror_half(load_scene("uenishi2009"), h) if name == "uenishi2009 half" else load_scene(name)
    g = base.geometry
    points = [(float(rng.uniform(0, g.Lx)), float(rng.uniform(0, g.Lz))) for _ in range(6)] + [(0.0, g.Lz), (g.Lx, 0.0)]
    scene = replace(base, receivers=replace(base.receivers, points=tuple(points), lines=()),
                    output=replace(base.output, fields=("ux", "uz", "curl")))
    return scene, dict(order=int(rng.choice([2, 4])), dtype=str(rng.choice(["float32", "float64"])),
                       **({"pml_width": 6} if name == "lamb" else {})), h


@pytest.mark.parametrize("seed", range(12))
def test_curl_traces_on_generated_cases(seed):
    """Coverage over 12 drawn cases (`_generated`: four scenes with free, symmetry and absorbing
    edges and a CPML, orders 2 and 4, both dtypes, receivers off the nodes): the sampler's curl
    equals the whole-field curl at every receiver, to 1e-13 of its largest value."""
    scene, cfg, h = _generated(seed)
    run = fdm.FDMRun(scene, fdm.FDMConfig(spacing=h, **cfg))
    rng = np.random.default_rng(100 + seed)
    for k in ("ux", "uz"):
        run.F[k][:] = rng.standard_normal(run.F[k].shape)
    points = list(scene.receivers.coordinates())
    names, traces = run.receiver_traces(points)
    idx, w = lattice_interpolator(points, run.h, run.body_n, run.grid.axes)
    want = np.sum(w * node_curl(run.node_field("ux"), run.node_field("uz"), run.h, symmetry_planes(scene)).ravel()[idx], axis=1)
    np.testing.assert_allclose(traces()["curl"], want, rtol=0, atol=1e-13 * np.abs(want).max())
