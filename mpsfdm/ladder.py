"""The ladder of `mpsfdm verify`: the spacings a scene allows for the requested points per
wavelength, each level's solver settings (one Courant number, the time step trimmed so that the
snapshot times fall on steps, an FDM absorbing layer of constant thickness), and the plan: the
jobs, each method's cost estimate from a timed stretch of its coarsest level, the memory, and
the budget and memory checks made before any run."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction

from mpsfdm.shared.jit import numba_threads
from mpsfdm.shared.lattice import node_counts
from mpsfdm.shared.timeloop import MEMORY_SHARE, available_memory
from scene import ConfigError, InputError, Scene, make_config
from studies.common import SOLVERS
from studies.sweep import Job

METHODS = {  # name: (solver, config, label)
    "fdm:o2": ("fdm", {"order": 2}, "FDM o2"),
    "fdm:o4": ("fdm", {"order": 4, "courant": 0.4}, "FDM o4"),
    "mps:paper": ("mps", {"scheme": "paper"}, "MPS paper"),
    "mps:corrected": ("mps", {"scheme": "corrected"}, "MPS corrected"),
    "mps:tlsph": ("mps", {"scheme": "tlsph"}, "MPS tlsph"),
    "mps:lsmps": ("mps", {"scheme": "lsmps"}, "MPS lsmps"),
}
DEFAULT_METHODS = ("fdm:o2", "fdm:o4", "mps:paper", "mps:lsmps")
DEFAULT_PPW = (10.0, 20.0, 40.0)
SNAP_SLACK = 4.0  # a ladder's dt may shrink up to this factor to land on every snapshot time (Scene.snapped_step)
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


def make_ladder(scene_name: str, scene: Scene, ppw: list[float], levels: int | None = None) -> Ladder:
    """The spacings for `ppw` points per shortest wavelength (coarse to fine, constant whole
    refinement ratio), refusing a ladder that cannot give three levels; with `levels` more than
    len(ppw), the ladder goes on refining by the same ratio."""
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
    return Ladder(scene_name, tuple(h0 / r ** k for k in range(max(levels or 0, len(ppw)))), r, lam)


def level_config(method: str, scene: Scene, h: float, level: int, ladder: Ladder) -> dict:
    solver, base, _ = METHODS[method]
    cfg = {**base, "spacing": h}
    courant = cfg.get("courant", 0.5)
    cfg["dt"] = scene.snapped_step(courant * h / scene.fastest_cp(), SNAP_SLACK)
    if solver == "fdm" and any(b.kind == "absorbing" for _, b in scene.edges()):
        cfg["pml_width"] = FDM_PML_CELLS * ladder.ratio ** level
    return cfg


def body_nodes(scene: Scene, h: float) -> int:
    return math.prod(node_counts(scene, h).values())


def calibrate(method: str, scene_name: str, scene: Scene, cfg: dict) -> float:
    """CPU seconds per node step of a method on one thread, from a timed stretch of its coarsest
    run (warm kernels, at least CALIBRATION_CPU_S of thread CPU time)."""
    module = SOLVERS[METHODS[method][0]]
    run = module.make_run(scene, make_config(scene_name, module.Config, cfg))
    with numba_threads(1):
        run.warm_up()
        steps, cpu, k = 0, 0.0, 4
        while cpu < CALIBRATION_CPU_S and steps < 10_000:
            t0 = time.thread_time()
            run.advance(k)
            cpu += time.thread_time() - t0
            steps += k
            k *= 2
    return cpu / steps / body_nodes(scene, cfg["spacing"])


@dataclass
class Plan:
    ladder: Ladder
    methods: list[str]
    jobs: dict[tuple[str, int], Job]
    skipped: dict[str, str]
    cpu_estimate: dict[tuple[str, int], float]
    memory: dict[tuple[str, int], float]
    note: str = ""   # why the ladder has the levels it has (a fourth level dropped for the budget)

    def trimmed(self, levels: int) -> Plan:
        """The same plan with its first `levels` levels."""
        keep = lambda d: {key: v for key, v in d.items() if key[1] < levels}
        lad = self.ladder
        return Plan(Ladder(lad.scene, lad.spacings[:levels], lad.ratio, lad.wavelength), self.methods,
                    keep(self.jobs), self.skipped, keep(self.cpu_estimate), keep(self.memory), self.note)


def memory_peak(memory: dict[tuple[str, int], float], levels: int, workers: int) -> float:
    """Bytes of the `workers` largest runs among the first `levels` levels (run at once)."""
    return sum(sorted((v for (_, k), v in memory.items() if k < levels), reverse=True)[:workers])


def plan(scene_name: str, scene: Scene, methods: list[str], ppw: list[float], overrides: dict,
         levels: int | None = None, budget: float = DEFAULT_BUDGET_S, workers: int = 1) -> Plan:
    """The ladder's jobs, each method's cost estimate and memory; a method that cannot run the
    scene (a scheme without cracks, a 2D-only scheme in 3D) is skipped with its reason.

    `levels`: None takes len(ppw) + 1 levels where the memory and the budget allow the extra one
    (a fourth level tests whether the order holds from one triplet to the next), else len(ppw);
    a number asks for that many, refused (naming --levels) where they do not fit. The memory is
    checked from the sizes alone, before any level is timed; the CPU estimate comes from a timed
    stretch of each method's coarsest level."""
    base = len(ppw)
    if levels is not None and levels < max(3, base):
        raise ConfigError("--levels", f"{levels} level{'s' * (levels != 1)} asked for, but "
                          + ("the estimates need at least three" if levels < 3 else f"--ppw gives {base}"),
                          f"give --levels {max(3, base)} or more")
    wanted = levels if levels is not None else base + 1
    ladder = make_ladder(scene_name, scene, ppw, wanted)
    cfgs, work, skipped = {}, {}, {}
    for m in methods:
        module = SOLVERS[METHODS[m][0]]
        cfgs[m] = [level_config(m, scene, h, k, ladder) for k, h in enumerate(ladder.spacings)]
        try:
            work[m] = [module.work_estimate(scene, make_config(scene_name, module.Config, cfg)) for cfg in cfgs[m]]
        except InputError as err:
            skipped[m] = str(err)
    runnable = [m for m in methods if m not in skipped]
    if not runnable:
        raise ConfigError("--methods", "no method can run this scene: " + "; ".join(f"{m}: {w}" for m, w in skipped.items()),
                          "choose methods that model the scene")
    mem = {(m, k): work[m][k][0] for m in runnable for k in range(wanted)}
    have = MEMORY_SHARE * available_memory()
    fits = max([n for n in range(base, wanted + 1) if memory_peak(mem, n, workers) <= have], default=0)
    if fits < (levels or base):
        n = levels or base
        raise ConfigError("--levels" if n > base else "--ppw",
                          f"the ladder's {workers} largest runs at once need about {memory_peak(mem, n, workers) / 2**30:.3g} GiB, "
                          f"the machine has {available_memory() / 2**30:.3g} GiB available",
                          "give fewer --levels" if n > base else "give a coarser --ppw or fewer levels")
    cpu = {}
    for m in runnable:
        try:
            rate = calibrate(m, scene_name, scene, cfgs[m][0])
        except InputError as err:  # a scene the method cannot model, found when its run is built
            skipped[m] = str(err)
            continue
        for k, h in enumerate(ladder.spacings):
            cpu[(m, k)] = rate * body_nodes(scene, h) * work[m][k][1]
    runnable = [m for m in runnable if m not in skipped]
    if not runnable:
        raise ConfigError("--methods", "no method can run this scene: " + "; ".join(f"{m}: {w}" for m, w in skipped.items()),
                          "choose methods that model the scene")
    total = lambda n: sum(v for (_, k), v in cpu.items() if k < n)
    affordable = max([n for n in range(base, fits + 1) if total(n) <= budget], default=0)
    if affordable < (levels or base):
        n = levels or base
        raise ConfigError("--budget" if n == base else "--levels",
                          f"the ladder of {n} levels needs about {total(n):.0f} s of CPU time on one thread, over the "
                          f"budget of {budget:.3g} s", f"give --budget {math.ceil(1.2 * total(n))} to run it, or fewer "
                          + ("--levels" if n > base else "--methods, or a coarser --ppw"))
    jobs = {(m, k): Job(METHODS[m][0], scene_name, cfgs[m][k], overrides) for m in runnable for k in range(wanted)}
    note = ""
    if levels is None and affordable < wanted:
        why = "memory" if fits < wanted else f"budget ({total(wanted):.0f} s needed, --budget {budget:.3g} s)"
        note = (f"a level at {ladder.ppw[-1]:.1f} points per wavelength would test the order between triplets, "
                f"but does not fit the {why}: the asymptotic test reads three levels")
    return Plan(ladder, runnable, jobs, skipped, cpu, mem, note).trimmed(affordable)
