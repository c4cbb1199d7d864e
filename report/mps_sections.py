"""The report's sections on the MPS in the cases the paper warns about: the cracked plate (studies/crack.py)
and the two particle layouts (studies/layouts.py)."""
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import figures_of, order_text, orders_text
from .sections import _fmt, _table


def _span(values: np.ndarray, scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    v = values[np.isfinite(values)] * scale
    return "n/a" if v.size == 0 else f"{fmt.format(v.min())} .. {fmt.format(v.max())}"


def crack_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for scene in ds.scene.values:
        for m in ds.scheme.values:
            for h in ds.spacing.values:
                at = {"scene": scene, "scheme": m, "spacing": h}
                cost = float(ds.cpu_time_s.sel(at))
                if not np.isfinite(cost):
                    continue
                err = float(ds.error_l2.sel(at))
                rows.append([str(scene).replace("_", " "), m, f"{h:g}", "reference" if not np.isfinite(err) else f"{err:.2%}",
                             _span(ds.scattered_amplitude_ratio.sel(at).values),
                             _span(ds.scattered_arrival_error.sel(at).values, 1e3, "{:+.1f}"),
                             _span(ds.tip_strain_ratio.sel(at).values), _span(ds.tip_strain_concentration.sel(at).values, 1, "{:.2f}"),
                             _fmt(cost)])
            e = ds.error_l2.sel(scene=scene, scheme=m).values
            ok = np.isfinite(e)
            if ok.any():
                self_order = float(ds.self_order.sel(scene=scene, scheme=m)) if "self_order" in ds else np.nan
                findings.append(f"Cracked plate ({str(scene).replace('_', ' ')}), {m}: L2 error against the finest FDM "
                                + ", ".join(f"{100 * x:.3g} %" for x in e[ok]) + " at h = "
                                + ", ".join(f"{h:g}" for h in ds.spacing.values[ok])
                                + f" m (order {order_text(float(ds.order.sel(scene=scene, scheme=m)))}; against itself at "
                                  f"half the spacing {order_text(self_order)}).")
    text = (ds.attrs.get("method", "") + f" Reference: FDM o2 at h = {float(ds.attrs['reference_spacing']):g} m. "
            "Ranges are over the six receivers behind the crack (scattered wave) and over the tips.")
    sections.append(dict(id="crack", title="A plate with a crack: MPS against the converged FDM", text=text,
                         tables=[_table(["scene", "method", "h [m]", "L2 error", "scattered amplitude ratio",
                                         "scattered arrival error [ms]", "tip strain ratio", "tip strain concentration",
                                         "CPU [s]"], rows)],
                         images=figures_of(studies / "crack", {"plot": "Cracked plate: L2 error against the finest FDM. "
                                           "Observed orders: " + "; ".join(
                                               f"{str(sc).replace('_', ' ')}: " + orders_text(
                                                   {str(m): float(ds.order.sel(scene=sc, scheme=m)) for m in ds.scheme.values
                                                    if np.isfinite(ds.error_l2.sel(scene=sc, scheme=m)).any()})
                                               for sc in ds.scene.values) + "."})))


def layouts_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for v in ds.variant.values:
        for lay in ds.layout.values:
            at = {"variant": v, "layout": lay}
            plate = ds.plate_error.sel(at).values
            s0 = ds.s0_worst_error.sel(at).values
            lamb = ds.lamb_misfit.sel(at).values
            fmt = lambda e: " / ".join("n/a" if not np.isfinite(x) else f"{x:.2%}" for x in e)
            rows.append([v, lay, fmt(plate), f"{float(ds.order_plate.sel(at)):.2f}", fmt(s0), f"{float(ds.order_s0.sel(at)):.2f}",
                         fmt(lamb) if np.isfinite(lamb).any() else "not run",
                         f"{float(ds.order_lamb.sel(at)):.2f}" if np.isfinite(lamb).sum() > 1 else "n/a"])
        node, cell = (ds.plate_error.sel(variant=v, layout=lay).values for lay in ("node", "cell"))
        if np.isfinite(node).all() and np.isfinite(cell).all() and node[0] < 0.5:
            order = {lay: order_text(float(ds.order_plate.sel(variant=v, layout=lay))) for lay in ("node", "cell")}
            findings.append(f"Particle layout, {v}: paper-plate L2 error node layout "
                            + ", ".join(f"{100 * x:.3g} %" for x in node) + f" (order {order['node']})"
                            + ", cell layout " + ", ".join(f"{100 * x:.3g} %" for x in cell)
                            + f" (order {order['cell']}) at l0 = "
                            + ", ".join(f"{h:g}" for h in ds.spacing.values) + " m.")
    s0 = lambda v, lay: float(ds.order_s0.sel(variant=v, layout=lay))
    pairwise = lambda v: ", ".join(f"{x:.2f}" for x in np.log2(ds.plate_error.sel(variant=v, layout="cell").values[:-1]
                                                                / ds.plate_error.sel(variant=v, layout="cell").values[1:]))
    second = [v for v in ds.variant.values if s0(v, "cell") >= 1.7]
    paper = ds.variant.values[0]
    if second:
        findings.insert(0, "Once the particle volumes tile the body (cell layout), "
                        + "; ".join(f"{v} converges at order {s0(v, 'cell'):.2f} in the S0 speed against Rayleigh-Lamb "
                                    f"(node layout {s0(v, 'node'):.2f}) and at {pairwise(v)} between successive spacings "
                                    "on the paper plate" for v in second)
                        + f". The paper's scheme stays first order in both layouts (S0 {s0(paper, 'cell'):.2f}, plate "
                          f"{float(ds.order_plate.sel(variant=paper, layout='cell')):.2f}): its first-order term is the "
                          "surface operator.")
    else:
        findings.insert(0, "No MPS variant converges at second order even when the particle volumes tile the "
                        f"body (best cell-layout S0 order {max(s0(v, 'cell') for v in ds.variant.values):.2f}).")
    hs = lambda c: ", ".join(f"{h:g}" for h in ds[c].values)
    text = (ds.attrs.get("method", "") + f" Plate spacings {hs('spacing')} m (reference: order-4 FDM at "
            f"{float(ds.attrs['reference_spacing']):g} m); strip spacings {hs('strip_spacing')} m; Lamb block spacings "
            f"{hs('lamb_spacing')} m (" + ", ".join(f"{p:.0f}" for p in ds.lamb_points_per_wavelength.values)
            + " points per wavelength).")
    sections.append(dict(id="layouts", title="Node or cell layout: how much of the MPS error is geometry", text=text,
                         tables=[_table(["variant", "layout", "plate L2 error", "order", "S0 worst |error|", "order",
                                         "Lamb surface misfit", "order"], rows)],
                         images=figures_of(studies / "layouts", {"plot": "Node layout (dashed) against cell layout (solid). "
                                           "Plate orders, node / cell: " + ", ".join(
                                               f"{v} {order_text(float(ds.order_plate.sel(variant=v, layout='node')))} / "
                                               f"{order_text(float(ds.order_plate.sel(variant=v, layout='cell')))}"
                                               for v in ds.variant.values)
                                           + "."})))
