"""A run of a scene's upper half (scene.symmetry.mirror_half) unfolded into the Dataset a run of the
whole scene writes: the same coordinates, receivers, names and units, so that compare/ and the
studies read it as they read a whole run.

Mirror about z = Lz/2: ux, vx, uy and vy are even, uz, vz and the curl (a rotation about y) odd,
and so is the particle rotation in 2D (about y); in 3D the MPS writes the rotation's angle, a
magnitude, which is even. The energies are twice the half's: both solvers count the mid-plane's own row at half
its weight in a half model (the FDM's trapezoid, the MPS's share, mps.edges), so the unfolded run
equals the whole run to rounding in every variable (tests/shared/test_unfold.py).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from scene import Scene, to_json
from scene.symmetry import mirrored_rows

from .lattice import receiver_line_names

ODD = {"uz", "vz", "rotation", "trace_uz", "trace_vz", "trace_curl", "trace_rotation"}  # flip under z -> Lz - z
MAGNITUDES_3D = {"rotation", "trace_rotation"}  # in 3D the MPS's rotation is an angle, |theta| >= 0: even


def unfold_half(half: xr.Dataset, whole: Scene, spacing: float) -> xr.Dataset:
    """The whole scene's Dataset from its upper half's run at `spacing` (see the module docstring)."""
    Lz, mid = whole.geometry.Lz, 0.5 * whole.geometry.Lz
    rows, below = zip(*mirrored_rows(Lz, spacing))
    ds = half.isel(z=list(rows)) if "z" in half.dims else half.copy()
    z_sign = xr.DataArray(np.where(below, -1.0, 1.0), dims="z")
    if "z" in ds.dims:
        ds = ds.assign_coords(z=("z", np.arange(len(rows)) * spacing, half.z.attrs))
    if "receiver" in half.dims:
        points = whole.receivers.coordinates()
        r_sign = xr.DataArray(np.where(np.array([p[1] for p in points]) < mid - 1e-9 * Lz, -1.0, 1.0), dims="receiver")
        names = receiver_line_names(whole)
        ds = ds.assign_coords(receiver_z=("receiver", np.array([p[1] for p in points]), half.receiver_z.attrs),
                              receiver_line=("receiver", np.asarray(names, dtype=str), half.receiver_line.attrs))
    odd = ODD - MAGNITUDES_3D if whole.dim == 3 else ODD
    for name in list(ds.data_vars):
        if name in odd:
            sign = z_sign if "z" in ds[name].dims else r_sign if "receiver" in ds[name].dims else 1.0
            ds[name] = (ds[name] * sign).assign_attrs(half[name].attrs)
        elif name in ("kinetic_energy", "strain_energy"):
            ds[name] = (2.0 * ds[name]).assign_attrs(half[name].attrs)
    ds.attrs.update(scene=to_json(whole), title=f"mpsfdm {half.attrs.get('solver', '')} run of scene {whole.name} (upper half, unfolded)",
                    model=f"the upper half z >= {mid:g} m with a symmetry edge at the mid-plane, unfolded (mpsfdm.shared.unfold)")
    return ds
