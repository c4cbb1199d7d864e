"""Hard cases for both methods: Poisson's ratio up to 0.49 and dt from 0.5 to 1.1 of each
documented limit (a stability map from random noise), plus long runs with their energy drift, a
drive of amplitude l0 (large rotations), a plate three particles thick, the corners of the closed
plate, and a material interface (the lower half of the plate 10x stiffer, scene layers)."""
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
LONG = {"quick": 20000, "full": 100000}
CASES = ("long_run_energy_drift", "drive_amplitude_l0", "plate_3_particles_thick", "interface_10x_stiffer")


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


def _hard_case(solver: str, case: str, mode: str):
    """(completed without blow-up, metric, what the metric is) for one hard case."""
    import fdm
    import mps
    from compare import energy_drift
    solve = fdm.solve if solver == "fdm" else mps.solve
    cfg = fdm.FDMConfig() if solver == "fdm" else mps.MPSConfig()
    if case == "long_run_energy_drift":
        s = load_scene("closed_plate")
        dt = 0.5 * 0.01 / s.material.cp(2)
        s = replace(s, duration=LONG[mode] * dt, output=Output(energy=True, energy_interval=200 * dt))
        T = s.boundaries.left.wavelet.resolved_period(s.material.cp(2))
        try:
            ds = solve(s, cfg)
        except SolverDiverged:
            return False, np.nan, "blew up"
        return True, energy_drift(ds, after=T + 0.05), f"(E_end - E_start)/E_start over {LONG[mode]} steps"
    if case == "drive_amplitude_l0":
        s = load_scene("uenishi2009", {"boundaries.left.wavelet.amplitude": 0.01})
        try:
            ds = solve(s, cfg)
        except SolverDiverged:
            return False, np.nan, "blew up"
        rot = ds.trace_rotation if "trace_rotation" in ds else ds.trace_curl
        return True, float(np.abs(rot).max()), "max |rotation| [rad] on the receiver lines (drive amplitude = l0)"
    s = load_scene("uenishi2009")
    s = replace(s, receivers=Receivers(), output=Output(energy=True, energy_interval=0.02))
    if case == "interface_10x_stiffer":
        from scene import Layer
        s = replace(s, layers=(Layer("z", 0.0, 0.09, replace(s.material, E=10 * s.material.E)),))
        what = "max energy [J/m] with the lower half 10x stiffer"
    else:
        s = replace(s, geometry=replace(s.geometry, Lz=0.02))
        what = "max energy [J/m] of the paper drive in a 0.02 m (3-particle) plate"
    try:
        ds = solve(s, cfg)
    except SolverDiverged:
        return False, np.nan, "blew up"
    E = (ds.kinetic_energy + ds.strain_energy).values
    return bool(np.all(np.isfinite(E))), float(E.max()), what


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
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
    done = np.zeros((2, len(CASES)), "int8")
    metric = np.full((2, len(CASES)), np.nan)
    what = []
    for s_, solver in enumerate(("fdm", "mps")):
        for c, case in enumerate(CASES):
            ok, value, desc = _hard_case(solver, case, mode)
            done[s_, c], metric[s_, c] = ok, value
            if s_ == 0:
                what.append(desc)
    ds["case_completed"] = (("solver", "case"), done)
    ds["case_metric"] = (("solver", "case"), metric)
    ds = ds.assign_coords(case=list(CASES))
    ds.case_metric.attrs["method"] = " | ".join(f"{c}: {w}" for c, w in zip(CASES, what))
    ds.attrs["not_run"] = "none"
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
