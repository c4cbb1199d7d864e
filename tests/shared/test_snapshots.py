"""Snapshots at times off the time steps (mpsfdm.shared.timeloop.Schedule), against the exact
plane-wave solution."""
from dataclasses import replace

import numpy as np
import pytest

from fdm import FDMConfig
from fdm import solve as fdm_solve
from mps import MPSConfig
from mps import solve as mps_solve
from scene import load_scene

H = 0.005
SOLVERS = {"FDM o2": (fdm_solve, lambda dt: FDMConfig(spacing=H, order=2, dt=dt)),
           "FDM o4": (fdm_solve, lambda dt: FDMConfig(spacing=H, order=4, dt=dt)),
           "MPS lsmps": (mps_solve, lambda dt: MPSConfig(spacing=H, scheme="lsmps", dt=dt))}


@pytest.mark.parametrize("method", list(SOLVERS))
def test_a_snapshot_between_steps_is_as_accurate_as_one_on_a_step(method):
    """The plane P pulse u = f(x - cp t) between mirror walls, snapshots at a step and at 1/4, 1/2
    and 3/4 of the way to the next: each is recorded at the time asked for, and its max error
    against the exact profile at that time is within 1.3x the on-step snapshot's (measured
    0.98-1.14x: the linear interpolation between the two steps adds an O(dt^2) error well below the
    schemes'). The nearest step instead, or the two steps' weights swapped, gives 6-34x (seen)."""
    solve, config = SOLVERS[method]
    base = load_scene("plane_wave")
    dt = 0.4995 * H / base.fastest_cp()
    k = int(0.6 * base.duration / dt)
    times = tuple(dt * (k + f) for f in (0.0, 0.25, 0.5, 0.75))
    scene = replace(base, output=replace(base.output, snapshot_times=times))
    ds = solve(scene, config(dt))
    assert np.allclose(ds.time.values, times, rtol=1e-12, atol=0), (ds.time.values, times)
    pw = scene.plane_waves[0]
    errors = [float(np.abs(ds.ux.isel(time=i).values - pw.profile(ds.x.values, t, scene.material, scene.dim)[0]).max())
              / pw.amplitude for i, t in enumerate(times)]
    assert max(errors[1:]) <= 1.3 * errors[0], errors


DRAWN = 10  # generated cases of the interpolation bound


def _drawn_cases(seed: int = 2026, n: int = DRAWN) -> list[dict]:
    """Plane-wave cases nobody tuned: the solver and scheme, spacing, Courant number, Poisson's
    ratio, pulse width and three snapshot fractions of a step, drawn."""
    rng = np.random.default_rng(seed)
    methods = [*SOLVERS, "MPS paper"]
    return [dict(method=methods[int(rng.integers(len(methods)))], h=float(rng.choice([0.01, 0.005])),
                 courant=float(rng.uniform(0.3, 0.55)), nu=float(rng.uniform(0.2, 0.4)), width=float(rng.uniform(0.08, 0.15)),
                 fractions=tuple(sorted(rng.uniform(0.05, 0.95, 3).tolist()))) for _ in range(n)]


@pytest.mark.parametrize("case", _drawn_cases(), ids=lambda c: f"{c['method']}-h{c['h']}-c{c['courant']:.2f}")
def test_an_off_step_snapshot_is_the_interpolation_of_its_two_steps(case):
    """On drawn plane-wave cases (DRAWN of them: FDM o2/o4, MPS lsmps and paper, h = 1 or 0.5 cm,
    courant 0.3-0.55, nu 0.2-0.4, pulse width 8-15 cm, three fractions s of a step): a snapshot at
    (k + s) dt is within (1 - s) e_k + s e_(k+1) + s (1 - s) (cp dt / w)^2 of the exact Gaussian
    u = A exp(-((x - x0 - cp t) / w)^2), e the on-step snapshots' max errors (relative to A): the
    triangle inequality for a linear interpolation, whose own error on u is at most
    s (1 - s) dt^2 max|u_tt| / 2 = s (1 - s) (cp dt / w)^2 A. Theory, not a pin; the nearest step
    breaks it by the first-order term s cp dt max|u_x|."""
    base = load_scene("plane_wave")
    pw = replace(base.plane_waves[0], width=case["width"])
    material = replace(base.material, nu=case["nu"])
    cp = pw.speed(material, base.dim)
    dt = case["courant"] * case["h"] / cp
    k = int(0.5 * base.duration * base.plane_waves[0].speed(base.material, base.dim) / cp / dt)
    times = (k * dt, *(dt * (k + s) for s in case["fractions"]), (k + 1) * dt)
    scene = replace(base, material=material, plane_waves=(pw,), output=replace(base.output, snapshot_times=times))
    if case["method"] == "MPS paper":
        ds = mps_solve(scene, MPSConfig(spacing=case["h"], scheme="paper", dt=dt))
    else:
        solve, config = SOLVERS[case["method"]]
        ds = solve(scene, replace(config(dt), spacing=case["h"]))
    assert np.allclose(ds.time.values, times, rtol=1e-12, atol=0), (ds.time.values, times)
    err = [float(np.abs(ds.ux.isel(time=i).values - pw.profile(ds.x.values, t, material, scene.dim)[0]).max()) / pw.amplitude
           for i, t in enumerate(times)]
    for i, s in enumerate(case["fractions"], start=1):
        bound = (1 - s) * err[0] + s * err[-1] + s * (1 - s) * (cp * dt / pw.width) ** 2
        assert err[i] <= bound * (1 + 1e-9) + 1e-12, (case, s, err, bound)
