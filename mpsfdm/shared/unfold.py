"""A run of a scene's half or quarter (scene.symmetry.mirror_half, mirror_model) unfolded into the
Dataset a run of the whole scene writes: the same coordinates, receivers, names and units, so that
compare/ and the studies read it as they read a whole run.

Mirror about z = Lz/2: ux, vx, uy and vy are even, uz, vz and the curl (a rotation about y) odd,
and so is the particle rotation in 2D (about y); in 3D the MPS writes the rotation's angle, a
magnitude, which is even. Mirror about y = Ly/2 (3D): uy and vy odd, the rest even (the curl, the
rotation about y, a pseudovector's component along the plane's normal, is even). The energies are
twice the half's: both solvers count a mirror plane's own row at half its weight in a half model
(the FDM's trapezoid, the MPS's share, mps.edges), a quarter at a quarter where two planes meet, so
the unfolded run equals the whole run to rounding in every variable (tests/shared/test_unfold.py).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from scene import Scene, to_json
from scene.symmetry import AXES, PLANE_NAMES, mirrored_rows

from .lattice import receiver_line_names

# the variables that flip under each mirror
ODD = {"z": {"uz", "vz", "rotation", "trace_uz", "trace_vz", "trace_curl", "trace_rotation"},
       "y": {"uy", "vy", "trace_uy", "trace_vy"}}
MAGNITUDES_3D = {"rotation", "trace_rotation"}  # in 3D the MPS's rotation is an angle, |theta| >= 0: even
UNFOLDED = ", with a symmetry face at each mid-plane, unfolded (mpsfdm.shared.unfold)"


def unfold_half(half: xr.Dataset, whole: Scene, spacing: float, axis: str = "z") -> xr.Dataset:
    """The whole scene's Dataset from the run of its half across the mid-plane normal to `axis` at
    `spacing` (see the module docstring)."""
    _, _, length, index = AXES[axis]
    L = getattr(whole.geometry, length)
    mid = 0.5 * L
    rows, below = zip(*mirrored_rows(L, spacing))
    ds = half.isel({axis: list(rows)}) if axis in half.dims else half.copy()
    sign = xr.DataArray(np.where(below, -1.0, 1.0), dims=axis)
    if axis in ds.dims:
        ds = ds.assign_coords({axis: (axis, np.arange(len(rows)) * spacing, half[axis].attrs)})
    if "receiver" in half.dims:
        points = whole.receivers.coordinates()
        across = np.array([p[index] for p in points])
        r_sign = xr.DataArray(np.where(across < mid - 1e-9 * L, -1.0, 1.0), dims="receiver")
        names = receiver_line_names(whole)
        ds = ds.assign_coords({f"receiver_{axis}": ("receiver", across, half[f"receiver_{axis}"].attrs),
                               "receiver_line": ("receiver", np.asarray(names, dtype=str), half.receiver_line.attrs)})
    odd = ODD[axis] - MAGNITUDES_3D if whole.dim == 3 else ODD[axis]
    for name in list(ds.data_vars):
        if name in odd:
            flip = sign if axis in ds[name].dims else r_sign if "receiver" in ds[name].dims else 1.0
            ds[name] = (ds[name] * flip).assign_attrs(half[name].attrs)
        elif name in ("kinetic_energy", "strain_energy"):
            ds[name] = (2.0 * ds[name]).assign_attrs(half[name].attrs)
    parts = [p for p in half.attrs.get("model", "").removesuffix(UNFOLDED).split(" and ") if p]
    parts.insert(0, f"the {PLANE_NAMES[axis]} {axis} >= {mid:g} m")
    names = [n for p in parts for n in PLANE_NAMES.values() if p.startswith(f"the {n} ")]
    ds.attrs.update(scene=to_json(whole), model=" and ".join(parts) + UNFOLDED,
                    title=f"mpsfdm {half.attrs.get('solver', '')} run of scene {whole.name} ({' and '.join(names)}, unfolded)")
    return ds


def unfold_model(model: xr.Dataset, steps: list[tuple[str, Scene]], spacing: float) -> xr.Dataset:
    """The whole scene's Dataset from the run of its mirror model (scene.symmetry.mirror_model's
    model and steps): each half unfolded in the reverse order of the mirrors."""
    for axis, parent in reversed(steps):
        model = unfold_half(model, parent, spacing, axis)
    return model
