"""`mpsfdm verify SCENE`: how large each solver's error is on a scene, how it shrinks, and what an
accuracy costs, from a resolution ladder of each method (grid-convergence estimates, compare.gci).

The ladder: spacings h0, h0/r, h0/r^2 ... with h0 the largest spacing that divides every length of
the body and gives at least the first requested number of points per shortest wavelength
(Scene.shortest_wavelength); every method runs every level at one Courant number, with its time
step trimmed so that the snapshot times fall on steps at every level (a snapshot half a step off
its time would cost the estimate an order), and an FDM absorbing layer of constant thickness.
The runs are a cached, resumable sweep (studies.sweep).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numba as nb
import numpy as np
import xarray as xr

from compare import guided_wave_speeds, head_wave_picks, strains
from compare.exact import exact_snapshots, exact_traces
from compare.gci import SAFETY_FACTOR, ladder_estimate, target_estimate
from compare.norms import common_points
from mpsfdm.shared.lattice import node_counts
from mpsfdm.shared.timeloop import MEMORY_SHARE, available_memory
from scene import ConfigError, InputError, Scene, load_scene, make_config, scene_from_json
from studies.common import S0_FREQUENCIES, SOLVERS, open_result
from studies.sweep import Job, run_jobs

METHODS = {  # name: (solver, config, label)
    "fdm:o2": ("fdm", {"order": 2}, "FDM o2"),
    "fdm:o4": ("fdm", {"order": 4, "courant": 0.4}, "FDM o4"),
    "mps:paper": ("mps", {"scheme": "paper"}, "MPS paper"),
    "mps:corrected": ("mps", {"scheme": "corrected"}, "MPS corrected"),
    "mps:tlsph": ("mps", {"scheme": "tlsph"}, "MPS tlsph"),
    "mps:lsmps": ("mps", {"scheme": "lsmps"}, "MPS lsmps"),
}
# the order of each method's interior operator on a smooth field (the particle schemes': a regular
# lattice's); an observed order far above it is chance, not convergence (compare.gci)
FORMAL_ORDER = {"fdm:o2": 2, "fdm:o4": 4, "mps:paper": 2, "mps:corrected": 2, "mps:tlsph": 2, "mps:lsmps": 2}
DEFAULT_METHODS = ("fdm:o2", "fdm:o4", "mps:paper", "mps:lsmps")
DEFAULT_PPW = (10.0, 20.0, 40.0)
DEFAULT_TARGET = 0.03
DEFAULT_BUDGET_S = 300.0          # CPU seconds: a few minutes on a laptop-class core
FDM_PML_CELLS = 20                # the FDM's CPML at the coarsest level; it keeps its thickness in metres
CALIBRATION_CPU_S = 0.2           # thread CPU time of the timed stretch that sizes each method's cost


@dataclass(frozen=True)
class Ladder:
    scene: str
    spacings: tuple[float, ...]
    ratio: int
    wavelength: float

    @property
    def ppw(self) -> tuple[float, ...]:
        return tuple(self.wavelength / h for h in self.spacings)


def common_divisor(lengths: list[float]) -> float:
    """The largest spacing g [m] of which every length is a whole multiple (lengths read as
    fractions with denominators up to 10^6)."""
    fr = [Fraction(L).limit_denominator(10**6) for L in lengths]
    den = math.lcm(*(f.denominator for f in fr))
    return math.gcd(*(int(f * den) for f in fr)) / den


def make_ladder(scene_name: str, scene: Scene, ppw: list[float]) -> Ladder:
    """The spacings for `ppw` points per shortest wavelength (coarse to fine, constant whole
    refinement ratio), refusing a ladder that cannot give three levels."""
    if len(ppw) < 3:
        raise ConfigError("--ppw", f"{len(ppw)} level{'s' * (len(ppw) != 1)} given; the estimates need at least three",
                          "give three or more, e.g. --ppw 10,20,40")
    if not all(math.isfinite(p) and p > 0 for p in ppw):
        raise ConfigError("--ppw", f"{ppw} holds a value that is not a positive number", "give e.g. --ppw 10,20,40")
    ratios = [b / a for a, b in zip(ppw, ppw[1:])]
    r = round(ratios[0])
    if r < 2 or any(abs(q - r) > 1e-6 * r for q in ratios):
        raise ConfigError("--ppw", f"the levels {ppw} do not refine by one whole ratio (2, 3, ...)",
                          "give e.g. --ppw 10,20,40: each spacing must divide the body, so the ratio is whole")
    lam = scene.shortest_wavelength()
    g = scene.geometry
    unit = common_divisor([L for L in (g.Lx, g.Lz, g.Ly) if L is not None])
    h0 = unit / math.ceil(unit / (lam / ppw[0]) - 1e-9)
    return Ladder(scene_name, tuple(h0 / r ** k for k in range(len(ppw))), r, lam)


def snapped_dt(scene: Scene, dt: float) -> float:
    """The largest dt' <= dt on which every snapshot time falls on a step (to 1e-6 of a step), or
    dt when no such dt' within a factor of four exists."""
    times = [t for t in scene.output.snapshot_times if t > 0]
    if not times:
        return dt
    t_ref = max(times)
    n0 = math.ceil(t_ref / dt - 1e-9)
    for n in range(n0, 4 * n0 + 1):
        if all(abs(t * n / t_ref - round(t * n / t_ref)) < 1e-6 for t in times):
            return t_ref / n
    return dt


