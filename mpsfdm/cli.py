"""The mpsfdm command line: run a scene with either solver, list presets, compare runs, benchmark."""
from __future__ import annotations

import argparse
import json
import sys

SOLVERS = ("fdm", "mps")


def solver_module(name: str):
    if name == "fdm":
        import fdm
        return fdm, fdm.FDMConfig
    import mps
    return mps, mps.MPSConfig


def split_overrides(pairs: list[str], config_cls):
    """--set key=value pairs -> (scene overrides, config overrides). A key naming a field of the
    solver's config (optionally as config.<field>) goes to the config, any other to the scene."""
    from dataclasses import fields

    from scene import SceneError, parse_value
    names = {f.name for f in fields(config_cls)}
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
            raise SceneError(key, "unknown config key", f"use one of {sorted(names)}")
        else:
            scene_ov[key] = parse_value(text)
    return scene_ov, config_ov


def make_config(scene_name: str, config_cls, overrides: dict):
    """The solver config of a run: the preset's own settings that config_cls knows (none for a
    TOML scene), then the overrides, checked field by field."""
    from dataclasses import fields

    from scene import PRESETS, build
    known = {f.name for f in fields(config_cls)}
    base = {k: v for k, v in (PRESETS[scene_name].config if scene_name in PRESETS else {}).items() if k in known}
    return build(config_cls, {**base, **overrides}, "config")


def cmd_run(args):
    from mpsfdm.schema import write_atomic
    from scene import load_scene
    module, config_cls = solver_module(args.solver)
    scene_ov, config_ov = split_overrides(args.set or [], config_cls)
    scene = load_scene(args.scene, scene_ov)
    config = make_config(args.scene, config_cls, config_ov)
    ds = module.solve(scene, config, show_progress=not args.quiet)
    write_atomic(ds, args.out)
    if not args.quiet:
        print(f"{args.solver}: {scene.name}, {ds.attrs['n_steps']} steps of {ds.attrs['dt']:.6g} s, "
              f"time loop {ds.attrs['wall_time_s']:.3f} s -> {args.out}")
    return 0


def cmd_scenes(args):
    from scene import PRESETS
    for name in sorted(PRESETS):
        p = PRESETS[name]
        print(f"{name:22s} {p.summary}  [{', '.join(f'{k}={v}' for k, v in p.config.items())}]")
    return 0


def cmd_compare(args):
    from compare.report import compare_files
    result = compare_files(args.a, args.b)
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
    else:
        from compare.report import format_text
        print(format_text(result))
    return 0


def cmd_bench(args):
    from mpsfdm.bench import run_bench
    result = run_bench(args)
    print(json.dumps(result, indent=2) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mpsfdm", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene (preset name or TOML file) with one solver")
    r.add_argument("scene", help="preset name (see 'mpsfdm scenes') or path to a .toml scene")
    r.add_argument("--solver", choices=SOLVERS, required=True)
    r.add_argument("--out", required=True, help="output netCDF file")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scene field (material.nu=0.25) or a solver setting (spacing=0.005)")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    r.set_defaults(func=cmd_run)
    s = sub.add_parser("scenes", help="list the preset scenes")
    s.set_defaults(func=cmd_scenes)
    c = sub.add_parser("compare", help="compare two runs of the same scene")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_compare)
    b = sub.add_parser("bench", help="throughput of one solver kernel")
    b.add_argument("solver", choices=SOLVERS)
    b.add_argument("--size", type=int, default=1000, help="points (FDM: per side) or particles per side (MPS)")
    b.add_argument("--steps", type=int, default=50)
    b.add_argument("--threads", type=int, default=2)
    b.add_argument("--dtype", choices=("float32", "float64"), default="float64")
    b.add_argument("--order", type=int, choices=(2, 4), default=2)
    b.add_argument("--dim", type=int, choices=(2, 3), default=2)
    b.add_argument("--two-pass", action="store_true", help="FDM 2D: the per-step sweeps instead of the blocked stepper")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    from mpsfdm.schema import SchemaError
    from mpsfdm.timeloop import SolverDiverged
    from scene import SceneError
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, SchemaError, SolverDiverged) as err:
        print(f"mpsfdm: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mpsfdm: interrupted; no output written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
