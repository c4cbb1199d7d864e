"""A corpus of scenes with exact solutions, generated from a seed rather than chosen: plane pulses
of several widths and materials between mirror walls (exact: the travelling pulse), and
Lamb's line load on free blocks at several Poisson's ratios, periods and load positions, with
receivers on and off the nodes (exact: compare.exact.lamb_line_load). Nothing here is tuned to a
solver: positions are drawn at random to four decimals, so they fall between the nodes of every
ladder level.

`lamb_case` sizes the block so that no edge reflection reaches a receiver before the run ends
(scene.presets.lamb_block_reflection_margin), and the run so that the Rayleigh pulse has passed
the farthest receiver."""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from mpsfdm.ladder import DEFAULT_METHODS
from mpsfdm.verify import run_verify
from scene import (
    Boundaries,
    Boundary,
    ConfigError,
    Geometry,
    Material,
    Output,
    PlaneWave,
    PointForce,
    Receivers,
    Scene,
    Wavelet,
    scene_toml,
)
from scene.presets import lamb_block_reflection_margin
from studies.common import ROOT, code_tag

UNIT = 0.05  # m: every block length is a multiple, so each ladder's coarsest spacing divides it


@dataclass(frozen=True)
class Case:
    name: str
    scene: Scene
    kind: str      # "lamb" or "plane"

    def write(self, folder) -> str:
        path = folder / f"{self.name}.toml"
        path.write_text(scene_toml(self.scene))
        return str(path)


def _up(length: float) -> float:
    return round(UNIT * math.ceil(length / UNIT - 1e-9), 6)


