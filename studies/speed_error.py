"""Cost against error for every convergence run, and the cost each method needs to reach 10 %, 3 %
and 1 % error. Cost is the time loop's thread CPU time on one numba thread (studies.common: the
median of the loop's equal blocks of steps), which time-slicing by other processes on a shared
machine does not inflate the way wall time in a sweep is inflated; each cost and ratio is given
too as its runs' fastest and slowest blocks price it, and the targets' ratios re-timed side by side."""
from __future__ import annotations

import platform
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from mpsfdm.shared.timeloop import COST_BLOCKS

from . import convergence, lamb
from .common import COST_MEASURE, RANGE
from .paired import cheapest, paired_ratios, paired_text, paired_value, reached_by
from .text import figures_of, fmt, measured
from .verdicts import time_to_target

if TYPE_CHECKING:
    from matplotlib.figure import Figure

TARGETS = (0.10, 0.03, 0.01)
COSTS = {"median": "cpu_time_s", "low": "cpu_time_low_s", "high": "cpu_time_high_s"}  # studies.common.scene_cost's measures
TO_TARGET = {m: "time_to_target_s" if m == "median" else f"time_to_target_{m}_s" for m in COSTS}
STEP = "step_fraction"  # each run's time step over its solver's stable limit (studies.common.step_fraction)
# the cost-ratio targets to 1 % error of the lattice-lsmps issue (the cheapest particle scheme over the cheapest FDM)
RATIO_TARGETS = {"lamb_half_block": 5.0, "plate_s0": 4.0, "uenishi2009_smooth": 1.5}


def errors_and_costs(outdir: Path) -> xr.Dataset:
    """error and cpu_time_s [scene, scheme, spacing] of every run the convergence study measured,
    and of the Lamb study's runs (its scene, studies.lamb.SCENE: the worst peak-normalised surface misfit),
    on the union of their schemes and spacings (coarse to fine)."""
    conv = xr.load_dataset(Path(outdir) / "convergence" / "result.nc")
    parts = [conv[_measures(conv)]]
    solver = dict(zip(conv.scheme.values.tolist(), conv.solver.values.tolist()))
    lamb_file = Path(outdir) / "lamb" / "result.nc"
    if lamb_file.exists():
        lamb = xr.load_dataset(lamb_file)
        solver.update(zip(lamb.scheme.values.tolist(), lamb.solver.values.tolist()))
        parts.append(xr.Dataset({"error": lamb.worst_surface_misfit, **{c: lamb[c] for c in _measures(lamb)[1:]}})
                     .expand_dims(scene=[str(lamb.attrs["scene"])]))
    parts = [p.drop_vars([c for c in ("solver", "points_per_wavelength") if c in p.coords]) for p in parts]
    merged = xr.concat(parts, dim="scene", join="outer")
    schemes = list(dict.fromkeys(sum((p.scheme.values.tolist() for p in parts), [])))
    merged = merged.reindex(scheme=schemes, spacing=sorted(merged.spacing.values.tolist(), reverse=True))
    return merged.assign_coords(solver=("scheme", [solver[m] for m in schemes]))


