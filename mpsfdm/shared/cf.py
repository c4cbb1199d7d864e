"""The CF-1.10 rules every file mpsfdm writes keeps, checked on the file itself (tests use it)."""
from __future__ import annotations

from pathlib import Path

import netCDF4

from .schema import CONVENTIONS, COORD_CF


def cf_problems(path: str | Path) -> list[str]:
    """The file's departures from the CF-1.10 rules mpsfdm keeps, read with netCDF4 itself: global
    Conventions, title and history; units and long_name (or standard_name) on every numeric
    variable; no _FillValue on a coordinate variable; standard_name "time" on time coordinates;
    axis on x, y, z and positive on z; a coordinate variable for every dimension but string
    lengths; no variable-length strings."""
    out = []
    with netCDF4.Dataset(path) as nc:
        for a in ("Conventions", "title", "history"):
            if a not in nc.ncattrs():
                out.append(f"global attribute {a} missing")
        if "Conventions" in nc.ncattrs() and nc.Conventions != CONVENTIONS:
            out.append(f"Conventions is {nc.Conventions!r}, not {CONVENTIONS!r}")
        for dim in nc.dimensions:
            if dim not in nc.variables and not dim.startswith("string"):
                out.append(f"dimension {dim} has no coordinate variable")
        for name, var in nc.variables.items():
            attrs = set(var.ncattrs())
            if var.dtype is str or getattr(var.datatype, "__name__", "") == "VLType":
                out.append(f"{name}: variable-length string")
            if var.dtype != "S1" and var.dtype is not str and "units" not in attrs:
                out.append(f"{name}: no units")
            if not attrs & {"long_name", "standard_name"}:
                out.append(f"{name}: no long_name or standard_name")
            is_coord = name in nc.dimensions or name in " ".join(
                getattr(v, "coordinates", "") for v in nc.variables.values()).split()
            if is_coord and "_FillValue" in attrs:
                out.append(f"{name}: _FillValue on a coordinate variable")
            if name in COORD_CF:
                for key, value in COORD_CF[name].items():
                    if getattr(var, key, None) != value:
                        out.append(f"{name}: {key} is not {value!r}")
    return out