def level_config(method: str, scene: Scene, h: float, level: int, ladder: Ladder) -> dict:
    solver, base, _ = METHODS[method]
    cfg = {**base, "spacing": h}
    courant = cfg.get("courant", 0.5)
    cfg["dt"] = snapped_dt(scene, courant * h / scene.fastest_cp())
    if solver == "fdm" and any(b.kind == "absorbing" for _, b in scene.edges()):
        cfg["pml_width"] = FDM_PML_CELLS * ladder.ratio ** level
    return cfg


def body_nodes(scene: Scene, h: float) -> int:
    return math.prod(node_counts(scene, h).values())


def calibrate(method: str, scene: Scene, cfg: dict) -> float:
    """CPU seconds per node step of a method on one thread, from a timed stretch of its coarsest
    run (warm kernels, at least CALIBRATION_CPU_S of thread CPU time)."""
    module = SOLVERS[METHODS[method][0]]
    run = module.make_run(scene, make_config("", module.Config, cfg))
    threads = nb.get_num_threads()
    nb.set_num_threads(1)
    try:
        run.warm_up()
        steps, cpu, k = 0, 0.0, 4
        while cpu < CALIBRATION_CPU_S and steps < 10_000:
            t0 = time.thread_time()
            run.advance(k)
            cpu += time.thread_time() - t0
            steps += k
            k *= 2
    finally:
        nb.set_num_threads(threads)
    return cpu / steps / body_nodes(scene, cfg["spacing"])


@dataclass
class Plan:
    ladder: Ladder
    methods: list[str]
    jobs: dict[tuple[str, int], Job]
    skipped: dict[str, str]
    cpu_estimate: dict[tuple[str, int], float]
    memory: dict[tuple[str, int], float]


def plan(scene_name: str, scene: Scene, methods: list[str], ppw: list[float], overrides: dict) -> Plan:
    """The ladder's jobs, each method's cost estimate and memory; a method that cannot run the
    scene (a scheme without cracks, a 2D-only scheme in 3D) is skipped with its reason."""
    ladder = make_ladder(scene_name, scene, ppw)
    jobs, skipped, cpu, mem = {}, {}, {}, {}
    for m in methods:
        solver = METHODS[m][0]
        module = SOLVERS[solver]
        cfgs = [level_config(m, scene, h, k, ladder) for k, h in enumerate(ladder.spacings)]
        try:
            for k, cfg in enumerate(cfgs):
                need, steps = module.work_estimate(scene, make_config("", module.Config, cfg))
                mem[(m, k)] = need
            rate = calibrate(m, scene, cfgs[0])
        except InputError as err:
            skipped[m] = str(err)
            continue
        for k, (h, cfg) in enumerate(zip(ladder.spacings, cfgs)):
            steps = math.ceil(scene.duration / cfg["dt"])
            cpu[(m, k)] = rate * body_nodes(scene, h) * steps
            jobs[(m, k)] = Job(solver, scene_name, cfg, overrides)
    for key in [k for k in mem if k[0] in skipped]:
        del mem[key]
    return Plan(ladder, [m for m in methods if m not in skipped], jobs, skipped, cpu, mem)