def _measures(ds: xr.Dataset) -> list[str]:
    """The error, the cost measures and, where the study stored it (results from before it did not), STEP."""
    return ["error", *COSTS.values()] + ([STEP] if STEP in ds else [])


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    conv = errors_and_costs(outdir)
    shape = (conv.sizes["scene"], conv.sizes["scheme"], len(TARGETS))
    need = {m: np.full(shape, np.nan) for m in COSTS}
    extrapolated = np.zeros(shape, dtype="int8")
    for s in range(shape[0]):
        for m in range(shape[1]):
            for k, target in enumerate(TARGETS):
                for measure, var in COSTS.items():
                    need[measure][s, m, k], flag = time_to_target(conv.error[s, m].values, conv[var][s, m].values, target)
                    extrapolated[s, m, k] = max(extrapolated[s, m, k], flag)
    ds = conv[_measures(conv)].copy()
    for measure in COSTS:
        ds[TO_TARGET[measure]] = (("scene", "scheme", "target"), need[measure])
    ds["time_to_target_extrapolated"] = (("scene", "scheme", "target"), extrapolated)
    ds = ds.assign_coords(target=list(TARGETS))
    ds.time_to_target_s.attrs.update(units="s", long_name="cost to reach the target error",
                                     method="log-log interpolation of cost against error between the two runs "
                                            "that bracket the target, else a log-log extrapolation beyond the finest "
                                            "run (time_to_target_extrapolated = 1)")
    for measure in ("low", "high"):
        ds[TO_TARGET[measure]].attrs.update(units="s", long_name=f"cost to reach the target error, {RANGE[measure]}")
    ds.time_to_target_extrapolated.attrs.update(units="1", long_name="1: extrapolated beyond the finest run, not measured")
    ds.error.attrs.setdefault("units", "1")
    ds.error.attrs.setdefault("long_name", "error of the run (each scene's own measure, see method)")
    ds.attrs.update(mode=mode, cost_measure=COST_MEASURE, machine=f"{platform.machine()}, {platform.processor() or '?'}, "
                    f"{platform.platform()}", threads=1)
    jobs = {**convergence.ladder_jobs(mode), **{(lamb.SCENE, m, h): j for (m, h), j in lamb.jobs(mode).items() if h != "block"}}
    paired = paired_ratios(ds, tuple(RATIO_TARGETS), jobs, outdir, mode)
    return ds if paired is None else ds.merge(paired)


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8.4, 4.8))
    markers = dict(zip(ds.scene.values, "osv^DPX*"))
    colours = {m: f"C{i}" for i, m in enumerate(ds.scheme.values)}
    for sc in ds.scene.values:
        for m in ds.scheme.values:
            e, c = ds.error.sel({"scene": sc, "scheme": m}).values, ds.cpu_time_s.sel({"scene": sc, "scheme": m}).values
            ok = np.isfinite(e) & np.isfinite(c)
            if ok.any():
                ax.loglog(c[ok], e[ok], markers[sc] + "-", color=colours[m], ms=5, lw=1)
    for t in ds.target.values:
        ax.axhline(t, color="0.7", lw=0.6, ls=":")
    handles = [plt.Line2D([], [], color=colours[m], lw=2, label=str(m)) for m in ds.scheme.values]
    handles += [plt.Line2D([], [], color="0.3", marker=markers[sc], ls="", label=str(sc)) for sc in ds.scene.values]
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), title="colour: method; marker: scene",
              title_fontsize=7)
    ax.set_xlabel("time loop CPU time on one thread [s]")
    ax.set_ylabel("error (each scene's measure; dotted: the 10/3/1 % targets)")
    ax.set_title("Cost against error, every run of the convergence and Lamb studies", fontsize=9)
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = [[sc, m] + [("~" + fmt(x) + " (extrapolated)") if flag else fmt(x)
                       for x, flag in zip(ds.time_to_target_s.sel(at).values, ds.time_to_target_extrapolated.sel(at).values)]
            for sc, m, at in measured(ds)]
    for sc, m, at in measured(ds):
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
    steps = step_fractions(ds)
    if steps:
        text += " Each method's time step, over its own stable limit, on these runs: " + "; ".join(steps) + "."
    text += paired_text(ds)
    ranges = ratio_ranges(ds)
    ratio_rows = [[sc, m] + [f"{x} ({span})" if span else x for x, span in zip(r, ranges[sc][m])]
                  for sc, per in ratios.items() for m, r in per.items()]
    moves = [hi / lo - 1 for per in ratio_values(ds).values() for v in per.values() for r, lo, hi, f in zip(*v) if np.isfinite(r) and not f]
    if moves:
        findings.append(f"Between the repeats of every run's loop (its {COST_BLOCKS} equal blocks of steps, the fastest against "
                        f"the slowest), each measured cost ratio (none extrapolated) moves by {min(moves):.1%} to {max(moves):.1%} "
                        f"from its low to its high end (median {float(np.median(moves)):.1%}); the ratios' tables give each one's range.")
    caption = ("Error against cost: lower left is better. " + (f"To {ds.target.values[-1]:.0%} the particle schemes cost, "
               "in multiples of the cheapest FDM: " + " | ".join(said) + "." if said else ""))
    judged = target_rows(ds)
    if judged:
        findings.append(f"Cost-ratio targets to {ds.target.values[-1]:.0%}: " + "; ".join(f"{r[0]} {r[2]} against at most {r[3]}: "
                                                                                   f"{r[4]}" for r in judged[1:]) + ".")
        bounds = miss_bounds(ds)
        if bounds:
            findings.append("What bounds each target missed: " + "; ".join(bounds) + ".")
    sections.append(dict(id="speed", title="Speed against error (Pareto)", text=text,
                         tables=[[["scene", "scheme"] + [f"CPU time to {t:.0%} [s]" for t in ds.target.values]] + rows,
                                 [["scene", "MPS scheme"] + [f"cost to {t:.0%} / the FDM's (range between repeats)"
                                                             for t in ds.target.values]] + ratio_rows] + ([judged] if judged else []),
                         images=figures_of(studies / "speed_error", {"plot": caption})))


