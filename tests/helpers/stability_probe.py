"""Shared by the particle stability tests: how much random noise grows at a given time step."""
from dataclasses import replace

import numpy as np

from mps import MPSRun, stable_dt


def noise_growth(scene, config, factors, spin: bool, steps: int = 400) -> dict:
    """{factor: max|u| after `steps` steps / max|u| after 20} for random velocities (and angular
    velocities when `spin`) at dt = factor * stable_dt; an overflow counts as infinite growth."""
    out = {}
    for f in factors:
        run = MPSRun(scene, replace(config, check_stability=False, dt=f * stable_dt(scene, config)))
        rng = np.random.default_rng(4)
        run.vel[:] = rng.standard_normal(run.vel.shape) * 1e-6
        if spin:
            run.omega[:] = rng.standard_normal(run.omega.shape) * 1e-4
        for _ in range(20):
            run.step()
        a = np.abs(run.displacement()).max()
        with np.errstate(all="ignore"):
            for _ in range(steps):
                run.step()
        grown = np.abs(run.displacement()).max() / a
        out[f] = grown if np.isfinite(grown) else np.inf
    return out
