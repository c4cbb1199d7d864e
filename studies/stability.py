"""Hard cases for both methods: Poisson's ratio up to 0.49 and dt from 0.5 to 1.1 of each
documented limit (a stability map from random noise), plus long runs with their energy drift, a
drive of amplitude l0 (large rotations), a plate three particles thick, the corners of the closed
plate, a material interface (the lower half of the plate 10x stiffer, scene layers), and a long run
in a box with four absorbing edges, whose energy inside must fall and never grow.

In 3D (the rows "fdm 3D" and "mps lsmps 3D") the same cases on bodies extruded in y (`extruded`:
free front and back faces, absorbing ones for the absorbing box), smaller so that a row costs
about what a 2D row does: the map on a free 0.1 x 0.05 x 0.05 m box (11 x 6 x 6 particles, where
the faces' edges and corners are most of the body), the long run on a 0.3 m slab 0.05 m deep with
a tenth of the 2D steps (full mode), the drive of amplitude l0 and the thin plate on 0.5 m slabs
0.05 m deep, the absorbing box 0.4 m a side at 0.04 m with a tenth of the 2D steps (full mode). The 3D
drive's measure is max |ux| on the receiver line (the FDM's curl traces are 2D only).

Over 300 lines: the map, the hard cases in 2D and 3D, and their report text read as one."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from compare import energy_drift
from mpsfdm.shared.timeloop import SolverDiverged
from scene import Boundary, ConfigError, Layer, Output, Receivers, Scene, SceneError, load_scene

from .common import SOLVERS, PerMode
from .sweep import map_calls
from .text import figures_of, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

NUS = PerMode(smoke=[0.2, 0.49], quick=[0.2, 0.3, 0.49], full=[0.2, 0.3, 0.4, 0.45, 0.49])
FACTORS = PerMode(quick=[0.5, 0.99, 1.01, 1.1], full=[0.5, 0.9, 0.99, 1.01, 1.05, 1.1])
STEPS = PerMode(smoke=400, quick=800, full=4000)
# the measured limit's resolution: the width its bracket shrinks to (0.8 / 2^9 in the full mode)
RESOLUTION = PerMode(smoke=0.2, quick=0.05, full=0.0015625)
LONG = PerMode(smoke=2000, quick=5000, full=100000)
# the absorbing box: 50, 125 and 1000 P crossings of its body
ABSORBING_STEPS = PerMode(smoke=2000, quick=5000, full=40000)
NOT_MODELLED = -1  # case_completed of a case the run's scheme refuses to model
CASES = ("long_run_energy_drift", "drive_amplitude_l0", "plate_3_particles_thick", "interface_10x_stiffer",
         "absorbing_box_energy")
GROWTH_LIMIT = 1.0  # log10 growth of max|v| over the second half of a run above which it is unstable
FIRST_HALF_ALLOWANCE = 2.0  # decades a transient may grow in the first half
CRITERION = (f"unstable when max|v| grows more than 10^{GROWTH_LIMIT:g} over the second half of the run from seeded "
             f"random velocities (and angular velocities for MPS), or more than 10^{GROWTH_LIMIT + FIRST_HALF_ALLOWANCE:g} "
             "over the first half (a blow-up that has saturated), or overflows; the first half lets transients pass")


# the runs the study compares: solver package, config settings (the MPS rows are schemes), dimension
RUNS = {"fdm": ("fdm", {}, 2), "mps": ("mps", {}, 2), "mps lsmps": ("mps", {"scheme": "lsmps"}, 2),
        "fdm 3D": ("fdm", {}, 3), "mps lsmps 3D": ("mps", {"scheme": "lsmps"}, 3)}
DEPTH_3D = 0.05  # m: the y extent of the 3D bodies (6 particles at 0.01 m)
# the 3D long run (its drive ends after 130 steps) and the 3D absorbing box (50, 60, 100 P crossings)
LONG_3D = PerMode(smoke=2000, quick=2500, full=10000)
ABSORBING_STEPS_3D = PerMode(smoke=2000, quick=2500, full=4000)


def _config(solver: str, **settings: object) -> tuple[object, object]:
    """(the solver package, its config with the run's own settings and `settings`)."""
    package, own, _ = RUNS[solver]
    module = SOLVERS[package]
    return module, module.Config(**own, **settings)


def extruded(s: Scene, depth: float, faces: str = "free") -> Scene:
    """The 2D scene `s` as a 3D body `depth` deep in y: front and back faces of kind `faces`, forces
    and receivers on the mid-plane y = depth / 2 (no curl traces: they are 2D only)."""
    mid = 0.5 * depth
    lines = tuple(replace(ln, start=(*ln.start, mid), end=(*ln.end, mid)) for ln in s.receivers.lines)
    receivers = replace(s.receivers, points=tuple((*p, mid) for p in s.receivers.points), lines=lines)
    return replace(s, geometry=replace(s.geometry, Ly=depth), forces=tuple(replace(f, y=mid) for f in s.forces),
                   receivers=receivers, output=replace(s.output, fields=tuple(f for f in s.output.fields if f != "curl")),
                   boundaries=replace(s.boundaries, front=Boundary(faces), back=Boundary(faces)))


def _body(s: Scene, dim: int, Lx: float | None = None, Lz: float | None = None, faces: str = "free") -> Scene:
    """The case's 2D scene `s` in 2D; in 3D the same scene shortened to Lx x Lz (where given) and
    extruded DEPTH_3D deep (the absorbing box: as deep as it is wide)."""
    if dim == 2:
        return s
    g = s.geometry
    Lx, Lz = Lx or g.Lx, Lz or g.Lz
    inside = lambda p: p[0] <= Lx + 1e-12 and p[1] <= Lz + 1e-12
    lines = []
    for ln in s.receivers.lines:  # the receivers of a line that the shorter body still holds
        step = [(b - a) / max(1, ln.n - 1) for a, b in zip(ln.start, ln.end)]
        n = sum(inside([a + k * d for a, d in zip(ln.start, step)]) for k in range(ln.n))
        if n:
            lines.append(replace(ln, end=tuple(a + (n - 1) * d for a, d in zip(ln.start, step)), n=n))
    receivers = replace(s.receivers, points=tuple(p for p in s.receivers.points if inside(p)), lines=tuple(lines))
    s = replace(s, geometry=replace(g, Lx=Lx, Lz=Lz), receivers=receivers)
    return extruded(s, g.Lx if faces == "absorbing" else DEPTH_3D, faces)


def _growth(solver: str, nu: float, factor: float, steps: int) -> float:
    """The growth measure of CRITERION from the same seeded noise in the free-edged paper plate at
    dt = factor x the documented limit: log10(max|v| at the end / at mid-run), or the first half's
    log10 growth less FIRST_HALF_ALLOWANCE when larger; inf on overflow."""
    s = load_scene("uenishi2009")
    s = replace(s, material=replace(s.material, nu=nu), receivers=Receivers(), output=Output(),
                boundaries=replace(s.boundaries, left=Boundary("free")))
    s = _body(s, RUNS[solver][2], Lx=0.1, Lz=0.05)
    module, cfg = _config(solver, check_stability=False)
    try:
        run = module.Run(s, replace(cfg, dt=factor * module.stable_dt(s, cfg)))
    except (ConfigError, SceneError):  # a Poisson's ratio the scheme refuses (lsmps: mps.modes.corner_mode_zeta): not modelled
        return np.nan
    run.seed_noise(np.random.default_rng(0))
    start = run.max_speed()
    with np.errstate(all="ignore"):
        run.advance(steps // 2)
        mid = run.max_speed()
        run.advance(steps - steps // 2)
        end = run.max_speed()
    if not (np.isfinite(mid) and np.isfinite(end)) or mid > 1e100 or end > 1e100:
        return np.inf
    # a run that already grew 1000x in its first half has blown up and may have saturated (large
    # rotations), so its second half alone would look stable
    return float(max(np.log10(end / mid), np.log10(mid / start) - FIRST_HALF_ALLOWANCE))


def map_bracket(factors: list[float], growth: np.ndarray) -> tuple[float, float | None]:
    """(lo, hi): the smallest dt factor the map found unstable by CRITERION and the largest stable
    one below it (0 if none); (the largest factor, None) when the map found none unstable."""
    unstable = [f for f, g in zip(factors, growth) if g > GROWTH_LIMIT]
    if not unstable:
        return max(factors), None
    hi = min(unstable)
    return max([f for f, g in zip(factors, growth) if f < hi and g <= GROWTH_LIMIT], default=0.0), hi


def measured_limit(solver: str, nu: float, steps: int, resolution: float, lo: float, hi: float | None) -> float:
    """The smallest dt / documented limit found unstable by CRITERION, bisected from the growth
    map's bracket [lo, hi] (map_bracket; hi None: doubled from lo until unstable) until it is at
    most `resolution` wide; finite runs see growth only above the true limit, so this bounds it
    from above by at most the bracket's width."""
    while hi is None:
        lo, hi = (lo, 2 * lo) if _growth(solver, nu, 2 * lo, steps) > GROWTH_LIMIT else (2 * lo, None)
        if hi is None and lo > 5:
            return np.nan
    while hi - lo > resolution * (1 + 1e-9):  # (a halving to exactly the resolution is done)
        mid = 0.5 * (lo + hi)
        if _growth(solver, nu, mid, steps) > GROWTH_LIMIT:
            hi = mid
        else:
            lo = mid
    return hi


def long_run_drift(module: object, cfg: object, steps: int, dim: int = 2) -> float:
    """(E_end - E_start) / E_start of the closed plate (driven at the left edge, then held; in 3D
    0.3 m long and DEPTH_3D deep) over `steps` steps at courant 0.5 and l0 = 0.01 m, from the end of
    its drive; NaN if it blows up."""
    s = _body(load_scene("closed_plate"), dim, Lx=0.3)
    dt = 0.5 * 0.01 / s.material.cp(s.dim)
    s = replace(s, duration=steps * dt, output=Output(energy=True, energy_interval=200 * dt))
    T = s.boundaries.left.wavelet.resolved_period(s.material.cp(s.dim))
    try:
        ds = module.solve(s, cfg)
    except SolverDiverged:
        return np.nan
    return energy_drift(ds, after=T + 0.05)


def absorbing_box_energy(module: object, cfg: object, steps: int, dim: int = 2) -> tuple[float, float]:
    """(max_t (E(t) - min_{t' <= t} E(t')) / max E, E_end / max E) of the energy inside a 0.4 m
    box with four absorbing edges after its Ricker force (T = 0.2 s, at the centre) has ended, over
    `steps` steps at l0 = 0.02 m and courant 0.5; (NaN, NaN) if it blows up. In 3D: six absorbing
    faces, l0 = 0.04 m (11^3 particles) and the FDM's CPML 10 cells deep (the energy sampled 100
    times), at a cost like the 2D box's."""
    s = load_scene("lamb_block", {"geometry.Lx": 0.4, "geometry.Lz": 0.4, "forces.0.x": 0.2, "forces.0.z": 0.2,
                                  "forces.0.wavelet.period": 0.2, "receivers.points": [],
                                  **{f"boundaries.{e}.kind": "absorbing" for e in ("left", "right", "bottom", "top")}})
    s = _body(s, dim, faces="absorbing")
    h, samples, thinner = (0.02, 400, {}) if dim == 2 else (0.04, 100, {"pml_width": 10} if hasattr(cfg, "pml_width") else {})
    dt = 0.5 * h / s.material.cp(s.dim)
    s = replace(s, duration=steps * dt, output=Output(energy=True, energy_interval=max(1, steps // samples) * dt))
    try:
        ds = module.solve(s, replace(cfg, spacing=h, courant=0.5, **thinner))
    except SolverDiverged:
        return np.nan, np.nan
    E = (ds.kinetic_energy + ds.strain_energy).values[ds.energy_time.values > 0.6]  # after the force
    if not np.all(np.isfinite(E)):
        return np.nan, np.nan
    return float(np.max(E - np.minimum.accumulate(E)) / E.max()), float(E[-1] / E.max())


def _hard_case(solver: str, case: str, mode: str):
    """(completed without blow-up, metric, what the metric is) for one hard case."""
    module, cfg = _config(solver)
    solve = module.solve
    dim = RUNS[solver][2]
    flat = dim == 2
    if case == "long_run_energy_drift":
        steps = (LONG if flat else LONG_3D)[mode]
        drift = long_run_drift(module, cfg, steps, dim)
        if not np.isfinite(drift):
            return False, np.nan, "blew up"
        return True, drift, f"(E_end - E_start)/E_start over {steps} steps"
    if case == "absorbing_box_energy":
        steps = (ABSORBING_STEPS if flat else ABSORBING_STEPS_3D)[mode]
        rise, final = absorbing_box_energy(module, cfg, steps, dim)
        if not np.isfinite(rise):
            return False, np.nan, "blew up"
        return True, rise, (f"largest rise of the energy inside over an earlier value, over its peak, in {steps} "
                            f"steps of a 0.4 m box with {'four absorbing edges' if flat else 'six absorbing faces'} "
                            f"(final / peak {final:.1e})")
    if case == "drive_amplitude_l0":
        s = _body(load_scene("uenishi2009", {"boundaries.left.wavelet.amplitude": 0.01}), dim, Lx=0.5)
        try:
            ds = solve(s, cfg)
        except SolverDiverged:
            return False, np.nan, "blew up"
        if not flat:  # the FDM's curl traces are 2D only: in 3D both rows give the displacement
            return True, float(np.abs(ds.trace_ux).max()), "max |ux| [m] on the receiver line (drive amplitude = l0)"
        rot = ds.trace_rotation if "trace_rotation" in ds else ds.trace_curl
        return True, float(np.abs(rot).max()), "max |rotation| [rad] on the receiver lines (drive amplitude = l0)"
    s = load_scene("uenishi2009")
    s = replace(s, receivers=Receivers(), output=Output(energy=True, energy_interval=0.02))
    unit = "J/m" if flat else "J"
    if case == "interface_10x_stiffer":
        s = _body(replace(s, layers=(Layer("z", 0.0, 0.09, replace(s.material, E=10 * s.material.E)),)), dim, Lx=0.5)
        what = f"max energy [{unit}] with the lower half 10x stiffer"
    else:
        s = _body(replace(s, geometry=replace(s.geometry, Lz=0.02)), dim, Lx=0.5)
        what = f"max energy [{unit}] of the paper drive in a 0.02 m (3-particle) plate"
    try:
        ds = solve(s, cfg)
    except SolverDiverged:
        return False, np.nan, "blew up"
    except (ConfigError, SceneError):  # a case the scheme or solver does not model (layers for lsmps, in 3D)
        return NOT_MODELLED, np.nan, what
    E = (ds.kinetic_energy + ds.strain_energy).values
    return bool(np.all(np.isfinite(E))), float(E.max()), what


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    nus, facs, steps = NUS[mode], FACTORS[mode], STEPS[mode]
    solvers = tuple(RUNS)
    # every probe is independent: the map of growth rates and the bisections run as one sweep
    grid = [(sv, nu, f, steps) for sv in solvers for nu in nus for f in facs]
    growth = np.array(map_calls(_growth, grid, scheduler)).reshape(len(solvers), len(nus), len(facs))
    # each limit bisected from the map's own bracket: no probe repeats what the map ran; none where
    # the scheme refuses the Poisson's ratio (a map row of NaN)
    modelled = ~np.isnan(growth).all(axis=2)
    probes = [(sv, nu, steps, RESOLUTION[mode], *map_bracket(facs, growth[i, k]))
              for i, sv in enumerate(solvers) for k, nu in enumerate(nus) if modelled[i, k]]
    limit = np.full((len(solvers), len(nus)), np.nan)
    limit[modelled] = map_calls(measured_limit, probes, scheduler)
    ds = xr.Dataset({"growth": (("solver", "nu", "dt_factor"), growth,
                                {"units": "1", "long_name": "log10 growth of max|v| over the second half of the run",
                                 "method": CRITERION}),
                     "measured_limit": (("solver", "nu"), limit,
                                        {"units": "1", "long_name": "measured stable dt / documented stable_dt",
                                         "method": "bisection of the growth map's bracket (the smallest unstable dt factor "
                                                   f"and the largest stable one below it) to a width of {RESOLUTION[mode]:.4f}, "
                                                   f"{steps} steps each"})},
                    coords={"solver": list(solvers), "nu": nus, "dt_factor": facs})
    ds["stable"] = xr.where(ds.growth.isnull(), NOT_MODELLED, ds.growth <= GROWTH_LIMIT).astype("int8")
    ds.stable.attrs.update(units="1", long_name=f"1: stable by the criterion, 0: unstable, {NOT_MODELLED}: the scheme "
                           "refuses this Poisson's ratio (lsmps: mps.modes.corner_mode_zeta)", method=CRITERION)
    ds["unstable_below_limit"] = ((ds.stable == 0) & (ds.dt_factor < 1.0)).any("dt_factor").astype("int8")
    ds.unstable_below_limit.attrs.update(units="1", long_name="1: some dt below the documented limit is unstable")
    cases = map_calls(_hard_case, [(sv, case, mode) for sv in solvers for case in CASES], scheduler)
    done = np.array([c[0] for c in cases], "int8").reshape(len(solvers), len(CASES))
    metric = np.array([c[1] for c in cases], float).reshape(len(solvers), len(CASES))
    first_of_dim = {RUNS[sv][2]: k for k, sv in reversed(list(enumerate(solvers)))}  # each dimension's first row
    what = [" / ".join(f"{dim}D: {cases[k * len(CASES) + c][2]}" for dim, k in sorted(first_of_dim.items()))
            for c in range(len(CASES))]
    ds["case_completed"] = (("solver", "case"), done, {"units": "1", "long_name": "1: the hard case ran to its end, "
                                                       f"0: it blew up, {NOT_MODELLED}: the scheme does not model it"})
    ds["case_metric"] = (("solver", "case"), metric, {"units": "1", "long_name": "the hard case's own measure (see method)"})
    ds = ds.assign_coords(case=list(CASES))
    ds.case_metric.attrs["method"] = " | ".join(f"{c}: {w}" for c, w in zip(CASES, what))
    ds.attrs["not_run"] = "none"
    ds.attrs["mode"] = mode
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    cols = min(3, len(ds.solver))
    rows = -(-len(ds.solver) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.8 * rows), squeeze=False)
    for ax in axes.flat[len(ds.solver):]:
        ax.set_visible(False)
    for ax, solver in zip(axes.flat, ds.solver.values):
        g = ds.growth.sel(solver=solver).values
        shown = np.ma.masked_invalid(np.where(np.isinf(g), 3, np.clip(g, -1, 3)))  # refused cells blank
        im = ax.imshow(shown, origin="lower", aspect="auto", cmap="magma", vmin=-1, vmax=3,
                       extent=[-0.5, len(ds.dt_factor) - 0.5, -0.5, len(ds.nu) - 0.5])
        ax.set_xticks(range(len(ds.dt_factor)), [f"{f:g}" for f in ds.dt_factor.values])
        refused = (ds.stable.sel(solver=solver) == NOT_MODELLED).all("dt_factor").values
        ax.set_yticks(range(len(ds.nu)), [f"{n:g}\n(refused)" if r else f"{n:g}\n(limit {m:.3f})" for n, m, r in
                                          zip(ds.nu.values, ds.measured_limit.sel(solver=solver).values, refused)], fontsize=7)
        for i in range(len(ds.nu)):
            for j in range(len(ds.dt_factor)):
                mark = {1: "ok", 0: "X", NOT_MODELLED: "-"}[int(ds.stable.sel(solver=solver)[i, j])]
                ax.text(j, i, mark, ha="center", va="center", color="c" if mark != "-" else "k")
        ax.set_title(f"{solver}: log10 growth over the second half (X: > {GROWTH_LIMIT:g}, -: refused)", fontsize=9)
        ax.set_xlabel("dt / documented limit")
        ax.set_ylabel("nu (measured limit / documented)")
        fig.colorbar(im, ax=ax, label="log10 growth (clipped to [-1, 3])")
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    for sv in ds.solver.values:
        lim = ds.measured_limit.sel(solver=sv).values
        refused = (ds.stable.sel(solver=sv) == NOT_MODELLED).all("dt_factor").values
        findings.append(f"Stability ({sv}): measured limit / documented limit "
                        + ", ".join(f"refused at nu = {nu:g}" if r else f"{x:.3f} at nu = {nu:g}"
                                    for x, nu, r in zip(lim, ds.nu.values, refused))
                        + f" ({ds.measured_limit.attrs.get('method', '')}); runs unstable below the documented limit: "
                        + (", ".join(f"nu = {nu:g}" for nu in ds.nu.values[ds.unstable_below_limit.sel(solver=sv).values == 1])
                           or "none")
                        + ".")
    completed = {1: "yes", 0: "NO", -1: "not modelled by this scheme"}
    rows = [[sv, c, completed[int(ds.case_completed.sel(solver=sv, case=c))], float(ds.case_metric.sel(solver=sv, case=c))]
            for sv in ds.solver.values for c in ds.case.values]
    limits = [[sv, nu, float(ds.measured_limit.sel(solver=sv, nu=nu))] for sv in ds.solver.values for nu in ds.nu.values]
    lims = ds.measured_limit.values
    caption = (f"Growth of seeded noise against the time step over the documented limit: the measured limits are "
               f"{np.nanmin(lims):.3f}-{np.nanmax(lims):.3f} of the documented ones (bisection resolution in the table's method).")
    sections.append(dict(id="stability", title="Stability map, measured limits and hard cases",
                         text=ds.stable.attrs.get("method", "") + ". " + ds.case_metric.attrs.get("method", "")
                         + ("" if ds.attrs.get("not_run", "none") == "none" else ". Not run: " + ds.attrs["not_run"]),
                         tables=[table(["solver", "nu", "measured limit / documented"], limits),
                                 table(["solver", "case", "completed", "metric"], rows)],
                         images=figures_of(studies / "stability", {"plot": caption})))

