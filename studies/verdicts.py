"""The verdict matrix's cells: for one case and one method, the error at the paper's resolution,
the observed order, the points per wavelength that 3 % and 1 % need, the CPU cost against the
FDM, and a verdict in words, each computed from a study's result by the rules below (each study's
`matrix(ds)` gives its cells; the report lays them out)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .common import loglog_order

TARGETS = (0.03, 0.01)
LEVELS = ("trust", "caution", "avoid", "none")  # a cell's level, green to grey
TRUST_ORDER = 1.5      # an observed order below this is called first order
TRUST_PPW = 40.0       # a method that needs more points per wavelength for 3 % is not recommended at that accuracy
PAPER_SPACING = 0.01   # m: the paper's particle spacing
FLOOR_FACTOR = 2.0     # errors within this factor of a measure's floor are not fitted for an order


@dataclass(frozen=True)
class Cell:
    """One case and method. error: at the paper's resolution (what it measures in `measure`);
    order: observed order (NaN: `order_note` says why); ppw: {target: (points per wavelength,
    extrapolated)} or None (why in `ppw_note`); cost_ratio: CPU time against the FDM (what cost in
    `cost_note`); verdict, level (one of LEVELS) and the section id."""

    case: str
    method: str
    error: float
    measure: str
    order: float
    order_note: str
    ppw: dict
    ppw_note: str
    cost_ratio: float
    cost_note: str
    verdict: str
    level: str
    section: str


def target_runs(error: np.ndarray, cost: np.ndarray, target: float) -> tuple[np.ndarray, bool]:
    """(indices, extrapolated): the runs (coarse to fine) the cost to `target` is read from, as
    time_to_target reads it: the first run with error <= target and the run before it, or that run
    alone when it is the coarsest or no dearer than the one before; otherwise the finest two runs
    when they still improve (extrapolated); otherwise none."""
    ok = np.flatnonzero(np.isfinite(error) & np.isfinite(cost) & (error > 0))
    e, t = error[ok], cost[ok]
    hit = np.flatnonzero(e <= target)
    if hit.size:
        k = hit[0]
        return (ok[[k]] if k == 0 or t[k] <= t[k - 1] else ok[[k - 1, k]]), False
    if e.size >= 2 and e[-1] < e[-2] and t[-1] > t[-2]:
        return ok[-2:], True
    return ok[:0], False


def time_to_target(error: np.ndarray, cost: np.ndarray, target: float) -> tuple[float, bool]:
    """(cost, extrapolated), runs coarse to fine: the log-log interpolation of cost against error
    between the first run with error <= target and the run before it (the coarsest run's cost when
    it already reaches the target), so that the cost moves smoothly with the errors instead of
    jumping by a level's cost ratio (8x in 2D) when an error crosses the target; otherwise, when
    the finest two runs still improve, the log-log extrapolation along their segment (flagged);
    otherwise NaN (target_runs picks the runs)."""
    runs, extrapolated = target_runs(error, cost, target)
    if runs.size == 0:
        return float("nan"), False
    if runs.size == 1:
        return float(cost[runs[0]]), False
    (e0, e1), (t0, t1) = error[runs], cost[runs]
    return float(t0 * (target / e0) ** (np.log(t1 / t0) / np.log(e1 / e0))), extrapolated


def ppw_for(ppw: np.ndarray, error: np.ndarray, target: float) -> tuple[float, bool] | None:
    """Points per wavelength for `target` (ppw ascending): log-log interpolation between the two
    levels that bracket it; beyond the finest level the extrapolation along the finest two levels'
    slope (flagged); None when the finest levels do not improve."""
    ok = np.isfinite(error) & (error > 0)
    q, e = ppw[ok], error[ok]
    if q.size == 0:
        return None
    if e[0] <= target:
        return float(q[0]), False
    for k in range(1, q.size):
        if e[k] <= target:
            s = np.log(e[k] / e[k - 1]) / np.log(q[k] / q[k - 1])
            return float(q[k - 1] * (target / e[k - 1]) ** (1 / s)), False
    if q.size >= 2 and e[-1] < e[-2]:
        s = np.log(e[-1] / e[-2]) / np.log(q[-1] / q[-2])
        return float(q[-1] * (target / e[-1]) ** (1 / s)), True
    return None


def verdict(order: float, ppw: dict, what: str) -> tuple[str, str]:
    """(words, level) from the order and the points per wavelength for 3 % and 1 %."""
    p3 = ppw.get(TARGETS[0])
    if p3 is None:
        return f"avoid for {what}: does not reach {TARGETS[0]:.0%} on the ladder", "avoid"
    need = math.ceil(p3[0] - 1e-9)
    p1 = ppw.get(TARGETS[1])
    if p1 is not None and not p1[1] and p1[0] <= TRUST_PPW:  # both targets measured on the ladder: the order is moot
        return f"trust at >= {need} points per wavelength", "trust"
    first = np.isfinite(order) and order < TRUST_ORDER
    if first:
        low = "first order" if order < 1.25 else f"order {order:.2f}"
        if need > TRUST_PPW or p1 is None or p1[0] > 2 * TRUST_PPW:
            return f"{low}: not for accurate {what}", "avoid"
        return f"{low}: usable at >= {need} points per wavelength", "caution"
    if need > TRUST_PPW:
        return f"needs >= {need} points per wavelength for {TARGETS[0]:.0%}", "caution"
    return f"trust at >= {need} points per wavelength", "trust"


def ladder_cell(case: str, method: str, spacings: np.ndarray, errors: np.ndarray, cpu: np.ndarray, wavelength: float,
                fdm_cost: float, measure: str, what: str, section: str, mode: str, floor: float = 0.0) -> Cell:
    """A cell from a ladder of runs (spacings coarse to fine): the error at the paper's spacing
    (else the coarsest run), the fitted order, points per wavelength for each target, the cost to
    3 % over the cheapest FDM's (`fdm_cost`). `floor`: the smallest error the measure itself can
    resolve; levels within FLOOR_FACTOR of it are left out of the order (an order fitted to errors
    on the floor means nothing), and with fewer than two levels above it the cell says so."""
    spacings, errors, cpu = (np.asarray(a, float) for a in (spacings, errors, cpu))
    ok = np.isfinite(errors)
    if not ok.any():
        return empty_cell(case, method, "not run in this study", section)
    h, e, c = spacings[ok], errors[ok], cpu[ok]
    at = int(np.argmin(np.abs(h - PAPER_SPACING)))
    ppw = wavelength / h
    above = e >= FLOOR_FACTOR * floor
    order = loglog_order(h[above], e[above]) if above.sum() >= 2 else np.nan
    order_note = "" if np.isfinite(order) else (
        f"at the measure's floor ({floor:.2%}) on {int((~above).sum())} of {len(e)} spacings" if floor > 0 and (~above).any()
        else f"one spacing in {mode} mode" if mode != "full" else "one spacing")
    targets = {t: ppw_for(ppw, e, t) for t in TARGETS}
    targets = {t: v for t, v in targets.items() if v is not None}
    cost, flag = time_to_target(e, c, TARGETS[0])
    ratio = cost / fdm_cost if np.isfinite(cost) and np.isfinite(fdm_cost) and fdm_cost > 0 else np.nan
    words, level = verdict(order, targets, what) if ok.sum() >= 2 else (
        f"{'within' if e[at] <= TARGETS[0] else 'beyond'} {TARGETS[0]:.0%} at h = {h[at]:g} m ({order_note})",
        "caution" if e[at] > TARGETS[0] else "trust")
    return Cell(case, method, float(e[at]), f"{measure}, h = {h[at]:g} m", order, order_note, targets,
                "not reached on the ladder", ratio,
                "~extrapolated " * flag + f"CPU to {TARGETS[0]:.0%} over the cheapest FDM's" if np.isfinite(ratio)
                else "the FDM or this method does not reach 3 %", words, level, section)


def empty_cell(case: str, method: str, why: str, section: str) -> Cell:
    return Cell(case, method, np.nan, why, np.nan, why, {}, why, np.nan, why, f"- ({why})", "none", section)


MATRIX_METHODS = {"FDM o2": "FDM o2", "FDM o4": "FDM o4", "MPS": "MPS paper", "MPS paper": "MPS paper", "MPS lsmps": "MPS lsmps"}


def ladder_cells(case: str, err: np.ndarray, cpu: np.ndarray, schemes: list[str], solvers: list[str],
                 spacings: np.ndarray, wavelength: float, measure: str, what: str, section_id: str, mode: str,
                 floor: float = 0.0) -> list[Cell]:
    """The matrix cells of one case from error and cost [scheme, spacing] (coarse to fine); `floor`
    as in ladder_cell."""
    fdm = [time_to_target(err[i], cpu[i], TARGETS[0])[0] for i, s in enumerate(solvers) if s == "fdm"]
    fdm_cost = float(np.nanmin(fdm)) if fdm and np.isfinite(fdm).any() else np.nan
    return [ladder_cell(case, MATRIX_METHODS[m], spacings, err[i], cpu[i], wavelength, fdm_cost, measure, what,
                        section_id, mode, floor) for i, m in enumerate(schemes) if m in MATRIX_METHODS]
