"""The S0 strips the studies solve (mps.strip), cached beside the runs: the layouts and error-budget
studies ask for the same node-layout strips, and each is solved once per report. Apart from
studies.common so that what imports that (the command line) does not load scipy's root finders."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from mps import MPSConfig
from mps.strip import s0_phase_speed
from mpsfdm.shared.schema import write_atomic

from .common import ROOT, code_tag


def strip_speeds(outdir: Path, material: object, config: MPSConfig, rows: int, freqs: ArrayLike) -> np.ndarray:
    """mps.strip.s0_phase_speed, cached under <outdir>/runs/strips by every input and the source it
    runs (the package's modules and mps/strip.py): the layouts and error-budget studies ask for the
    same node-layout strips, and each is solved once per report."""
    freqs = [float(f) for f in np.atleast_1d(freqs)]
    source = hashlib.sha1((ROOT / "mps" / "strip.py").read_bytes()).hexdigest()[:10]
    key = json.dumps([repr(material), repr(config), int(rows), freqs, code_tag("mps"), source])
    path = Path(outdir) / "runs" / "strips" / f"s0_{hashlib.sha1(key.encode()).hexdigest()[:12]}.nc"
    try:
        with xr.open_dataset(path) as ds:
            if ds.attrs.get("key") == key:
                return ds.speed.values.copy()
    except Exception:  # none yet, or a damaged one (a truncated write): solve it again
        pass
    speeds = s0_phase_speed(material, config, rows, freqs)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(xr.Dataset({"speed": ("frequency", speeds, {"units": "m s-1", "long_name": "S0 phase speed of the strip"})},
                            coords={"frequency": ("frequency", freqs, {"units": "Hz"})}, attrs={"key": key}), path)
    return speeds
