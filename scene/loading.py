"""Strict construction of frozen dataclasses from TOML tables, dotted overrides and JSON round trips."""
from __future__ import annotations

import dataclasses
import json
import tomllib
import types
import typing
from pathlib import Path

from .errors import SceneError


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


def build(cls, data: dict, path: str = ""):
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
    except SceneError as err:
        if path and not err.field.startswith(path):
            raise SceneError(f"{path}.{err.field.split('.')[-1]}", err.problem, err.fix) from None
        raise


def to_dict(obj) -> dict:
    return dataclasses.asdict(obj)


def to_json(obj) -> str:
    return json.dumps(to_dict(obj), sort_keys=True)


def read_toml(path: str | Path) -> dict:
    p = Path(path)
    if not p.is_file():
        raise SceneError("SCENE", f"file {str(p)!r} not found", "give a preset name (mpsfdm scenes) or an existing .toml path")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as err:
        raise SceneError(str(p), f"is not valid TOML ({err})", "fix the syntax") from None


def parse_value(text: str):
    """A --set value: TOML syntax (numbers, booleans, quoted strings, lists), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: dict[str, object]) -> dict:
    """Set dotted keys ("material.nu") in a nested dict; list indices are integers ("forces.0.x")."""
    out = json.loads(json.dumps(data))
    for dotted, value in overrides.items():
        node = out
        parts = dotted.split(".")
        for part in parts[:-1]:
            if isinstance(node, list):
                node = node[int(part)]
            else:
                node = node.setdefault(part, {})
                if node is None:
                    raise SceneError(dotted, f"{part} is empty here", "set the whole table instead")
        if isinstance(node, list):
            node[int(parts[-1])] = value
        else:
            node[parts[-1]] = value
    return out