PAPER_SCHEMES = ("MPS", "MPS paper")  # the paper's scheme as the convergence and Lamb studies name it


def headline(ds: xr.Dataset, ratios: dict[str, dict[str, list[str]]]) -> str:
    """The report's headline: per scene, the particle scheme cheapest to the finest target and
    its cost over the FDM's, beside the paper scheme's."""
    k, values = len(ds.target.values) - 1, ratio_values(ds)
    parts = []
    for sc, per in ratios.items():
        best = cheapest(ds, sc, "mps", k)
        if best is None:
            continue
        paper = next((m for m in PAPER_SCHEMES if m in per and m != best), None)
        ratio, _, _, flag, span = judged_ratio(ds, sc, best, values[sc][best], k)
        said = f"{'~' if flag else ''}{ratio:.3g}x ({span})" if np.isfinite(ratio) else "-"
        parts.append(f"{sc}: {best} {said}"
                     + (f" (the paper's scheme {per[paper][k]})" if paper else ""))
    return (f"Headline: to reach {ds.target.values[k]:.0%} error the cheapest particle scheme costs, in multiples of the "
            "cheapest FDM's CPU time on the same scene (~: extrapolated beyond the finest run), " + "; ".join(parts) + ".")


def ratio_values(ds: xr.Dataset) -> dict[str, dict[str, tuple[np.ndarray, ...]]]:
    """{scene: {MPS scheme: (ratio, low, high, extrapolated) per target}}: cost to each target over
    the cheapest FDM's (NaN where either is not reached; extrapolated where either is), and the
    ratio with the MPS runs priced by their fastest block and the FDM's by its slowest, and the
    reverse (how far it moves between the loops' repeated blocks), for the scenes both solvers ran."""
    out = {}
    for sc in ds.scene.values:
        cost = lambda m, measure="median": ds[TO_TARGET[measure]].sel(scene=sc, scheme=m).values
        flag = lambda m: ds.time_to_target_extrapolated.sel(scene=sc, scheme=m).values.astype(bool)
        (fdm, costs), (mps, _) = reached_by(ds, sc, "fdm"), reached_by(ds, sc, "mps")
        if not fdm or not mps:
            continue
        # the cheapest FDM per target; a target no FDM reached stays NaN (and prints '-')
        pick = np.argmin(np.where(np.isfinite(costs), costs, np.inf), axis=0)
        best = {measure: np.take_along_axis(np.stack([cost(m, measure) for m in fdm]), pick[None], 0)[0]
                for measure in COSTS if TO_TARGET[measure] in ds}
        best_flag = np.stack([flag(m) for m in fdm])[pick, np.arange(len(pick))]
        out[str(sc)] = {}
        for m in mps:
            ratio = cost(m) / best["median"]
            ends = (cost(m, "low") / best["high"], cost(m, "high") / best["low"]) if "low" in best else (ratio, ratio)
            # an extrapolated cost moves with the slope the two finest runs give it, so the ends can cross
            out[str(sc)][str(m)] = (ratio, np.fmin(*ends), np.fmax(*ends), flag(m) | best_flag)
    return out


def target_rows(ds: xr.Dataset) -> list[list[str]]:
    """The cost-ratio targets (RATIO_TARGETS) judged on the cheapest particle scheme to the finest
    target error, with the range between repeats: met at every repeat (the slowest blocks' ratio
    meets it), met at the median only, missed at the median, or missed at every repeat; a header
    row first, nothing when no target's scene was run."""
    values, k = ratio_values(ds), len(ds.target.values) - 1
    rows = []
    for sc, limit in RATIO_TARGETS.items():
        reached = {m: v for m, v in values.get(sc, {}).items() if np.isfinite(v[0][k])}
        if not reached:
            continue
        m = min(reached, key=lambda q: reached[q][0][k])
        ratio, low, high, flag, span = judged_ratio(ds, sc, m, reached[m], k)
        verdict = ("met at every repeat" if high <= limit else "met at the median, not at every repeat" if ratio <= limit
                   else "missed at every repeat" if low > limit else "missed at the median, met at the fastest repeats")
        rows.append([sc, m, ("~" if flag else "") + f"{ratio:.3g}x ({span})", f"{limit:g}x", verdict])
    return [["scene", "cheapest MPS scheme", f"cost to {ds.target.values[k]:.0%} / the FDM's (range)", "target", "verdict"]] + rows \
        if rows else []


