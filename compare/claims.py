"""The measures behind the paper's three claims about MPS (Uenishi 2009, sec. 3) on one run of the
paper plate, for the claims study's ladders: head-wave picks per line and the head wave itself
(the curl in a window around its arrival, on times every run samples), the late-time focusing
ratio, the top-row strain norm on the paper grid's nodes, and the energy kept after the drive."""
from __future__ import annotations

import numpy as np
import xarray as xr

from ._runs import run_scene
from .focusing import PAPER_TIME, focusing
from .gci import ladder_estimate
from .picks import head_wave_picks, head_wave_time, rotation_traces, shows_head_wave
from .strain import row_strain_norm

LINES = ("top_1", "top_3", "top_5")
FOCUS_SHORTFALL = 0.15   # the focusing is "too little" when the ratio falls this far below the reference's
STRAIN_SHORTFALL = 0.03  # the surface strain is "underestimated" when the top-row norm falls this far below it
CLAIMS = ("misses head waves", "too little focusing", "underestimated surface strain")  # claims_of's keys
PAPER_GRID_X = np.round(np.arange(101) * 0.01, 10)  # the paper's 101 columns: nodes of every level of a nested ladder
PAPER_GRID_Z = np.round(np.arange(20) * 0.01, 10)  # its 20 rows
HEAD_WAVE_X = (0.3, 0.9)  # m: the receivers whose head wave is measured (compare.picks.head_wave_picks' default)


def head_wave_window(ds: xr.Dataset, lines: tuple[str, ...] = LINES, step: float | None = None) -> np.ndarray:
    """The head wave itself, for a ladder: the curl traces (rotation_traces) of the receivers with x
    in HEAD_WAVE_X on each line, at the times k * step (default the paper's time step, 0.5 x 0.01 m
    / cp: every run of a ladder at courant 0.5 samples them), zero outside the window from a quarter
    of the drive's period before the head-wave time x/cp + d cos(theta_c)/cs to half a period after
    it; flattened. Its difference between two runs, over its norm, is the head wave's error."""
    scene = run_scene(ds)
    cp, cs = scene.material.cp(2), scene.material.cs()
    period = next(b.wavelet.resolved_period(cp) for _, b in scene.edges() if b.kind == "driven")
    step = 0.5 * 0.01 / cp if step is None else step
    times = np.arange(int(ds.trace_time.values[-1] / step + 1e-9) + 1) * step
    k = np.rint(times / float(ds.trace_time[1] - ds.trace_time[0])).astype(int)
    if np.abs(ds.trace_time.values[k] - times).max() > 1e-6 * step:
        raise ValueError(f"the run does not sample every {step:.6g} s; run it at courant 0.5 or give the step")
    out = []
    for line in lines:
        rot = rotation_traces(ds, line)
        x, z = rot.receiver_x.values, rot.receiver_z.values
        keep = (x >= HEAD_WAVE_X[0] - 1e-9) & (x <= HEAD_WAVE_X[1] + 1e-9)
        t_hw = head_wave_time(x[keep], np.minimum(z[keep], scene.geometry.Lz - z[keep]), cp, cs)
        inside = (times[None, :] >= t_hw[:, None] - period / 4) & (times[None, :] <= t_hw[:, None] + period / 2)
        out.append(np.where(inside, rot.values[keep][:, k], 0.0).ravel())
    return np.concatenate(out)


