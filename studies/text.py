"""What the studies' report text shares: number formats, tables, the figures beside a result
with their captions (each study's `section` builds its own from its data)."""
from __future__ import annotations

import base64
from pathlib import Path
from typing import Iterator

import numpy as np
import xarray as xr


def fmt(x: object) -> str:
    """A number to four digits; NaN, a value the study could not measure, as '-' (each table's
    text says why a column can be empty)."""
    if isinstance(x, (float, np.floating)):
        return f"{x:.4g}" if np.isfinite(x) else "-"
    return str(x)


def table(header: list[str], rows: list[list]) -> list[list[str]]:
    return [list(header)] + [[fmt(c) for c in r] for r in rows]


def measured(ds: xr.Dataset) -> Iterator[tuple[str, str, dict]]:
    """(scene, scheme, selector) for the combinations a convergence-like result has numbers for."""
    for sc in ds.scene.values:
        for m in ds.scheme.values:
            at = {"scene": sc, "scheme": m}
            if np.isfinite(ds.error.sel(at)).any():
                yield sc, m, at


def span(values: np.ndarray, scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    v = values[np.isfinite(values)] * scale
    return "n/a" if v.size == 0 else f"{fmt.format(v.min())} .. {fmt.format(v.max())}"


CAPTIONS = {
    "pickers/plot": "Pick minus the head-wave time along the line five rows below the top face: the envelope "
                    "threshold sits near zero, AIC and STA/LTA pick early on the precursor the schemes carry.",
    "crack/plot_scattered": "The scattered wave behind the crack (left) and the strain beyond a crack tip (right) at "
                            "the paper's spacing, against the reference FDM.",
    "mps_variants/plot": "Every MPS variant on the paper plate, side by side.",
    "mps_variants/plot_zeta": "The lsmps hyperviscosity sweep on the smooth-drive plate: error against spacing per zeta "
                              "(left) and the stable time step it allows (right); the numbers are in the table above.",
    "lamb/plot_traces": "Surface traces of each method against the exact solution; the large pulse is the Rayleigh "
                        "wave (each method's peak time error and amplitude ratio are in the table above).",
    "paper/plot_picks": "Head-wave picks on the curl traces against the head-wave line x/cp + d cos(theta_c)/cs and the "
                        "direct P line (each method's mean pick error is in the table above).",
}


def figures_of(folder: Path, captions: dict[str, str] | None = None) -> list[dict]:
    """The folder's figures, each with its caption for the page and the alt text: `captions[stem]`
    (built from the study's data by its section), else CAPTIONS, else the file name."""
    captions = captions or {}
    return [{"data": base64.b64encode(p.read_bytes()).decode(),
             "caption": captions.get(p.stem, CAPTIONS.get(f"{folder.name}/{p.stem}", f"{folder.name}: {p.stem}"))}
            for p in sorted(folder.glob("*.png"))]


def order_text(order: float) -> str:
    """An observed order to two decimals, or '-' (fewer than two spacings run) for NaN."""
    return f"{order:.2f}" if order == order else "- (one spacing)"


def orders_text(orders: dict[str, float]) -> str:
    """'A 1.97, B 0.99' from {method: order}."""
    return ", ".join(f"{m} {order_text(o)}" for m, o in orders.items())
