"""What every study shares: cached solver runs named by their parameters, and figure helpers."""
from __future__ import annotations

import ast
import datetime
import functools
import hashlib
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

import fdm
import mps
from mpsfdm.shared import __version__
from mpsfdm.shared.jit import numba_threads
from mpsfdm.shared.schema import CONVENTIONS, COORD_CF, git_revision, write_atomic
from mpsfdm.shared.timeloop import COST_BLOCKS
from mpsfdm.shared.unfold import unfold_model
from scene import PRESETS, ConfigError, SceneError, load_scene, make_config
from scene.symmetry import PLANE_NAMES, mirror_model

if TYPE_CHECKING:
    from matplotlib.axes import Axes

MODES = ("smoke", "quick", "full")  # smoke: the smallest runs that still fill every section and cell (the suite's)


class PerMode(dict):
    """A study setting per mode. The smoke mode takes the quick mode's value where a study gives
    it none (the quick value is already as small as the study's cells allow there)."""

    def __missing__(self, mode: str):
        if mode == "smoke" and "quick" in self:
            return self["quick"]
        raise KeyError(mode)

SOLVERS = {"fdm": fdm, "mps": mps}  # each has solve(scene, config) and its Config class
STUDY_VARIABLE = "MPSFDM_STUDY"  # python -m studies names the study whose runs a sweep records (studies.costs)
S0_FREQUENCIES = (1.6, 1.8, 2.0)  # Hz, inside the plate_s0 burst's band: where S0 speeds are read
COST_MEASURE = ("thread CPU time of the solver's time loop on one numba thread (time.thread_time), priced as the median "
                f"of its {COST_BLOCKS} equal blocks of steps (each block the same work timed again) times the steps; "
                "a run of the scene's upper half counts twice (the whole scene's points or particles), of its quarter (3D) four "
                "times; its fastest and slowest "
                "blocks give a range within the run, which does not bound how far the cost moves between two builds")


# lsmps's Courant number (cp dt / l0) where a study prices it against the FDM: 0.70 of its stable limit in 2D
# (1.00 with its hyperviscosity, mps.timestep.damped_limit) as the FDM o2's courant 0.5 is 0.71 of its 0.707,
# and 0.82 of its 0.86 in 3D as the 3D FDM o4's 0.4 is 0.81 of its own; the schemes' default 0.5 would
# take it 1.4x the steps for 3 % less error on Lamb's block (measured at 6.25 and 3.125 mm)
LSMPS_COURANT = 0.7


RANGE = {m: f"the cost measure priced by each run's {w} block instead of the median" for m, w in (("low", "fastest"), ("high", "slowest"))}


def loop_cost(attrs: dict) -> tuple[float, float, float]:
    """(cost, lowest, highest) [s] of a run's time loop from its Dataset attributes (COST_MEASURE):
    the median thread CPU per step of its blocks times its steps, and the same priced by its
    fastest and by its slowest block (how far the cost moves between the repeats)."""
    blocks = np.atleast_1d(np.asarray(attrs["cpu_per_step_blocks_s"], float))
    if not attrs["n_steps"]:
        return (float(attrs["cpu_time_s"]),) * 3
    return tuple(float(f(blocks)) * int(attrs["n_steps"]) for f in (np.median, np.min, np.max))


ROOT = Path(__file__).resolve().parent.parent


@functools.cache
def code_tag(solver: str) -> str:
    """A hash of the source a run depends on: scene/, mpsfdm/shared/ and every module of the
    solver's package that importing the package can load (`package_modules`): a run is recomputed
    when that code changes, never silently reused, while an edit to a module no run loads (the
    strip eigenproblem, the patch check) keeps the runs. Taken once per process, so a study keeps
    one key for each run from start to end even if the source is edited meanwhile."""
    h = hashlib.sha1()
    files = sorted((ROOT / "scene").glob("*.py")) + package_modules(ROOT / solver)
    files += sorted((ROOT / "mpsfdm" / "shared").glob("*.py"))
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def package_modules(package: Path) -> list[Path]:
    """The package's modules that importing it can load: the closure of its __init__.py over the
    imports of its own modules, wherever in a module they stand (relative, or absolute by the
    package's name), sorted."""
    seen, todo = set(), [package / "__init__.py"]
    while todo:
        path = todo.pop()
        if path in seen or not path.exists():
            continue
        seen.add(path)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level == 1 or base.split(".")[0] == package.name:
                    base = base.removeprefix(package.name).lstrip(".") if node.level == 0 else base
                    names = [base] if base else []
                    names += [f"{base}.{a.name}".lstrip(".") for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name.removeprefix(package.name + ".") for a in node.names if a.name.startswith(package.name + ".")]
            for name in names:
                todo.append(package / (name.split(".")[0] + ".py"))
    return sorted(seen)