def claim_measures(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Per run: pick error, rise lag, head/P amplitude and shown flag per line (LINES); the top_5
    rise lag; the head wave (head_wave_window); the focusing ratio; the top-row strain norm on the
    paper grid's nodes."""
    scene = run_scene(ds)
    cp, cs = scene.material.cp(2), scene.material.cs()
    picks = [head_wave_picks(ds, line) for line in LINES]
    return {"pick_error": np.array([float(p.mean_abs_error) for p in picks]),
            "line_rise_lag": np.array([float(p.median_rise_lag) for p in picks]),
            "amplitude_ratio": np.array([float(p.amplitude_ratio) for p in picks]),
            "shows_head_wave": np.array([shows_head_wave(p, cp, cs) for p in picks], "int8"),
            "rise_lag": np.array(float(picks[-1].median_rise_lag)),
            "head_wave": head_wave_window(ds),
            "focus_ratio": np.array(float(focusing(ds).ratio)),
            "top_strain": np.array(row_strain_norm(ds, scene.geometry.Lz, PAPER_GRID_X))}


def energy_kept(ds: xr.Dataset, time: float = PAPER_TIME) -> float:
    """E(time) / E(the first sample after every drive has ended) of kinetic + strain energy: 1 for a
    run that conserves the energy the drive put in (its edges do no work once it holds still)."""
    scene = run_scene(ds)
    cp = scene.material.cp(scene.dim)
    end = max(b.wavelet.end_time(cp) for _, b in scene.edges() if b.kind == "driven")
    t = ds.energy_time.values
    E = (ds.kinetic_energy + ds.strain_energy).values
    after = np.flatnonzero(t >= end)
    if not after.size or time < t[after[0]]:
        return np.nan
    return float(E[int(np.argmin(np.abs(t - time)))] / E[after[0]])


def reference_ladder(runs: list[xr.Dataset], measures: tuple[str, ...], formal_order: float
                     ) -> tuple[list[dict], xr.Dataset]:
    """(claim_measures of each run, their ladder): per measure the value on every level (its norm for
    an array: the head wave; runs coarse to fine, refinement ratio 2), the observed order and Xing &
    Stern's band of the finest level
    (compare.gci.ladder_estimate), and the observed order of the displacement field on the paper
    grid's nodes over the snapshots (exact times on every level)."""
    values = [claim_measures(r) for r in runs]
    estimates = {m: ladder_estimate([np.atleast_1d(v[m]) for v in values], 2.0, formal_order) for m in measures}
    grid = {"x": PAPER_GRID_X, "z": PAPER_GRID_Z}
    fields = [np.concatenate([r[c].sel(grid, method="nearest").values.ravel() for c in ("ux", "uz")]) for r in runs]
    out = xr.Dataset({"reference_value": (("measure", "level"), np.array([[float(np.linalg.norm(v[m])) for v in values]
                                                                          for m in measures])),
                      "reference_order": (("measure",), np.array([estimates[m].order for m in measures])),
                      "reference_band": (("measure",), np.array([estimates[m].band for m in measures])),
                      "reference_gci": (("measure",), np.array([estimates[m].gci_fine for m in measures])),
                      "reference_field_order": ((), ladder_estimate(fields, 2.0, formal_order).order)},
                     coords={"measure": list(measures)})
    return values, out


def case_errors(values: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> np.ndarray:
    """The errors of one run's claim_measures against the reference's: the head wave's relative L2
    difference, the focusing ratio's |relative difference|, and the top-row strain norm's
    1 - S / S_ref (signed: positive where the run underestimates it)."""
    hw = np.linalg.norm(values["head_wave"] - ref["head_wave"]) / np.linalg.norm(ref["head_wave"])
    return np.array([hw, abs(float(values["focus_ratio"]) / float(ref["focus_ratio"]) - 1),
                     1 - float(values["top_strain"]) / float(ref["top_strain"])])


def claims_of(shown_everywhere: np.ndarray, focus_ratio: np.ndarray, top_strain: np.ndarray,
              ref: dict[str, float]) -> dict[str, np.ndarray]:
    """Per claim, whether the paper's claim holds for runs with these measures: the head wave missed
    on one of the lines, the focusing ratio FOCUS_SHORTFALL below the reference's, the top-row
    strain norm STRAIN_SHORTFALL below it."""
    return dict(zip(CLAIMS, (np.asarray(shown_everywhere) == 0,
                             1 - np.asarray(focus_ratio) / ref["focus_ratio"] > FOCUS_SHORTFALL,
                             1 - np.asarray(top_strain) / ref["top_strain"] > STRAIN_SHORTFALL)))


def no_longer_from(hs: np.ndarray, holds: np.ndarray) -> float | None:
    """The coarsest spacing from which the claim fails at every finer spacing run, or None."""
    fails = [h for k, h in enumerate(hs) if np.all(holds[k:] == 0)]
    return float(fails[0]) if fails else None
