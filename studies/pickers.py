"""The head-wave picker against ObsPy's: on the same curl traces of the paper plate (lines one,
three and five rows below the top face, receivers at 0.3-0.9 m), the arrival picked by

* envelope: compare.picks.envelope_pick, the first crossing of 10 % of the trace's clamped Hilbert
  envelope maximum (the picker every study uses);
* aic: ObsPy's aic_simple (Maeda 1985) over the trace up to its first sample at half its maximum,
  the onset at the AIC minimum;
* sta_lta: ObsPy's classic_sta_lta (STA 0.02 s, LTA 0.2 s) and trigger_onset at a ratio of 3,
  the first trigger; NaN where it never triggers;

each against the theoretical von Schmidt time x/cp + d cos(theta_c)/cs, for the MPS, the FDM o2
at the paper's spacing and the reference FDM (the paper study's runs). Synthetic traces carry no
noise before the first arrival (AIC's log-variance is then -inf at the start), so every picker
reads the trace plus seeded white noise at NOISE of the trace's peak, as a recorded trace would
carry; the envelope pick is also kept on the clean trace ("envelope_clean").
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr
from obspy.signal.trigger import aic_simple, classic_sta_lta, trigger_onset

from compare._runs import run_scene
from compare.picks import envelope_pick, head_wave_time, rotation_traces

from .common import open_result
from .paper import methods
from .sweep import Job, run_jobs
from .text import figures_of, table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

LINES = ("top_1", "top_3", "top_5")
PICKERS = ("envelope_clean", "envelope", "aic", "sta_lta")
NOISE = 1e-3
X_RANGE = (0.3, 0.9)
STA, LTA, RATIO = 0.02, 0.2, 3.0


def aic_pick(trace: np.ndarray, t: np.ndarray) -> float:
    """Onset at the minimum of aic_simple over the trace up to its first sample at half its maximum."""
    a = np.abs(trace)
    if not a.max() > 0:
        return np.nan
    end = int(np.argmax(a >= 0.5 * a.max()))
    if end < 3:
        return float(t[0])
    aic = aic_simple(np.ascontiguousarray(trace[:end + 1], dtype=np.float64))
    return float(t[int(np.nanargmin(aic[1:-1])) + 1])


def sta_lta_pick(trace: np.ndarray, t: np.ndarray) -> float:
    """The first classic STA/LTA trigger on (ratio >= RATIO); NaN if none."""
    dt = t[1] - t[0]
    nsta, nlta = max(1, round(STA / dt)), max(2, round(LTA / dt))
    if len(trace) <= nlta:
        return np.nan
    ratio = classic_sta_lta(np.ascontiguousarray(trace, dtype=np.float64), nsta, nlta)
    on = trigger_onset(ratio, RATIO, 1.0)
    return float(t[on[0][0]]) if len(on) else np.nan


def picks(ds: xr.Dataset, line: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x [receiver], theory [receiver], picks [picker, receiver]) on one line of a plate run."""
    scene = run_scene(ds)
    cp, cs = scene.material.cp(2), scene.material.cs()
    rot = rotation_traces(ds, line)
    x, z = rot.receiver_x.values, rot.receiver_z.values
    keep = (x >= X_RANGE[0]) & (x <= X_RANGE[1])
    d = np.minimum(z, scene.geometry.Lz - z)[keep]
    t = rot.trace_time.values
    traces = rot.values[keep]
    rng = np.random.default_rng(2009)
    noisy = traces + NOISE * np.abs(traces).max(axis=1, keepdims=True) * rng.standard_normal(traces.shape)
    out = [[envelope_pick(tr, t) for tr in traces]]
    out += [[f(tr, t) for tr in noisy] for f in (envelope_pick, aic_pick, sta_lta_pick)]
    return x[keep], head_wave_time(x[keep], d, cp, cs), np.array(out)


def runs(mode: str) -> list[Job]:
    return list(methods(mode).values())


