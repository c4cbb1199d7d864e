"""The self-contained HTML page every mpsfdm page is: a heading, findings, sections (title, text,
tables, captioned figures) and the provenance of the code and libraries that made it."""
from __future__ import annotations

import base64
import datetime
import io
import platform
from importlib.metadata import version
from pathlib import Path

from jinja2 import Environment, FileSystemLoader

from mpsfdm.shared.schema import git_revision

LIBRARIES = ("numpy", "numba", "scipy", "xarray", "netCDF4", "matplotlib", "dask", "distributed", "obspy", "meshio")


def provenance() -> dict[str, str]:
    prov = {"python": platform.python_version(), "machine": platform.platform(), "processor": platform.machine()}
    for pkg in LIBRARIES:
        try:
            prov[pkg] = version(pkg)
        except Exception:  # an optional peer that is not installed
            prov[pkg] = "not installed"
    return prov


def png_data(fig: object, dpi: int = 90) -> str:
    """A matplotlib figure as the base64 PNG an <img> of the page embeds."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return base64.b64encode(buf.getvalue()).decode()


def render(heading: str, mode: str, findings: list[str], sections: list[dict], lead: list[dict] | None = None) -> str:
    """The page; `lead`: sections shown before the findings (the verdict matrix)."""
    env = Environment(loader=FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True)
    return env.get_template("index.html").render(
        heading=heading, mode=mode, created=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        git=git_revision(), findings=findings, sections=sections, lead=lead or [], provenance=provenance())