def _mirror_model(solver: str, scene_name: str, config: dict, scene_overrides: dict | None):
    """(the scene's mirror model at the run's spacing, its steps) (scene.symmetry.mirror_model), or
    None when the scene has no half there, or does not build (the run then reports why, with its
    parameters)."""
    module = SOLVERS[solver]
    try:
        scene, cfg = load_scene(scene_name, scene_overrides or {}), make_config(scene_name, module.Config, config)
    except (SceneError, ConfigError):
        return None
    model, steps = mirror_model(scene, cfg.spacing)
    return (model, steps) if steps else None


def _key(solver, scene_name, config, scene_overrides, half=False) -> str:
    # a scene file's key holds its text, so that an edited file is run again
    text = [] if scene_name in PRESETS else [hashlib.sha1(Path(scene_name).read_bytes()).hexdigest()]
    # a half job where the scene has no half at that spacing is the whole run, and shares its file
    mirrored = _mirror_model(solver, scene_name, config, scene_overrides) if half else None
    model = [PLANE_NAMES[axis] for axis, _ in mirrored[1]] if mirrored else []
    return json.dumps([solver, scene_name, *text, config, scene_overrides or {}, *model, code_tag(solver)], sort_keys=True)


def _path(outdir: Path, solver: str, scene_name: str, key: str) -> Path:
    stem = scene_name if scene_name in PRESETS else Path(scene_name).stem
    return Path(outdir) / "runs" / f"{solver}_{stem}_{hashlib.sha1(key.encode()).hexdigest()[:12]}.nc"


def cached_path(outdir: Path, solver: str, scene_name: str, config: dict, scene_overrides: dict | None = None,
                half: bool = False) -> Path:
    """The file of one run: its name hashes every parameter."""
    return _path(outdir, solver, scene_name, _key(solver, scene_name, config, scene_overrides, half))


def cached_run_ok(path: Path, key: str | None = None) -> bool:
    """Whether a cached run file can be reused: it exists, opens as netCDF, holds the attributes a
    study reads, and (given `key`) was written for that key. A damaged file (a truncated write, a
    full disk) is removed with a message, so that the run is computed again."""
    path = Path(path)
    if not path.exists():
        return False
    try:
        with xr.open_dataset(path) as ds:
            ok = all(a in ds.attrs for a in ("study_key", "cpu_time_s", "n_steps")) and (
                key is None or ds.attrs["study_key"] == key)
    except Exception as err:  # any reason the file cannot be read means: compute it again
        ok, why = False, f"{type(err).__name__}: {err}"
    else:
        why = "its attributes do not match its key"
    if not ok:
        print(f"  cached run {path.name} is damaged or stale ({why}); computing it again", flush=True)
        path.unlink(missing_ok=True)
    return ok


def run_cached(outdir: Path, solver: str, scene_name: str, config: dict, scene_overrides: dict | None = None,
               half: bool = False) -> Path:
    """Run (or reuse) one solver run; the file name hashes every parameter, so a rerun skips
    finished runs and a killed sweep loses nothing that completed; a damaged file is recomputed.
    half: run the scene's mirror model where it is its own mirror image at the run's spacing (its
    upper half, in 3D its quarter where it is symmetric about y = Ly/2 too: scene.symmetry.mirror_model)
    and unfold it into the whole scene's Dataset (equal to rounding, at about half or a quarter of
    the cost, which the file's cpu_time_s states); the whole scene elsewhere."""
    key = _key(solver, scene_name, config, scene_overrides, half)
    path = _path(outdir, solver, scene_name, key)
    if cached_run_ok(path, key):
        return path
    started, started_cpu = time.perf_counter(), time.thread_time()
    ds = solve_run(solver, scene_name, config, scene_overrides, half)
    # the job's own CPU and wall (scene, set-up, compiling, loop, unfolding; not the file's write)
    ds.attrs.update(job_cpu_s=time.thread_time() - started_cpu, job_wall_s=time.perf_counter() - started)
    write_atomic(ds, path)
    return path


def solve_run(solver: str, scene_name: str, config: dict, scene_overrides: dict | None = None,
              half: bool = False) -> xr.Dataset:
    """One run computed afresh, as run_cached computes it (its mirror model where `half` and the
    scene has one, unfolded), on one numba thread; cpu_time_s is its loop priced by COST_MEASURE
    (loop_cost), cpu_time_loop_s the loop's whole thread CPU, study_key its key (which names the
    mirror model, so that scene_cost prices it for the whole scene)."""
    module = SOLVERS[solver]
    scene, cfg = load_scene(scene_name, scene_overrides or {}), make_config(scene_name, module.Config, config)
    mirrored = _mirror_model(solver, scene_name, config, scene_overrides) if half else None
    solve = (lambda: module.solve(scene, cfg)) if mirrored is None else (
        lambda: unfold_model(module.solve(mirrored[0], cfg), mirrored[1], cfg.spacing))
    with numba_threads(1):  # the cost measure: the time loop's thread CPU time on one thread
        ds = solve()
    ds.attrs.update(cpu_time_loop_s=float(ds.attrs["cpu_time_s"]), cpu_time_s=loop_cost(ds.attrs)[0],
                    study_key=_key(solver, scene_name, config, scene_overrides, half))
    return ds


