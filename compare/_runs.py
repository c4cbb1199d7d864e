"""What every compare/ function reads off a run: its scene, and the receivers of a named line."""
from __future__ import annotations

import numpy as np
import xarray as xr

from mpsfdm.shared.schema import SchemaError
from scene import scene_from_json


def run_scene(ds: xr.Dataset):
    """The run's scene as the current scene/ definition reads it (fields a file predates take
    their defaults); scene/ is the shared definition, not a solver."""
    return scene_from_json(ds.attrs["scene"])


def line_mask(ds: xr.Dataset, line: str) -> np.ndarray:
    """Boolean mask of the receivers on `line`, refusing a name the run does not have."""
    sel = (ds.receiver_line == line).values
    if not sel.any():
        raise SchemaError(f"no receiver line named {line!r} in the run; give one of the scene's receiver lines")
    return sel
