"""The report's speed-against-error section and its headline: each particle scheme's CPU time to
10, 3 and 1 % error over the cheapest FDM's on the same scene (studies/speed_error.py)."""
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import figures_of
from .sections import _fmt, _measured


def speed_section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = [[sc, m] + [("~" + _fmt(x) + " (extrapolated)") if flag else _fmt(x)
                       for x, flag in zip(ds.time_to_target_s.sel(at).values, ds.time_to_target_extrapolated.sel(at).values)]
            for sc, m, at in _measured(ds)]
    for sc, m, at in _measured(ds):
        if sc == "uenishi2009_smooth":
            x, flag = ds.time_to_target_s.sel(at).values, ds.time_to_target_extrapolated.sel(at).values
            findings.append(f"Cost to reach 10/3/1 % on the smooth-drive plate, {m}: "
                            + " / ".join(("~" if f else "") + f"{v:.3g}" for v, f in zip(x, flag))
                            + " s CPU (~: extrapolated beyond the finest run).")
    ratios = cost_ratios(ds)
    pct = "/".join(f"{t:.0%}" for t in ds.target.values)
    said = [f"{sc}: " + "; ".join(f"{m} {'/'.join(r)}" for m, r in per.items()) for sc, per in ratios.items()]
    if ratios:
        findings.insert(0, headline(ds, ratios))
        findings.append(f"CPU time to reach {pct} error, as a multiple of the cheapest FDM's on the same scene "
                        "(~: extrapolated beyond the finest run; -: not reached) - " + " | ".join(said) + ".")
    text = (f"Cost: {ds.attrs.get('cost_measure', '?')}; machine: {ds.attrs.get('machine', '?')}, "
            f"{ds.attrs.get('threads', '?')} thread. " + ds.time_to_target_s.attrs.get("method", ""))
    ratio_rows = [[sc, m] + r for sc, per in ratios.items() for m, r in per.items()]
    caption = ("Error against cost: lower left is better. " + (f"To {ds.target.values[-1]:.0%} the particle schemes cost, "
               "in multiples of the cheapest FDM: " + " | ".join(said) + "." if said else ""))
    sections.append(dict(id="speed", title="Speed against error (Pareto)", text=text,
                         tables=[[["scene", "scheme"] + [f"CPU time to {t:.0%} [s]" for t in ds.target.values]] + rows,
                                 [["scene", "MPS scheme"] + [f"cost to {t:.0%} / the FDM's" for t in ds.target.values]] + ratio_rows],
                         images=figures_of(studies / "speed_error", {"plot": caption})))


PAPER_SCHEMES = ("MPS", "MPS paper")  # the paper's scheme as the convergence and Lamb studies name it


def headline(ds: xr.Dataset, ratios: dict[str, dict[str, list[str]]]) -> str:
    """The report's headline: per scene, the particle scheme cheapest to the finest target and
    its cost over the FDM's, beside the paper scheme's."""
    k = len(ds.target.values) - 1
    parts = []
    for sc, per in ratios.items():
        cost = {m: float(ds.time_to_target_s.sel(scene=sc, scheme=m, target=ds.target.values[k])) for m in per}
        reached = [m for m in per if np.isfinite(cost[m])]
        if not reached:
            continue
        best = min(reached, key=cost.get)
        paper = next((m for m in PAPER_SCHEMES if m in per and m != best), None)
        parts.append(f"{sc}: {best} {per[best][k]}" + (f" (the paper's scheme {per[paper][k]})" if paper else ""))
    return (f"Headline: to reach {ds.target.values[k]:.0%} error the cheapest particle scheme costs, in multiples of the "
            "cheapest FDM's CPU time on the same scene (~: extrapolated beyond the finest run), " + "; ".join(parts) + ".")


def cost_ratios(ds: xr.Dataset) -> dict[str, dict[str, list[str]]]:
    """{scene: {MPS scheme: [cost to each target over the cheapest FDM's, '~' when either is
    extrapolated, '-' when either is not reached]}} for the scenes that both solvers ran."""
    out = {}
    for sc in ds.scene.values:
        cost = lambda m: ds.time_to_target_s.sel(scene=sc, scheme=m).values
        flag = lambda m: ds.time_to_target_extrapolated.sel(scene=sc, scheme=m).values.astype(bool)
        fdm = [m for m in ds.scheme.values if str(ds.solver.sel(scheme=m).values) == "fdm" and np.isfinite(cost(m)).any()]
        mps = [m for m in ds.scheme.values if str(ds.solver.sel(scheme=m).values) == "mps" and np.isfinite(cost(m)).any()]
        if not fdm or not mps:
            continue
        best = np.nanmin(np.stack([cost(m) for m in fdm]), axis=0)
        best_flag = np.stack([flag(m) for m in fdm])[np.nanargmin(np.stack([cost(m) for m in fdm]), axis=0),
                                                      np.arange(len(best))]
        out[str(sc)] = {str(m): ["-" if not (np.isfinite(c) and np.isfinite(b)) else ("~" if f or bf else "") + f"{c / b:.3g}x"
                                 for c, b, f, bf in zip(cost(m), best, flag(m), best_flag)] for m in mps}
    return out
