"""The lamb_block scene (study studies/lamb.py): no edge reflection reaches a receiver within the run."""
from dataclasses import replace

import pytest

from scene import load_scene
from scene.presets import lamb_block_reflection_margin

SCENE = load_scene("lamb_block")


def test_no_edge_reflection_reaches_a_receiver_within_the_run():
    """Theory (image sources): the first P wave reflected by the left, right or bottom edge
    reaches the nearest receiver after the run ends, by 0.049 s; a block 0.2 m shallower would
    let the bottom reflection in, and the margin sees it."""
    margin = lamb_block_reflection_margin(SCENE)
    assert 0.0 < margin == pytest.approx(0.0495, abs=1e-3)
    lower = lambda z: z - 0.2
    shallow = replace(SCENE, geometry=replace(SCENE.geometry, Lz=lower(SCENE.geometry.Lz)),
                      forces=(replace(SCENE.forces[0], z=lower(SCENE.forces[0].z)),),
                      receivers=replace(SCENE.receivers, points=tuple((x, lower(z)) for x, z in SCENE.receivers.points)))
    assert lamb_block_reflection_margin(shallow) < 0.0




