"""Hard cases for both methods: Poisson's ratio up to 0.49 and dt around each documented limit."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import xarray as xr

from mpsfdm.timeloop import SolverDiverged
from scene import Boundary, Output, Receivers, load_scene

NUS = {"quick": [0.2, 0.3, 0.49], "full": [0.2, 0.3, 0.4, 0.45, 0.49]}
FACTORS = {"quick": [0.5, 0.99, 1.01, 1.1], "full": [0.5, 0.9, 0.99, 1.01, 1.05, 1.1]}
STEPS = {"quick": 600, "full": 3000}


def _case(solver, nu, factor, steps):
    """Growth rate per unit time of max|u| from step 50 to the end, and whether the run blew up."""
    import fdm
    import mps
    s = load_scene("uenishi2009")
    s = replace(s, material=replace(s.material, nu=nu), receivers=Receivers(), output=Output(),
                boundaries=replace(s.boundaries, left=Boundary("free")))
    mod, cfg = (fdm, fdm.FDMConfig(check_stability=False)) if solver == "fdm" else (mps, mps.MPSConfig(check_stability=False))
    dt = factor * mod.stable_dt(s, cfg)
    run = (fdm.FDMRun if solver == "fdm" else mps.MPSRun)(s, replace(cfg, dt=dt))
    rng = np.random.default_rng(0)
    if solver == "fdm":
        run._forces = []
        for k in ("vx", "vz"):
            run.F[k][:] = 1e-6 * rng.standard_normal(run.F[k].shape)
        amp = lambda: max(float(np.abs(run.F[k]).max()) for k in ("vx", "vz"))
    else:
        run.vel[:] = 1e-6 * rng.standard_normal(run.vel.shape)
        amp = lambda: float(np.abs(run.vel).max())
    for _ in range(50):
        run.step()
    a0 = amp()
    with np.errstate(all="ignore"):
        for n in range(steps):
            run.step()
            if not np.isfinite(amp()) or amp() > 1e100:
                return np.inf, n + 50
    rate = np.log(amp() / a0) / (steps * dt)
    return rate, -1


def compute(outdir: Path, mode: str = "full") -> xr.Dataset:
    nus, facs, steps = NUS[mode], FACTORS[mode], STEPS[mode]
    rate = np.zeros((2, len(nus), len(facs)))
    blow = np.zeros_like(rate, dtype=int)
    for s, solver in enumerate(("fdm", "mps")):
        for i, nu in enumerate(nus):
            for j, f in enumerate(facs):
                rate[s, i, j], blow[s, i, j] = _case(solver, nu, f, steps)
    ds = xr.Dataset({"growth_rate": (("solver", "nu", "dt_factor"), rate),
                     "blowup_step": (("solver", "nu", "dt_factor"), blow)},
                    coords={"solver": ["fdm", "mps"], "nu": nus, "dt_factor": facs})
    ds["stable"] = (ds.growth_rate < 1.0).astype("int8")
    ds.growth_rate.attrs.update(units="s-1", method=f"log growth of max velocity per second over {steps} steps from random noise")
    ds.attrs["mode"] = mode
    return ds


def plot(ds: xr.Dataset):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, solver in zip(axes, ds.solver.values):
        r = ds.growth_rate.sel(solver=solver).values
        shown = np.where(np.isfinite(r), np.clip(r, -5, 200), 200)
        im = ax.imshow(shown, origin="lower", aspect="auto", cmap="magma",
                       extent=[-0.5, len(ds.dt_factor) - 0.5, -0.5, len(ds.nu) - 0.5])
        ax.set_xticks(range(len(ds.dt_factor)), [f"{f:g}" for f in ds.dt_factor.values])
        ax.set_yticks(range(len(ds.nu)), [f"{n:g}" for n in ds.nu.values])
        for i in range(len(ds.nu)):
            for j in range(len(ds.dt_factor)):
                ax.text(j, i, "ok" if bool(ds.stable.sel(solver=solver)[i, j]) else "X", ha="center", va="center", color="c")
        ax.set_title(f"{solver}: growth rate [1/s] (X: unstable)")
        ax.set_xlabel("dt / documented limit")
        ax.set_ylabel("nu")
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    return fig
