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
