"""The mpsfdm command line: run a scene with either solver, list or show presets, compare, export
and plot runs, verify a scene's error, benchmark.

Over 300 lines: one parser and one short handler per command, which read best side by side."""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import sys
import tempfile
from dataclasses import fields
from pathlib import Path

import xarray as xr

import fdm
import mps
from compare.files import compare_files
from report import verify as verify_page
from scene import PRESETS, ConfigError, InputError, SceneError, get_preset, load_scene, make_config, parse_value, scene_toml

from .bench import run_bench
from .export import FORMATS, write_snapshots, write_traces
from .ladder import DEFAULT_BUDGET_S, DEFAULT_METHODS, DEFAULT_PPW, METHODS
from .plot import run_figure
from .refusals import driving_key
from .shared import __version__, jit
from .shared.schema import CONVENTIONS, SchemaError, check_output_path, git_revision, open_run, write_atomic
from .shared.simulate import simulate
from .shared.timeloop import SolverDiverged
from .text import format_text
from .verify import run_verify

SOLVER_MODULES = {"fdm": fdm, "mps": mps}
SOLVERS = tuple(SOLVER_MODULES)


def split_overrides(pairs: list[str], config_cls: type | None) -> tuple[dict, dict]:
    """--set key=value pairs -> (scene overrides, config overrides). A key naming a field of the
    solver's config (optionally as config.<field>) goes to the config, any other to the scene;
    without a config class (verify: the ladder sets the solver) every config key is refused."""
    names = {f.name for f in fields(config_cls)} if config_cls is not None else set()
    scene_ov, config_ov = {}, {}
    for pair in pairs:
        if "=" not in pair:
            raise SceneError("--set", f"{pair!r} is not key=value", "write e.g. --set material.nu=0.25")
        key, text = pair.split("=", 1)
        key = key.strip()
        bare = key.removeprefix("config.")
        if bare in names:
            config_ov[bare] = parse_value(text)
        elif key.startswith("config."):
            raise SceneError(key, "unknown config key" if names else "the ladder sets the solver settings",
                             f"use one of {sorted(names)}" if names else "give --methods and --ppw instead")
        else:
            scene_ov[key] = parse_value(text)
    return scene_ov, config_ov