def check_plan(p: Plan, budget: float, workers: int) -> None:
    """Refuse a ladder whose estimated CPU time exceeds `budget` or whose largest runs, one per
    worker at once, cannot fit in memory."""
    if not p.jobs:
        raise ConfigError("--methods", "no method can run this scene: " + "; ".join(f"{m}: {w}" for m, w in p.skipped.items()),
                          "choose methods that model the scene")
    total = sum(p.cpu_estimate.values())
    if total > budget:
        raise ConfigError("--budget", f"the ladder needs about {total:.0f} s of CPU time on one thread, over the "
                          f"budget of {budget:.0f} s", f"give --budget {math.ceil(1.2 * total)} to run it, or fewer "
                          "--methods, or a coarser --ppw")
    peak = sum(sorted(p.memory.values(), reverse=True)[:workers])
    have = available_memory()
    if peak > MEMORY_SHARE * have:
        raise ConfigError("--ppw", f"the ladder's {workers} largest runs at once need about {peak / 2**30:.3g} GiB, the "
                          f"machine has {have / 2**30:.3g} GiB available", "give a coarser --ppw or fewer levels")


# --- what is measured on every level ------------------------------------------------------------

def _trace_values(levels: list[xr.Dataset]) -> list[np.ndarray]:
    """Every receiver's displacement traces on the coarsest level's sample times."""
    t = levels[0].trace_time.values
    comps = [c for c in ("trace_ux", "trace_uz", "trace_uy") if c in levels[0]]
    return [np.concatenate([np.array([np.interp(t, ds.trace_time.values, tr) for tr in ds[c].values]) for c in comps]).ravel()
            for ds in levels]


def _trace_exact(levels: list[xr.Dataset]) -> np.ndarray | None:
    ex = exact_traces(levels[0])
    return None if ex is None or "trace_uy" in levels[0] else ex


def _snapshot_values(levels: list[xr.Dataset]) -> list[np.ndarray]:
    """ux, uz (uy) of every snapshot on the coarsest level's nodes."""
    comps = [c for c in ("ux", "uz", "uy") if c in levels[0]]
    return [np.concatenate([common_points(levels[0], ds, c)[1].values.ravel() for c in comps]) for ds in levels]


def _snapshot_exact(levels: list[xr.Dataset]) -> np.ndarray | None:
    ex = exact_snapshots(levels[0])
    return None if ex is None else np.concatenate([ex["ux"].ravel(), ex["uz"].ravel()])


def _face_strain(levels: list[xr.Dataset]) -> list[np.ndarray]:
    """exx, ezz, exz (compare.strains) on the free top and bottom faces at every snapshot, on the
    coarsest level's nodes."""
    sc = load_scene_of(levels[0])
    faces = [z for name, z in (("top", levels[0].z.values[-1]), ("bottom", levels[0].z.values[0]))
             if getattr(sc.boundaries, name).kind == "free"]
    out = []
    for ds in levels:
        s = strains(ds).sel(time=levels[0].time.values, method="nearest")
        out.append(np.concatenate([s[c].sel(z=faces, method="nearest").interp(x=levels[0].x.values).values.ravel()
                                   for c in ("exx", "ezz", "exz")]))
    return out


def _s0_speed(levels: list[xr.Dataset]) -> list[np.ndarray]:
    sc = load_scene_of(levels[0])
    return [guided_wave_speeds(ds, "middle", S0_FREQUENCIES, sc.geometry.Lz).phase_velocity.values for ds in levels]


def _s0_exact(levels: list[xr.Dataset]) -> np.ndarray:
    sc = load_scene_of(levels[0])
    return guided_wave_speeds(levels[0], "middle", S0_FREQUENCIES, sc.geometry.Lz).s0_phase_velocity.values


def _head_picks(levels: list[xr.Dataset]) -> list[np.ndarray]:
    return [head_wave_picks(ds, "top_1").pick.values for ds in levels]


def load_scene_of(ds: xr.Dataset) -> Scene:
    return scene_from_json(ds.attrs["scene"])


def _lines(sc: Scene) -> set[str]:
    return {ln.name for ln in sc.receivers.lines}


def _has_free_face(sc: Scene) -> bool:
    return sc.dim == 2 and bool(sc.output.snapshot_times) and "uz" in sc.output.fields and any(
        getattr(sc.boundaries, f).kind == "free" for f in ("top", "bottom"))


@dataclass(frozen=True)
class Quantity:
    name: str
    long_name: str
    applies: object      # Scene -> bool
    values: object       # [level Dataset] -> [array per level, on shared points]
    exact: object        # [level Dataset] -> array | None