def scene_cost(ds: xr.Dataset, measure: str = "median") -> float:
    """A run file's loop CPU [s] priced for the whole scene (COST_MEASURE; measure "low" or "high":
    priced by its fastest or slowest block instead): a run of the scene's upper half
    (run_cached(half=True), its key names the model) counts twice, of its quarter four times, the
    whole scene having that many times its points or particles over the same steps, so that a
    ladder whose coarsest level has no half keeps one cost measure along it."""
    halves = sum(1 for part in json.loads(ds.attrs.get("study_key", "[]")) if part in PLANE_NAMES.values())
    cost = float(ds.attrs["cpu_time_s"]) if measure == "median" else loop_cost(ds.attrs)[("median", "low", "high").index(measure)]
    return cost * 2.0 ** halves


def step_fraction(ds: xr.Dataset) -> float:
    """A run file's time step over its solver's stable limit (its dt and stable_dt attributes; NaN
    where the run did not check its stability)."""
    return float(ds.attrs["dt"]) / float(ds.attrs.get("stable_dt", np.nan))


def plot_functions(module: object) -> list[str]:
    """The names of a study module's figure functions (plot*), in the order they are drawn."""
    return [n for n in dir(module) if n.startswith("plot")]


def open_result(path: Path) -> xr.Dataset:
    return xr.load_dataset(path)


# the coordinates studies share, described once (a study's own variables carry their own attributes)
STUDY_COORDS = {
    "scene": ("1", "scene (preset name)"), "scheme": ("1", "method: solver and scheme"),
    "solver": ("1", "solver"), "variant": ("1", "MPS variant (mps_variants.VARIANTS)"),
    "layout": ("1", "MPS particle layout (mps.layout)"), "spacing": ("m", "grid or particle spacing"),
    "frequency": ("Hz", "frequency"), "receiver": ("1", "receiver index"), "component": ("1", "displacement component"),
    "part": ("1", "part of the error budget"), "target": ("1", "target relative error"),
    "nu": ("1", "Poisson's ratio"), "dt_factor": ("1", "time step over the documented stable limit"),
    "case": ("1", "hard case"), "run": ("1", "run"), "behind": ("1", "receiver behind the crack"), "tip": ("1", "crack tip"),
}


def loglog_order(spacings: ArrayLike, errors: ArrayLike) -> float:
    """The order of convergence: the least-squares slope of log |error| against log spacing over the
    finite, nonzero errors; NaN with fewer than two."""
    hs, err = np.asarray(spacings, float), np.abs(np.asarray(errors, float))
    ok = np.isfinite(err) & (err > 0)
    return float(np.polyfit(np.log(hs[ok]), np.log(err[ok]), 1)[0]) if ok.sum() >= 2 else np.nan


def slope_guides(ax: Axes, x0: float, x1: float, y0: float, orders: tuple[int, ...] = (1, 2), falling: bool = False) -> None:
    """Reference slopes on a log-log axis: for each order p a line from (x0, y0) to x1 with
    y proportional to x^p (x^-p when `falling`, as against points per wavelength), labelled at its end."""
    for p, ls in zip(orders, (":", "-.", "--")):
        y1 = y0 * (x1 / x0) ** (-p if falling else p)
        ax.loglog([x0, x1], [y0, y1], "k" + ls, lw=0.8)
        ax.annotate(f"slope {p}", (x1, y1), fontsize=7, ha="right" if x1 < x0 else "left", va="top")


def describe(ds: xr.Dataset, table: dict[str, tuple[str | None, str]]) -> xr.Dataset:
    """Give the variables named in `table` their (units, long_name); units None: a label or flag
    that has none. Attributes a variable already has are kept."""
    for name, (units, long_name) in table.items():
        if name in ds.variables:
            ds[name].attrs.setdefault("long_name", long_name)
            if units is not None:
                ds[name].attrs.setdefault("units", units)
    return ds


def save_result(ds: xr.Dataset, outdir: Path, study: str) -> Path:
    """Write a study's result.nc with the CF global attributes and the shared coordinates described."""
    for name, (units, long_name) in STUDY_COORDS.items():
        if name in ds.variables and "long_name" not in ds[name].attrs:
            ds[name].attrs.update(long_name=long_name, **({"units": units} if ds[name].dtype.kind in "fiu" else {}))
    for name, attrs in COORD_CF.items():
        if name in ds.coords:
            ds[name].attrs.update(attrs)
    created = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    ds.attrs.update(Conventions=CONVENTIONS, title=f"mpsfdm study {study}", created_unix=time.time(), git=git_revision(),
                    history=f"{created} mpsfdm {__version__}: python -m studies {study} --mode {ds.attrs.get('mode', '?')}")
    return write_atomic(ds, Path(outdir) / study / "result.nc")