def warn(text: str) -> None:
    print(f"mpsfdm: warning: {text}", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    module = SOLVER_MODULES[args.solver]
    config_cls = module.Config
    scene_ov, config_ov = split_overrides(args.set or [], config_cls)
    if args.force:
        config_ov["force"] = True
    scene = load_scene(args.scene, scene_ov)
    config = make_config(args.scene, config_cls, config_ov)
    if check_output_path(args.out):
        warn(f"{args.out} exists and will be replaced")
    for text in scene.warnings():
        warn(text)
    if not args.quiet and not jit.cache_is_warm():
        print(f"mpsfdm: compiling the numba kernels into {jit.CACHE_DIR} (first run of this code only, up to a minute)",
              file=sys.stderr, flush=True)
    try:
        run = module.make_run(scene, config)
    except InputError as err:
        if err.field == "work":  # name the setting that makes the run too large
            raise driving_key(err, module, args.scene, scene_ov, config_ov) from None
        raise
    if not config.check_stability and run.dt > run.stable_dt:
        warn(f"dt = {run.dt:.6g} s exceeds the stable limit {run.stable_dt:.6g} s (check_stability = false): "
             "expect a blow-up or meaningless output")
    ds = simulate(run, show_progress=not args.quiet)
    try:
        write_atomic(ds, args.out)
    except OSError as err:  # the disk filled up or the folder changed after the checks
        raise SchemaError(f"--out {args.out}: the write failed ({err.strerror or err}); free space or choose "
                          "another --out") from None
    if not args.quiet:
        print(f"{args.solver}: {scene.name}, {ds.attrs['n_steps']} steps of {ds.attrs['dt']:.6g} s, "
              f"time loop {ds.attrs['wall_time_s']:.3f} s -> {args.out}")
    return 0


def cmd_scenes(args: argparse.Namespace) -> int:
    if args.show:
        get_preset(args.show)  # the one-line error naming the presets
        print(scene_toml(load_scene(args.show)), end="")
        return 0
    for name in sorted(PRESETS):
        p = PRESETS[name]
        print(f"{name:22s} {p.summary}  [{', '.join(f'{k}={v}' for k, v in p.config.items())}]")
    return 0


def _json_safe(obj):
    """NaN and infinities as null: JSON has no such numbers."""
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


def cmd_compare(args: argparse.Namespace) -> int:
    result = compare_files(args.a, args.b)
    if args.json:
        print(json.dumps(_json_safe(result), indent=2, sort_keys=True, allow_nan=False))
    else:
        print(format_text(result))
    return 0


def _new_folder(out: str) -> Path:
    """An output folder that does not exist yet, in a writable place (checked before any work)."""
    p = Path(out)
    if p.exists():
        raise SchemaError(f"--out {out}: already exists; give a new folder name")
    check_output_path(p)
    return p


def cmd_export(args: argparse.Namespace) -> int:
    ds = open_run(args.run, need_snapshots=False)
    if args.format == "mseed":
        if check_output_path(args.out):
            warn(f"{args.out} exists and will be replaced")
        tmp = Path(args.out).with_name(f".{Path(args.out).name}.{os.getpid()}.tmp")
        try:
            write_traces(ds, "mseed", tmp)
            os.replace(tmp, args.out)
        finally:
            tmp.unlink(missing_ok=True)
        files = [args.out]
    else:
        out = _new_folder(args.out)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
        try:
            files = (write_traces(ds, "sac", tmp) if args.format == "sac" else write_snapshots(ds, tmp))
            os.replace(tmp, out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if not args.quiet:
        print(f"{args.format}: {len(files)} file{'s' * (len(files) != 1)} -> {args.out}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    ds = open_run(args.run, need_snapshots=False)
    out = args.out or str(Path(args.run).with_suffix(".png"))
    if check_output_path(out):
        warn(f"{out} exists and will be replaced")
    import matplotlib
    matplotlib.use("Agg")
    fig = run_figure(ds, args.time)
    tmp = Path(out).with_name(f".{Path(out).name}.{os.getpid()}.tmp.png")
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    if not args.quiet:
        print(f"plot -> {out}")
    return 0


def parse_target(text: str) -> float:
    """'3%' or '3' (percent) -> 0.03, refusing anything outside (0, 100) %."""
    body = text.strip().removesuffix("%")
    try:
        value = float(body)
    except ValueError:
        value = float("nan")
    if not (0 < value < 100):
        raise ConfigError("--target", f"{text!r} is not a percentage in (0, 100)", "give e.g. --target 3%")
    return value / 100


def parse_ppw(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError("--ppw", f"{text!r} is not a comma-separated list of numbers", "give e.g. --ppw 10,20,40") from None


def parse_levels(text: str) -> int | None:
    """'auto' -> None; a whole number -> itself (mpsfdm.ladder.plan refuses fewer than three)."""
    if text.strip() == "auto":
        return None
    try:
        return int(text)
    except ValueError:
        raise ConfigError("--levels", f"{text!r} is neither 'auto' nor a whole number", "give e.g. --levels 4") from None


def cmd_verify(args: argparse.Namespace) -> int:
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise ConfigError("--methods", f"unknown method {unknown[0]!r}" if unknown else "no method given",
                          f"use a comma-separated list of {', '.join(METHODS)}")
    target, ppw, levels = parse_target(args.target), parse_ppw(args.ppw), parse_levels(args.levels)
    if not (args.budget > 0 and args.budget < float("inf")):
        raise ConfigError("--budget", f"{args.budget} is not a positive number of CPU seconds", "give e.g. --budget 600")
    scene_ov, _ = split_overrides(args.set or [], None)
    stem = Path(args.scene).stem
    out = Path(args.out or f"build/verify/{stem}")
    for name in ("verify.nc", "verify.html"):
        if check_output_path(out / name):
            warn(f"{out / name} exists and will be replaced")
    with contextlib.redirect_stdout(sys.stderr):  # the sweep's progress lines: stdout is the table or the JSON
        ds = run_verify(args.scene, methods, ppw, target, args.budget, out, scene_ov, args.scheduler,
                        lambda text: print(text, flush=True), levels)
    ds.attrs.update(Conventions=CONVENTIONS, title=f"mpsfdm verify {ds.attrs['scene']}", git=git_revision(),
                    history=f"mpsfdm {__version__}: mpsfdm verify {args.scene} --methods {','.join(methods)} "
                            f"--ppw {args.ppw} --levels {args.levels} --target {args.target}")
    write_atomic(ds, out / "verify.nc")
    html = verify_page.page(ds)
    tmp = out / f".verify.html.{os.getpid()}.tmp"
    try:
        tmp.write_text(html)
        os.replace(tmp, out / "verify.html")
    finally:
        tmp.unlink(missing_ok=True)
    if args.json:
        print(json.dumps(_json_safe(verify_json(ds)), indent=2, allow_nan=False))
    else:
        print(verify_page.text_table(ds))
        print(f"-> {out / 'verify.nc'}, {out / 'verify.html'}")
    return 0


def verify_json(ds: xr.Dataset) -> dict:
    """The verify result as plain JSON: the ladder, each method's cost per level, and per method
    and quantity every estimate."""
    per = {}
    for m in ds.scheme.values:
        q_out = {}
        for q in ds.quantity.values:
            at = ds.sel(scheme=m, quantity=q)
            q_out[str(q)] = {v: (at[v].values.tolist() if at[v].ndim else at[v].values.item())
                             for v in ds.data_vars if ds[v].dims[:2] == ("scheme", "quantity")}
        per[str(m)] = {"cpu_time_s": ds.cpu_time_s.sel(scheme=m).values.tolist(), "quantities": q_out}
    return {"scene": ds.attrs["scene"], "spacing": ds.spacing.values.tolist(),
            "points_per_wavelength": ds.points_per_wavelength.values.tolist(), "target_error": ds.attrs["target_error"],
            "refinement_ratio": int(ds.attrs["refinement_ratio"]), "skipped": ds.attrs["skipped"],
            "levels": int(ds.sizes["level"]), "levels_note": ds.attrs["levels_note"],
            "band_rules": ds.band_rule.attrs["long_name"], "methods": per}


def cmd_bench(args: argparse.Namespace) -> int:
    for name, low in (("size", 2), ("steps", 1), ("threads", 1)):
        if getattr(args, name) < low:
            raise ConfigError(f"--{name}", f"must be >= {low}, got {getattr(args, name)}", f"give --{name} {low} or more")
    if args.threads > (os.cpu_count() or 1):
        raise ConfigError("--threads", f"{args.threads} is more than the {os.cpu_count()} cores here",
                         f"give --threads {os.cpu_count()} or fewer")
    try:
        result = run_bench(args)
    except InputError as err:
        if err.field == "work":  # the bench's own sizes drive it: --size for memory, --steps for the step count
            flag = "--steps" if "time steps" in err.problem else "--size"
            raise ConfigError(flag, f"{flag} {getattr(args, flag[2:])} makes the run too large: {err.problem}",
                              f"give a smaller {flag}") from None
        raise
    print(json.dumps(result, indent=2) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mpsfdm", description=__doc__)
    p.add_argument("--version", action="version", version=f"mpsfdm {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene (preset name or TOML file) with one solver")
    r.add_argument("scene", help="preset name (see 'mpsfdm scenes') or path to a .toml scene")
    r.add_argument("--solver", choices=SOLVERS, required=True)
    r.add_argument("--out", required=True, help="output netCDF file")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scene field (material.nu=0.25) or a solver setting (spacing=0.005)")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    r.add_argument("--force", action="store_true",
                   help="run even when the estimated memory or step count exceeds the machine's (config.force)")
    r.set_defaults(func=cmd_run)
    s = sub.add_parser("scenes", help="list the preset scenes, or print one as a TOML scene file")
    s.add_argument("--show", metavar="NAME", help="print preset NAME as the TOML file that loads to it")
    s.set_defaults(func=cmd_scenes)
    e = sub.add_parser("export", help="receiver traces to SAC or miniSEED (ObsPy), snapshots to VTU (ParaView)")
    e.add_argument("run", help="a .nc file written by mpsfdm run")
    e.add_argument("--format", choices=FORMATS, required=True)
    e.add_argument("--out", required=True, help="mseed: a file; sac and vtu: a new folder")
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(func=cmd_export)
    g = sub.add_parser("plot", help="a figure of one run: a snapshot and the receiver traces")
    g.add_argument("run", help="a .nc file written by mpsfdm run")
    g.add_argument("--time", type=float, default=None, help="snapshot time [s] (default: the last snapshot)")
    g.add_argument("--out", default=None, help="PNG file (default: the run's name with .png)")
    g.add_argument("--quiet", action="store_true")
    g.set_defaults(func=cmd_plot)
    c = sub.add_parser("compare", help="compare two runs of the same scene")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_compare)
    v = sub.add_parser("verify", help="each solver's error on a scene from a resolution ladder (grid convergence "
                                      "index), and the spacing and CPU time a target error needs")
    v.add_argument("scene", help="preset name or path to a .toml scene")
    v.add_argument("--methods", default=",".join(DEFAULT_METHODS), help=f"comma-separated, of {', '.join(METHODS)}")
    v.add_argument("--ppw", default=",".join(f"{p:g}" for p in DEFAULT_PPW),
                   help="points per shortest wavelength of each level, refining by one whole ratio (default 10,20,40)")
    v.add_argument("--levels", default="auto",
                   help="levels of the ladder, refining on from --ppw by its ratio; auto (default): one more than "
                        "--ppw gives where the memory and --budget allow it, so that the order is tested between triplets")
    v.add_argument("--target", default="3%", help="target relative error, a percentage (default 3%%)")
    v.add_argument("--budget", type=float, default=DEFAULT_BUDGET_S,
                   help=f"refuse a ladder estimated to need more one-thread CPU seconds (default {DEFAULT_BUDGET_S:g})")
    v.add_argument("--out", default=None, help="folder for the runs, verify.nc and verify.html (default build/verify/SCENE)")
    v.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scene field (material.nu=0.25)")
    v.add_argument("--scheduler", default=None, help="dask scheduler address, or 'serial' (as for the studies)")
    v.add_argument("--json", action="store_true", help="the result as strict JSON on stdout (progress goes to stderr)")
    v.set_defaults(func=cmd_verify)
    b = sub.add_parser("bench", help="throughput of one solver kernel")
    b.add_argument("solver", choices=SOLVERS)
    b.add_argument("--size", type=int, default=1000, help="points (FDM: per side) or particles per side (MPS)")
    b.add_argument("--steps", type=int, default=50)
    b.add_argument("--threads", type=int, default=2)
    b.add_argument("--dtype", choices=("float32", "float64"), default="float64")
    b.add_argument("--order", type=int, choices=(2, 4), default=2)
    b.add_argument("--dim", type=int, choices=(2, 3), default=2)
    b.add_argument("--two-pass", action="store_true", help="FDM 2D: the per-step sweeps instead of the blocked stepper")
    b.add_argument("--scheme", choices=("paper", "corrected", "tlsph", "lsmps"), default="paper", help="MPS scheme")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)
    return p


def _terminate(signum, frame):
    raise Terminated()


class Terminated(Exception):
    """SIGTERM, handled like Ctrl-C: the temporary file is removed on the way out."""


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except (InputError, SchemaError, SolverDiverged) as err:
        print(f"mpsfdm: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # a write that failed after the checks (disk full, permissions changed)
        if isinstance(err, BrokenPipeError):
            raise
        print(f"mpsfdm: error: {getattr(err, 'filename', '') or 'input'}: {err.strerror or err}; "
              "check the path and the free space", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mpsfdm: interrupted; no output written", file=sys.stderr)
        return 130
    except Terminated:
        print("mpsfdm: terminated; no output written", file=sys.stderr)
        return 143


def entry() -> int:
    """The console script: main(), with a closed stdout (mpsfdm compare ... | head) ending quietly."""
    try:
        code = main()
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(entry())