def lamb_case(name: str, nu: float, period: float, offset: float, distances: tuple[float, ...], depth: float) -> Case:
    """Lamb's line load (a Ricker of `period`, delay 1.5 periods) on a free block of the paper's
    E and rho, Poisson's ratio `nu`; surface receivers at `distances` [m] right of the load and a
    buried one `depth` below the middle one; the load at `offset` [m] beyond a round position."""
    mat = Material(rho=1000.0, E=1000.0, nu=nu)
    cp, cs = mat.cp(2), mat.cs()
    far = max(distances)
    duration = round(1.5 * period + far / (0.87 * cs) + 0.9 * period, 3)
    reach = cp * (duration - 0.3 * period)          # the P front's travel by the end of the run
    xs = round(_up(0.55 * reach) + offset, 4)
    xr = [round(xs + d, 4) for d in distances]
    load = PointForce(x=xs, z=0.0, wavelet=Wavelet("ricker", amplitude=1.0, period=period), fz=-1.0)
    # grow the block until no reflection arrives in time (the bottom and the right edge set it)
    Lz, Lx = _up(0.5 * reach), _up(xs + far + 0.5 * reach)
    while True:
        pts = [(x, Lz) for x in xr] + [(xr[len(xr) // 2], round(Lz - depth, 4))]
        sc = Scene(name=name, material=mat, geometry=Geometry(Lx=Lx, Lz=Lz), duration=duration,
                   forces=(replace(load, z=Lz),), receivers=Receivers(points=tuple(pts)))
        if lamb_block_reflection_margin(sc) > 0:
            return Case(name, sc, "lamb")
        Lz, Lx = round(Lz + UNIT, 6), round(Lx + 2 * UNIT, 6)


def plane_case(name: str, width: float, nu: float, x0: float, receivers: tuple[float, ...]) -> Case:
    """A Gaussian P pulse of `width` travelling in +x between mirror walls (symmetry top and
    bottom; free ends, which the pulse and its tail, below 1e-7 at x = 0, do not reach), recorded
    at `receivers` (x, on the mid line) and in a snapshot, until it is 3 widths from the right
    end. (An S pulse has no exact solution between these walls: a mirror wall holds uz = 0, a free
    one carries no shear; the scene's plane waves travel along +x only.)"""
    mat = Material(rho=1000.0, E=1000.0, nu=nu)
    c, component = mat.cp(2), "x"
    Lx, Lz = 2.0, 0.1
    duration = round((Lx - 3 * width - x0) / c, 4)
    sc = Scene(name=name, material=mat, geometry=Geometry(Lx=Lx, Lz=Lz), duration=duration,
               boundaries=Boundaries(left=Boundary("free"), right=Boundary("free"), bottom=Boundary("symmetry"),
                                     top=Boundary("symmetry")),
               plane_waves=(PlaneWave(x0=x0, width=width, amplitude=1e-4, component=component),),
               receivers=Receivers(points=tuple((x, 0.05) for x in receivers)),
               output=Output(snapshot_times=(duration,)))
    return Case(name, sc, "plane")


def corpus(seed: int, n_lamb: int, n_plane: int, compact: bool = False) -> list[Case]:
    """`n_lamb` Lamb cases and `n_plane` plane-pulse cases drawn from `seed`; `compact` draws the
    shortest period and the nearest receivers only (a block of about half the cost, for the suite)."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(n_lamb):
        nu = float(rng.choice([0.2, 0.25, 0.3, 0.35]))
        period = float(rng.choice([0.4] if compact else [0.4, 0.5, 0.6]))
        offset = round(float(rng.uniform(0.0, UNIT)), 4)
        near = round(float(rng.uniform(0.1, 0.13) if compact else rng.uniform(0.12, 0.18)), 4)
        distances = (near, round(near + float(rng.uniform(0.05, 0.08) if compact else rng.uniform(0.08, 0.14)), 4))
        cases.append(lamb_case(f"lamb_{seed}_{k}", nu, period, offset, distances, round(float(rng.uniform(0.1, 0.2)), 4)))
    for k in range(n_plane):
        width = float(rng.choice([0.06, 0.08, 0.12]))
        nu = float(rng.choice([0.2, 0.3, 0.4]))
        x0 = round(float(rng.uniform(0.5, 0.6)), 4)
        receivers = tuple(round(x0 + float(d), 4) for d in rng.uniform(0.3, 0.8, size=2))
        cases.append(plane_case(f"plane_{seed}_{k}", width, nu, x0, receivers))
    return cases


@dataclass(frozen=True)
class Pair:
    """One (case, method, quantity) of a coverage run: what verify said and the truth."""
    case: str
    method: str
    quantity: str
    asymptotic: bool
    order: float
    estimate: float    # the finest level's estimated error
    band: float        # its error band
    true: float        # its true error
    levels: int

    @property
    def covered(self) -> bool:
        return bool(self.true <= self.band)

    @property
    def estimate_within_2x(self) -> bool:
        return bool(0.5 * self.true <= self.estimate <= 2.0 * self.true)


ESTIMATE_SOURCES = ("compare", "mpsfdm/verify.py", "mpsfdm/ladder.py")  # the truth, the ladder and the band rule


def _case_key(case: Case, methods: list[str], ppw, budget: float, levels: int | None) -> str:
    """What a case's pairs depend on: its scene, the verify arguments, the solvers' code tags
    (studies.common.code_tag) and the source of the exact solutions and estimates."""
    h = hashlib.sha1(json.dumps([scene_toml(case.scene), methods, list(ppw), budget, levels,
                                 code_tag("fdm"), code_tag("mps")]).encode())
    for rel in ESTIMATE_SOURCES:
        for f in sorted((ROOT / rel).rglob("*.py")) if (ROOT / rel).is_dir() else [ROOT / rel]:
            h.update(f.read_bytes())
    return h.hexdigest()


def coverage(cases: list[Case], methods: list[str], folder, ppw=(10.0, 20.0, 40.0), budget: float = 600.0,
             levels: int | None = None, scheduler: str | None = "serial", lamb_levels: int | None = 3) -> list[Pair]:
    """Each case through `mpsfdm verify` (mpsfdm.verify.run_verify; `scheduler` as for the sweeps,
    serial by default) for `methods`; one Pair per method and quantity that has an exact solution.
    `levels` as verify's --levels (None: auto, a fourth level where `budget` allows); Lamb cases
    take `lamb_levels` when `levels` is None (a fourth Lamb level, 80 points per wavelength, costs
    8x the third, so that the budget's auto choice would turn on the machine's speed of the day).
    A finished case's pairs are kept in its folder with the key of what made them (`_case_key`), so
    a stopped run goes on where it stopped and an edit of the case, the solvers or the estimates
    runs the case again."""
    pairs = []
    for case in cases:
        at_levels = levels if levels is not None else (lamb_levels if case.kind == "lamb" else None)
        key = _case_key(case, methods, ppw, budget, at_levels)
        done = folder / case.name / "pairs.json"
        if done.exists() and json.loads(done.read_text()).get("key") == key:
            pairs += [Pair(**p) for p in json.loads(done.read_text())["pairs"]]
            continue
        path = case.write(folder)
        try:
            ds = run_verify(path, methods, list(ppw), 0.03, budget, folder / case.name, {}, scheduler, lambda s: None, at_levels)
        except ConfigError as err:  # three levels over the budget: they run all the same (the budget only sizes a 4th)
            if err.field != "--budget":
                raise
            ds = run_verify(path, methods, list(ppw), 0.03, 10 * budget, folder / case.name, {}, scheduler, lambda s: None,
                            len(ppw))
        found = []
        for m in ds.scheme.values:
            for q in ds.quantity.values:
                at = ds.sel(scheme=m, quantity=q)
                true = float(at.true_error.values[-1])
                if not np.isfinite(true):
                    continue
                found.append(Pair(case.name, str(m), str(q), bool(int(at.asymptotic)), float(at.observed_order),
                                  float(at.estimated_error.values[-1]), float(at.error_band), true,
                                  int(at.levels_used)))
        done.parent.mkdir(parents=True, exist_ok=True)
        done.write_text(json.dumps({"key": key, "pairs": [asdict(p) for p in found]}))
        pairs += found
    return pairs


def table(pairs: list[Pair]) -> str:
    """The coverage table: per method, the pairs called asymptotic, how many of them the band
    holds, and how many estimates lie within 2x of the truth; then every pair."""
    lines = ["| method | pairs | asymptotic | band holds (asymptotic) | estimate within 2x (asymptotic) | band holds (all) |",
             "|---|---|---|---|---|---|"]
    for m in sorted({p.method for p in pairs}) + ["all"]:
        sel = [p for p in pairs if m in ("all", p.method)]
        asym = [p for p in sel if p.asymptotic]
        lines.append(f"| {m} | {len(sel)} | {len(asym)} | {sum(p.covered for p in asym)} | "
                     f"{sum(p.estimate_within_2x for p in asym)} | {sum(p.covered for p in sel)} |")
    lines += ["", "| case | method | quantity | levels | asymptotic | order | estimate | band | true |",
              "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {p.case} | {p.method} | {p.quantity} | {p.levels} | {'yes' if p.asymptotic else 'no'} | {p.order:.2f} | "
              f"{p.estimate:.3%} | {p.band:.3%} | {p.true:.3%} |" for p in pairs]
    return "\n".join(lines)


if __name__ == "__main__":  # the full set: python tests/helpers/exact_cases.py SEED N_LAMB N_PLANE OUT_DIR
    import sys
    from pathlib import Path
    seed, n_lamb, n_plane, out = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), Path(sys.argv[4])
    out.mkdir(parents=True, exist_ok=True)
    found = coverage(corpus(seed, n_lamb, n_plane), list(DEFAULT_METHODS), out, budget=400.0, scheduler=None)
    (out / "coverage.md").write_text(table(found) + "\n")
    print(table(found))
