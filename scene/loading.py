"""Strict construction of frozen dataclasses from TOML tables, dotted overrides and JSON round trips."""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
import types
import typing
from pathlib import Path

from .errors import InputError, SceneError


def _strip_optional(tp):
    """(inner type, allows None) of X | None."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return (args[0] if len(args) == 1 else tp), True
    return tp, False


def _convert(tp, value, path: str):
    tp, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        raise SceneError(path, "must not be empty", "give a value")
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, dict):
            raise SceneError(path, f"expected a table, got {type(value).__name__}", f"write [{path}] as a table")
        return build(tp, value, path)
    origin = typing.get_origin(tp)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise SceneError(path, f"expected a list, got {type(value).__name__}", "write it as [a, b, ...]")
        args = typing.get_args(tp)
        inner = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        if inner is None:
            return tuple(_convert(a, v, f"{path}[{k}]") for k, (a, v) in enumerate(zip(args, value)))
        return tuple(_convert(inner, v, f"{path}[{k}]") for k, v in enumerate(value))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(path, f"expected a number, got {value!r}", "give a number")
        if not math.isfinite(value):
            raise SceneError(path, f"must be a finite number, got {value}", "give a finite value")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            raise SceneError(path, f"expected an integer, got {value!r}", "give a whole number")
        return int(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise SceneError(path, f"expected true or false, got {value!r}", "give true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise SceneError(path, f"expected text, got {value!r}", "give a quoted string")
        return value
    return value


def build(cls, data: dict, path: str = "") -> object:
    """An instance of dataclass `cls` from a dict; unknown keys and wrong types raise SceneError."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            where = f"{path}.{key}" if path else key
            raise SceneError(where, "unknown key", f"use one of {sorted(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        where = f"{path}.{f.name}" if path else f.name
        if f.name in data:
            kwargs[f.name] = _convert(hints[f.name], data[f.name], where)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise SceneError(where, "is missing", f"add {f.name} = ...")
    try:
        return cls(**kwargs)
    except InputError as err:
        if path and not err.field.startswith(path):
            raise type(err)(f"{path}.{err.field.split('.')[-1]}", err.problem, err.fix) from None
        raise


def to_dict(obj: object) -> dict:
    return dataclasses.asdict(obj)


def to_json(obj: object) -> str:
    return json.dumps(to_dict(obj), sort_keys=True)


def _drop_none(obj):
    """TOML has no null: unset optional fields are left out (they load as their default, None)."""
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_drop_none(v) for v in obj]
    return obj


def to_toml(obj: object, header: str = "") -> str:
    """A scene (or any of its parts) as TOML text that `build` loads back to an equal object
    (tomli_w; floats are written exactly). `header`: comment lines put first."""
    import tomli_w
    lines = "".join(f"# {line}\n" for line in header.splitlines())
    return lines + tomli_w.dumps(_drop_none(to_dict(obj)))


MAX_SCENE_BYTES = 1 << 20  # a scene file is a few kB; anything near this is not a scene


def read_toml(path: str | Path) -> dict:
    """A TOML scene file as a dict: refused with one line if missing, over MAX_SCENE_BYTES, not
    UTF-8 (the byte named), nested too deeply, or not valid TOML."""
    p = Path(path)
    if not p.is_file():
        raise SceneError("SCENE", f"file {str(p)!r} not found", "give a preset name (mpsfdm scenes) or an existing .toml path")
    size = p.stat().st_size
    if size > MAX_SCENE_BYTES:
        raise SceneError(str(p), f"is {size} bytes, over the {MAX_SCENE_BYTES}-byte limit of a scene file",
                         "give a scene file (a few kB of TOML)")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SceneError(str(p), f"is not UTF-8 text (byte {err.start}: {raw[err.start:err.start + 1]!r})",
                         "save the scene as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(str(p), f"is not valid TOML ({err})", "fix the syntax") from None
    except RecursionError:
        raise SceneError(str(p), "nests arrays or tables too deeply", "a scene nests at most a few levels") from None


def parse_value(text: str) -> object:
    """A --set value: TOML syntax (numbers, booleans, quoted strings, lists), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _as_lists(obj):
    """Tuples (from dataclasses.asdict) as lists, so that override paths can index them."""
    if isinstance(obj, dict):
        return {k: _as_lists(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_as_lists(v) for v in obj]
    return obj


def apply_overrides(data: dict, overrides: dict[str, object]) -> dict:
    """Set dotted keys ("material.nu") in a nested dict; list indices are integers ("forces.0.x").
    A path through a number or string, a bad or missing list index, or an empty key is refused
    with the key named."""
    out = _as_lists(copy.deepcopy(data))
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        if not dotted or any(not p for p in parts):
            raise SceneError("--set", f"key {dotted!r} is empty or has an empty part", "write e.g. --set material.nu=0.25")
        node = out
        for depth, part in enumerate(parts):
            where = ".".join(parts[:depth + 1])
            last = depth == len(parts) - 1
            if isinstance(node, list):
                if not part.isdigit():
                    raise SceneError(dotted, f"{where!r} indexes a list with {part!r}", "use a number: e.g. forces.0.x")
                k = int(part)
                if k >= len(node):
                    raise SceneError(dotted, f"{'.'.join(parts[:depth]) or 'the list'} has {len(node)} entries, "
                                     f"no index {k}", f"set the whole list instead: --set '{'.'.join(parts[:depth])}=[...]'")
                if last:
                    node[k] = value
                else:
                    node = node[k]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                else:
                    node = node.setdefault(part, {})
                    if node is None:
                        raise SceneError(dotted, f"{where} is empty here", "set the whole table instead")
            else:
                raise SceneError(dotted, f"{'.'.join(parts[:depth])} is a value ({node!r}), not a table",
                                 f"set {'.'.join(parts[:depth])} itself")
    return out