QUANTITIES = (
    Quantity("traces", "every receiver's displacement traces", lambda sc: bool(sc.receivers.coordinates()),
             _trace_values, _trace_exact),
    Quantity("snapshots", "the displacement snapshots on the coarsest nodes",
             lambda sc: bool(sc.output.snapshot_times) and "ux" in sc.output.fields, _snapshot_values, _snapshot_exact),
    Quantity("face_strain", "the strain on the free faces in the snapshots", _has_free_face, _face_strain,
             lambda levels: None),
    Quantity("s0_speed", f"the S0 phase velocity at {', '.join(f'{f:g}' for f in S0_FREQUENCIES)} Hz on line 'middle'",
             lambda sc: sc.dim == 2 and "middle" in _lines(sc) and sc.boundaries.left.kind == "driven",
             _s0_speed, _s0_exact),
    Quantity("head_wave_picks", "the head-wave picks on line 'top_1' (compare.head_wave_picks)",
             lambda sc: sc.dim == 2 and "top_1" in _lines(sc) and sc.boundaries.left.kind == "driven",
             _head_picks, lambda levels: None),
)


def quantities_for(scene: Scene) -> list[Quantity]:
    out = [q for q in QUANTITIES if q.applies(scene)]
    if not any(q.name in ("traces", "snapshots") for q in out):
        raise ConfigError("scene", "the scene records neither receiver traces nor snapshots: nothing to verify",
                          "add receivers or output.snapshot_times to the scene")
    return out


# --- the estimates --------------------------------------------------------------------------------

def assess(p: Plan, files: dict[Job, Path], quantities: list[Quantity], target: float, dim: int) -> xr.Dataset:
    """The result: per method and quantity the ladder's estimates (compare.gci), each level's
    estimated and (with an exact solution) true error, the cost of the target error and its ratio
    to the cheapest FDM's."""
    lad, methods = p.ladder, p.methods
    nl, nm, nq = len(lad.spacings), len(methods), len(quantities)
    shape = (nm, nq)
    arr = lambda *s, fill=np.nan: np.full(s, fill)
    est, true = arr(nm, nq, nl), arr(nm, nq, nl)
    cpu = arr(nm, nl)
    order, gci, gci23, ratio = arr(*shape), arr(*shape), arr(*shape), arr(*shape)
    asym, bracket, extrap = np.zeros(shape, "int8"), np.full(shape, -1, "int8"), np.zeros(shape, "int8")
    h_t, cpu_t = arr(*shape), arr(*shape)
    conv, reason = np.full(shape, "", object), np.full(shape, "", object)
    for i, m in enumerate(methods):
        levels = []
        for k in range(nl):
            f = files.get(p.jobs[(m, k)])
            levels.append(open_result(f) if f is not None else None)
        if any(ds is None for ds in levels):
            conv[i, :], reason[i, :] = "failed", "a run of the ladder failed (see the messages above)"
            continue
        cpu[i] = [float(ds.attrs["cpu_time_s"]) for ds in levels]
        for j, q in enumerate(quantities):
            try:
                values = q.values(levels)
            except Exception as err:  # a measure that cannot be taken on this run (too few samples, no arrival)
                conv[i, j], reason[i, j] = "not measured", f"{type(err).__name__}: {err}"
                continue
            e = ladder_estimate(values, lad.ratio, formal_order=FORMAL_ORDER[m])
            order[i, j], gci[i, j], gci23[i, j], ratio[i, j] = e.order, e.gci_fine, e.gci_coarse, e.gci_ratio
            est[i, j], conv[i, j], asym[i, j], reason[i, j] = e.level_error, e.convergence, e.asymptotic, e.reason
            exact = q.exact(levels)
            if exact is not None:
                ref = np.asarray(exact, float).ravel()
                true[i, j] = [np.linalg.norm(v - ref) / np.linalg.norm(ref) for v in values]
                bracket[i, j] = int(np.isfinite(e.gci_fine) and true[i, j, -1] <= e.gci_fine)
            if e.asymptotic:
                t = target_estimate(np.array(lad.spacings), e.level_error, cpu[i], e.order, target, dim)
                if t is not None:
                    h_t[i, j], cpu_t[i, j], extrap[i, j] = t.spacing, t.cpu_s, t.extrapolated
    fdm = [i for i, m in enumerate(methods) if METHODS[m][0] == "fdm"]
    best_fdm = np.nanmin(cpu_t[fdm], axis=0) if fdm and np.isfinite(cpu_t[fdm]).any() else np.full(nq, np.nan)
    dims3, dims2 = ("scheme", "quantity", "level"), ("scheme", "quantity")
    ds = xr.Dataset(
        {"spacing": ("level", np.array(lad.spacings)), "points_per_wavelength": ("level", np.array(lad.ppw)),
         "cpu_time_s": (("scheme", "level"), cpu),
         "estimated_error": (dims3, est), "true_error": (dims3, true),
         "observed_order": (dims2, order), "gci_fine": (dims2, gci), "gci_coarse": (dims2, gci23),
         "gci_ratio": (dims2, ratio), "asymptotic": (dims2, asym), "bracketed": (dims2, bracket),
         "convergence": (dims2, conv.astype(str)), "reason": (dims2, reason.astype(str)),
         "target_spacing": (dims2, h_t), "target_points_per_wavelength": (dims2, lad.wavelength / h_t),
         "target_cpu_s": (dims2, cpu_t), "target_extrapolated": (dims2, extrap),
         "cost_ratio_to_fdm": (dims2, cpu_t / best_fdm[None, :])},
        coords={"scheme": [METHODS[m][2] for m in methods], "quantity": [q.name for q in quantities],
                "level": np.arange(nl), "solver": ("scheme", [METHODS[m][0] for m in methods])})
    return describe_result(ds, p, quantities, target)


