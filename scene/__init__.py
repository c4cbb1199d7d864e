"""The problem definition shared by both solvers: material, geometry, boundaries, sources, outputs."""
from .bodies import Crack, Layer
from .errors import ConfigError, InputError, SceneError
from .loading import apply_overrides, build, parse_value, read_toml, to_dict, to_json, to_toml
from .material import Material
from .parts import (
    BOUNDARY_KINDS,
    EDGES,
    Boundaries,
    Boundary,
    Geometry,
    Line,
    Output,
    PlaneWave,
    PointForce,
    Receivers,
    Wavelet,
)
from .presets import PRESETS, get_preset, paper_times
from .scene import Scene
from .wavelets import WAVELETS


def make_config(scene_name: str, config_cls: type, overrides: dict) -> object:
    """A solver config for a run of `scene_name`: the preset's own settings that config_cls knows
    (none for a TOML scene), then the overrides, checked field by field."""
    import dataclasses
    known = {f.name for f in dataclasses.fields(config_cls)}
    base = {k: v for k, v in (PRESETS[scene_name].config if scene_name in PRESETS else {}).items() if k in known}
    return build(config_cls, {**base, **overrides}, "config")


def scene_toml(scene: Scene) -> str:
    """The TOML scene file of a scene, headed by its preset's summary when it is one."""
    summary = PRESETS[scene.name].summary if scene.name in PRESETS else ""
    head = f"mpsfdm scene {scene.name!r}" + (f": {summary}" if summary else "")
    if scene.name in PRESETS and PRESETS[scene.name].config:
        head += "\nsuggested solver settings: " + ", ".join(f"{k} = {v}" for k, v in PRESETS[scene.name].config.items())
    return to_toml(scene, head + "\nmpsfdm run THIS_FILE.toml --solver fdm|mps --out run.nc")


def scene_from_dict(data: dict) -> Scene:
    return build(Scene, data)


def scene_from_json(text: str) -> Scene:
    import json
    return build(Scene, json.loads(text))


def load_scene(source: str, overrides: dict | None = None) -> Scene:
    """A preset name or a TOML path, with dotted overrides ("material.nu": 0.25) applied."""
    from pathlib import Path
    if source in PRESETS:
        data = to_dict(PRESETS[source].build())
    elif source.endswith(".toml") or Path(source).exists():
        data = read_toml(source)
    else:
        get_preset(source)  # raises the one-line error naming the presets
    return scene_from_dict(apply_overrides(data, overrides or {}))


__all__ = ["make_config", "SceneError", "ConfigError", "InputError",
           "Material", "Geometry", "Boundary", "Boundaries", "Wavelet", "PointForce",
           "PlaneWave", "Crack", "Layer", "Line", "Receivers", "Output", "Scene", "PRESETS", "get_preset", "load_scene",
           "scene_from_dict", "scene_from_json", "scene_toml", "to_dict", "to_json", "to_toml", "build", "parse_value",
           "paper_times", "EDGES", "BOUNDARY_KINDS", "WAVELETS", "apply_overrides", "read_toml"]
