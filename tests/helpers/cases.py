"""Scenes and measures that tests in several folders share."""
from dataclasses import replace

import numpy as np

from compare.exact import lamb_misfits
from scene import Output, Receivers, load_scene

CRACK_PLATE = load_scene("uenishi2009_smooth")  # the plate the crack tests cut
LAMB_BLOCK = load_scene("lamb_block")
LAMB_SURFACE = np.isclose([z for _, z in LAMB_BLOCK.receivers.coordinates()], LAMB_BLOCK.geometry.Lz)


def plain(scene, duration=0.4, **kw):
    """The scene without receivers or outputs (tests add what they read), `duration` long."""
    return replace(scene, **{"receivers": Receivers(), "output": Output(), "duration": duration, **kw})


def worst_lamb_surface_misfit(ds) -> float:
    """The worst peak-normalised misfit of a lamb_block run's surface traces against the exact solution."""
    return float(np.max(lamb_misfits(ds, "peak")[np.r_[LAMB_SURFACE, LAMB_SURFACE]]))