def judged_ratio(ds: xr.Dataset, sc: str, m: str, value: tuple[np.ndarray, ...], k: int) -> tuple[float, float, float, bool, str]:
    """(ratio, lowest, highest, extrapolated, the range in words) of scheme m's cost ratio to
    target k on scene sc: from the side-by-side re-timing where it was made (studies.paired: the
    median and the ends over its rounds), else from the sweep (value: ratio_values' entry, the
    range between the loops' blocks)."""
    paired = paired_value(ds, sc, m) if k == ds.sizes["target"] - 1 else None
    ratio, low, high, flag = (v[k] for v in value)
    if paired is None:
        return ratio, low, high, bool(flag), f"{low:.3g}-{high:.3g} between repeats"
    mid, lo, hi, rounds = paired
    return mid, lo, hi, bool(flag), f"{lo:.3g}-{hi:.3g} over {rounds} side-by-side re-timings; the sweep's {ratio:.3g}x"


def miss_bounds(ds: xr.Dataset) -> list[str]:
    """What bounds each cost-ratio target missed at the median: at the spacings where the cheapest
    particle scheme and the FDM cheapest to the finest target both ran, the range of their runs'
    cost ratio at equal spacing and of their error ratio, and which of the two exceeds the target:
    the cost at equal spacing alone, or it with the finer spacing a larger error needs."""
    values, k, out = ratio_values(ds), len(ds.target.values) - 1, []
    for row in target_rows(ds)[1:]:
        sc, m, limit = row[0], row[1], RATIO_TARGETS[row[0]]
        if judged_ratio(ds, sc, m, values[sc][m], k)[0] <= limit:
            continue
        f = cheapest(ds, sc, "fdm", k)
        e = ds.error.sel(scene=sc, scheme=[m, f]).values
        c = ds.cpu_time_s.sel(scene=sc, scheme=[m, f]).values
        both = np.isfinite(e).all(0) & np.isfinite(c).all(0)
        if not both.any():
            continue
        cost, err = c[0, both] / c[1, both], e[0, both] / e[1, both]
        why = ("its cost at equal spacing alone exceeds the target" if cost.min() > limit else
               "its cost at equal spacing and the finer spacing its larger error needs together exceed the target"
               if err.min() > 1 else "its cost at equal spacing bounds the ratio")
        out.append(f"{sc} (target {limit:g}x): at the {both.sum()} spacings both ran "
                   f"({fmt(float(ds.spacing.values[both].max()))}-{fmt(float(ds.spacing.values[both].min()))} m), "
                   f"{m}'s run costs {cost.min():.2g}-{cost.max():.2g}x the {f}'s and its error is "
                   f"{err.min():.2g}-{err.max():.2g}x the FDM's: {why}")
    return out


def step_fractions(ds: xr.Dataset) -> list[str]:
    """'scheme low-high' of each scheme's runs' time step over its stable limit (nothing when the
    runs did not record it)."""
    if STEP not in ds:
        return []
    out = []
    for m in ds.scheme.values:
        f = ds[STEP].sel(scheme=m).values
        f = f[np.isfinite(f)]
        if f.size:
            lo, hi = f"{f.min():.2f}", f"{f.max():.2f}"
            out.append(f"{m} {lo}" + (f"-{hi}" if hi != lo else ""))
    return out


def cost_ratios(ds: xr.Dataset) -> dict[str, dict[str, list[str]]]:
    """{scene: {MPS scheme: [cost to each target over the cheapest FDM's, '~' when either is
    extrapolated, '-' when either is not reached]}} for the scenes that both solvers ran."""
    return {sc: {m: ["-" if not np.isfinite(r) else ("~" if f else "") + f"{r:.3g}x" for r, f in zip(v[0], v[3])]
                 for m, v in per.items()} for sc, per in ratio_values(ds).items()}


def ratio_ranges(ds: xr.Dataset) -> dict[str, dict[str, list[str]]]:
    """As cost_ratios, each ratio's range between repeats ('low-high', ratio_values)."""
    return {sc: {m: ["" if not np.isfinite(r) else f"{lo:.3g}-{hi:.3g}" for r, lo, hi in zip(*v[:3])]
                 for m, v in per.items()} for sc, per in ratio_values(ds).items()}