def compute(outdir: Path, mode: str = "full", scheduler: str | None = None) -> xr.Dataset:
    jobs = methods(mode)
    files = run_jobs(outdir, runs(mode), scheduler)
    names = [n for n, job in jobs.items() if job in files]
    first = open_result(files[jobs[names[0]]])
    x0, _, _ = picks(first, LINES[0])
    err = np.full((len(names), len(LINES), len(PICKERS), len(x0)), np.nan)
    for i, name in enumerate(names):
        run = open_result(files[jobs[name]])
        for j, line in enumerate(LINES):
            x, theory, p = picks(run, line)
            err[i, j] = p - theory[None, :]
    med = np.nanmedian(np.abs(err), axis=3)
    worst = np.nanmax(np.abs(err), axis=3)
    missing = np.sum(~np.isfinite(err), axis=3)
    dims = ("run", "line", "picker")
    ds = xr.Dataset({"pick_error": (dims + ("receiver",), err), "median_abs_error": (dims, med),
                     "worst_abs_error": (dims, worst), "missing_picks": (dims, missing.astype(np.int32))},
                    coords={"run": names, "line": list(LINES), "picker": list(PICKERS), "receiver": np.arange(len(x0)),
                            "receiver_x": ("receiver", x0)})
    ds.pick_error.attrs.update(units="s", long_name="pick minus the theoretical head-wave time")
    ds.median_abs_error.attrs.update(units="s", long_name="median |pick - theory| over the receivers")
    ds.worst_abs_error.attrs.update(units="s", long_name="largest |pick - theory| over the receivers")
    ds.missing_picks.attrs.update(units="1", long_name="receivers without a pick")
    ds.receiver_x.attrs.update(units="m", long_name="receiver x")
    for c, long in (("run", "run"), ("line", "receiver line"), ("picker", "picker")):
        ds[c].attrs.update(long_name=long)
    ds.attrs.update(mode=mode, method=__doc__.replace("\n", " ").strip())
    return ds


def plot(ds: xr.Dataset) -> Figure:
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, ds.sizes["run"], figsize=(4.2 * ds.sizes["run"], 3.6), sharey=True, squeeze=False)
    for ax, m in zip(axes[0], ds.run.values):
        for k, p in enumerate(ds.picker.values):
            e = ds.pick_error.sel(run=m, line="top_5", picker=p)
            ax.plot(ds.receiver_x, 1e3 * e, "o-", ms=3, color=f"C{k}", label=str(p))
        ax.axhline(0, color="k", lw=0.8)
        ax.set_title(f"{m}, line top_5", fontsize=9)
        ax.set_xlabel("receiver x [m]")
    axes[0, 0].set_ylabel("pick - head-wave time [ms]")
    axes[0, -1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


# --- the study's report text: its section, findings and captions (read by report/) ---


def section(ds: xr.Dataset, findings: list[str], sections: list[dict], studies: Path) -> None:
    rows = []
    for run in ds.run.values:
        for line in ds.line.values:
            cells = []
            for p in ds.picker.values:
                at = {"run": run, "line": line, "picker": p}
                missing = int(ds.missing_picks.sel(at))
                cells.append(f"{1e3 * float(ds.median_abs_error.sel(at)):.1f} / {1e3 * float(ds.worst_abs_error.sel(at)):.1f}"
                             + (f" ({missing} missing)" if missing else ""))
            rows.append([run, line] + cells)
    ref = [r for r in ds.run.values if "reference" in str(r)]
    if ref:
        med = {p: 1e3 * ds.median_abs_error.sel(run=ref[0], picker=p).values for p in ds.picker.values}
        best = min(med, key=lambda p: float(np.nanmax(med[p])))
        findings.append("Head-wave pickers on the reference FDM's curl traces (median |pick - theory| over lines "
                        + ", ".join(ds.line.values) + "): "
                        + "; ".join(f"{p} {np.nanmin(v):.1f}-{np.nanmax(v):.1f} ms" for p, v in med.items())
                        + f". The {best} picker is the closest to the theory" + (
                            ", so the studies keep it." if best.startswith("envelope") else "."))
    sections.append(dict(id="pickers", title="The head-wave picker against ObsPy's AIC and STA/LTA",
                         text=ds.attrs.get("method", ""),
                         tables=[table(["run", "line"] + [f"{p}: median / worst |error| [ms]" for p in ds.picker.values], rows)],
                         images=figures_of(studies / "pickers")))

