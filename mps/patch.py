"""Static patch check of a particle scheme: impose a uniform strain, read what each particle sees.

The lattice of a scene is deformed by u = eps x (eps symmetric, so no rotation: theta = 0,
q = identity) and one force evaluation is made. For each particle it reports

* the volumetric strain the scheme sees (its `volumetric_strain`: -p_i / lam for the pressure
  schemes, eq. 10 defines p = -lam eps_vol; the fit's tr grad u for lsmps), against the imposed
  tr(eps);
* the acceleration, in units of lam |eps| / (rho l0): zero in the interior of a consistent scheme;
  on a free edge a uniform stress is not in equilibrium, and the consistent nodal force (that of
  linear finite elements with the same nodes) is the traction sigma . n over the particle's share
  of the boundary: l0 on an edge, l0/2 on each face at a corner; |a| = |sigma . n_share| / (rho l0^2)
  is given beside it as `traction_acceleration_norm`.

Nothing here advances time; it is a diagnostic of the discrete operators only.
"""
from __future__ import annotations

import json
from dataclasses import asdict, replace

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from scene import Boundaries, Boundary, Geometry, Material, Scene

from .config import MPSConfig
from .run import MPSRun


def uniform_strain_response(scene: Scene, config: MPSConfig, strain: ArrayLike) -> xr.Dataset:
    """Response of every particle of `scene`'s lattice (all edges made free, no sources) to the
    uniform strain `strain` (d x d, symmetric, columns ordered as the particle coordinates:
    (x, z) in 2D, (x, y, z) in 3D)."""
    eps = np.asarray(strain, float)
    if not np.allclose(eps, eps.T):
        raise ValueError("strain must be symmetric (a rotation is not a strain)")
    free = Boundaries(**{name: Boundary("free") for name, _ in scene.edges()})
    body = replace(scene, boundaries=free, forces=(), plane_waves=())
    run = MPSRun(body, config)
    run.pos[:] = run.x0 + run.x0 @ eps.T
    run.accelerations()
    mat = body.material
    lam, mu = mat.lam(body.dim), mat.mu
    tr = float(np.trace(eps))
    shape = tuple(run.body_n[a] for a in run.axes)
    scale = lam * np.abs(eps).max() / (mat.rho * run.l0)
    sigma = lam * tr * np.eye(body.dim) + 2 * mu * eps
    # outward normals of the faces each particle lies on (corners: the sum of both)
    lo, hi = run.x0.min(0), run.x0.max(0)
    normal = (np.isclose(run.x0, hi, atol=1e-9 * run.l0).astype(float)
              - np.isclose(run.x0, lo, atol=1e-9 * run.l0).astype(float))
    faces = np.maximum(np.abs(normal).sum(1, keepdims=True), 1.0)
    traction = (normal / faces) @ sigma.T / (mat.rho * run.l0)
    names = ["x", "z"] if body.dim == 2 else ["x", "y", "z"]
    dims = tuple(run.axes)
    seen = run.scheme.volumetric_strain(run.particles)
    data = {"volumetric_strain": (dims, seen.reshape(shape)),
            "volumetric_ratio": (dims, (seen / tr).reshape(shape) if tr != 0 else np.full(shape, np.nan)),
            "acceleration_norm": (dims, (np.linalg.norm(run.acc, axis=1) / scale).reshape(shape)),
            "traction_acceleration_norm": (dims, (np.linalg.norm(traction, axis=1) / scale).reshape(shape)),
            "on_boundary": (dims, (np.abs(normal).sum(1) > 0).reshape(shape)),
            "on_corner": (dims, (np.abs(normal).sum(1) > 1).reshape(shape))}
    for k, c in enumerate(names):
        data[f"acceleration_{c}"] = (dims, (run.acc[:, k] / scale).reshape(shape))
    coords = {a: np.arange(run.body_n[a]) * run.l0 for a in run.axes}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(config=json.dumps(asdict(config), sort_keys=True), strain=json.dumps(eps.tolist()),
                    imposed_volumetric_strain=tr, acceleration_unit="lam |eps|_max / (rho l0)",
                    method=__doc__.split("\n\n")[0])
    return ds


def surface_ratios(patch: xr.Dataset) -> tuple[float, float]:
    """(edge, corner): the volumetric strain a particle sees over the imposed one, at the middle of
    the top face and at its right-hand corner, from `uniform_strain_response`."""
    r = patch.volumetric_ratio
    return float(r.isel(z=-1, x=patch.sizes["x"] // 2)), float(r.isel(z=-1, x=-1))


def measured_phase_speeds(material: Material, config: MPSConfig, wavelength: float, n_side: int = 24) -> tuple[float, float]:
    """P and S phase speeds along x of a rotation-free particle scheme (`config.scheme` "tlsph"),
    measured from its own force kernel: on a free n_side^2 block, u = A cos(k (x - x_c)) e_x (P) or
    e_z (S) with A = 1e-9 l0 gives a(x_c) = -omega^2 u(x_c) at the centre particle, whose
    neighbourhood (and its neighbours') is a full interior lattice; c = omega / k."""
    l0 = config.spacing
    block = Scene(name="dispersion_block", material=material, duration=1.0, boundaries=Boundaries(),
                  geometry=Geometry(Lx=(n_side - 1) * l0, Lz=(n_side - 1) * l0))
    run = MPSRun(block, config)
    c = int(np.argmin(np.linalg.norm(run.x0 - run.x0.mean(0), axis=1)))
    k = 2 * np.pi / wavelength
    A = 1e-9 * l0
    out = []
    for col in (0, 1):
        run.pos[:] = run.x0
        run.pos[:, col] += A * np.cos(k * (run.x0[:, 0] - run.x0[c, 0]))
        run.accelerations()
        out.append(np.sqrt(-run.acc[c, col] / A) / k)
    return tuple(out)
