"""The crack study's one uncracked run per method and spacing (studies.crack.uncracked_overrides,
plain_for) against each cracked scene's own uncracked plate run apart."""
import numpy as np
import pytest

import fdm
import mps
from scene import load_scene
from studies.crack import SCENES, plain_for, uncracked_overrides


@pytest.mark.parametrize("solver, config", [(fdm, fdm.FDMConfig(spacing=0.01, order=2)),
                                            (mps, mps.MPSConfig(spacing=0.01, scheme="paper"))])
def test_the_shared_uncracked_run_gives_each_scenes_own(solver, config):
    """The uncracked plate with both scenes' receivers, its receivers picked for each scene by
    position, equals that scene's own preset without its crack, every trace to 1e-12 of its peak
    (the receivers are read, not modelled: only the picking could be wrong)."""
    shared = solver.solve(load_scene(SCENES[0], uncracked_overrides()), config)
    for scene in SCENES:
        own = solver.solve(load_scene(scene, {"cracks": []}), config)
        mine = plain_for(shared, scene)
        np.testing.assert_array_equal(mine.receiver_x.values, own.receiver_x.values)
        for v in ("trace_ux", "trace_uz"):
            np.testing.assert_allclose(mine[v].values, own[v].values, rtol=0, atol=1e-12 * np.abs(own[v].values).max())