ATTRS = {
    "spacing": ("m", "grid or particle spacing of the level"),
    "points_per_wavelength": ("1", "points per the scene's shortest wavelength"),
    "cpu_time_s": ("s", "time loop thread CPU time on one numba thread"),
    "estimated_error": ("1", "estimated relative error ||f_k - f_Richardson|| / ||f_Richardson||"),
    "true_error": ("1", "relative error against the exact solution"),
    "observed_order": ("1", "observed order of convergence of the three finest levels"),
    "gci_fine": ("1", f"grid convergence index of the finest level (Fs = {SAFETY_FACTOR})"),
    "gci_coarse": ("1", "grid convergence index of the next-coarser level"),
    "gci_ratio": ("1", "GCI_23 / (r^p GCI_12), 1 in the asymptotic range"),
    "asymptotic": ("1", "1: the ladder is in the asymptotic range"),
    "bracketed": ("1", "1: the finest level's true error lies within its GCI; 0: outside; -1: no exact solution"),
    "convergence": (None, "convergence type of the three finest levels"),
    "reason": (None, "why the ladder is not in the asymptotic range"),
    "target_spacing": ("m", "spacing for the target error"),
    "target_points_per_wavelength": ("1", "points per shortest wavelength for the target error"),
    "target_cpu_s": ("s", "one-thread CPU time for the target error"),
    "target_extrapolated": ("1", "1: extrapolated beyond the finest level with the observed order"),
    "cost_ratio_to_fdm": ("1", "target CPU time over the cheapest FDM's"),
    "scheme": (None, "solver and scheme"), "quantity": (None, "measured quantity"), "level": ("1", "ladder level, coarse to fine"),
    "solver": (None, "solver"),
}


def describe_result(ds: xr.Dataset, p: Plan, quantities: list[Quantity], target: float) -> xr.Dataset:
    for name, (units, long_name) in ATTRS.items():
        ds[name].attrs["long_name"] = long_name
        if units is not None:
            ds[name].attrs["units"] = units
    ds.attrs.update(scene=p.ladder.scene, refinement_ratio=p.ladder.ratio, shortest_wavelength_m=p.ladder.wavelength,
                    target_error=target, safety_factor=SAFETY_FACTOR,
                    quantities="; ".join(f"{q.name}: {q.long_name}" for q in quantities),
                    skipped="; ".join(f"{METHODS[m][2]}: {why}" for m, why in p.skipped.items()) or "none")
    return ds


def run_verify(scene_name: str, methods: list[str], ppw: list[float], target: float, budget: float, out: Path,
               overrides: dict, scheduler: str | None, say) -> xr.Dataset:
    """Plan, check, run and assess a verify ladder (`say` prints progress lines)."""
    scene = load_scene(scene_name, overrides)
    quantities = quantities_for(scene)
    say(f"verify {scene.name}: shortest wavelength {scene.shortest_wavelength():.4g} m; timing each method's coarsest level ...")
    p = plan(scene_name, scene, methods, ppw, overrides)
    for m, why in p.skipped.items():
        say(f"  skipped {METHODS[m][2]}: {why}")
    lad = p.ladder
    say("  ladder: " + ", ".join(f"h = {h:.4g} m ({q:.1f} points per wavelength)" for h, q in zip(lad.spacings, lad.ppw)))
    say(f"  {len(p.jobs)} runs, memory {sum(p.memory.values()) / 2**20:.0f} MiB in all (largest run "
        f"{max(p.memory.values()) / 2**20:.0f} MiB), about {sum(p.cpu_estimate.values()):.0f} s of one-thread CPU time "
        "(from a timed stretch of each method's coarsest level)")
    check_plan(p, budget, os.cpu_count() or 1)
    files = run_jobs(out, list(p.jobs.values()), scheduler)
    return assess(p, files, quantities, target, scene.dim)
