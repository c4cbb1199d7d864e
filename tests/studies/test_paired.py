"""The side-by-side re-timing of the cost ratios (studies.paired): each round re-times the runs a
ratio is read from, one after the other, so a drift of the machine's speed between rounds, or
between the sweep's moments, leaves the ratio alone."""
import json

import numpy as np
import xarray as xr

from studies import paired, speed_error
from studies.sweep import Job

H = np.array([0.0125, 0.00625, 0.003125])
ERROR = 0.05 * (H / H[0]) ** 2          # 5, 1.25, 0.31 %: 1 % lies between the second and third runs
BASE = (H[0] / H) ** 3                  # an FDM run's cost, 1, 8, 64 s
TRUE_RATIO = 4.0                        # the particle runs cost 4x at equal spacing and error
DRIFT = (1.0, 1.6, 0.7)                 # the machine's speed in each round


def _ladder(tmp_path, sweep_mps_factor):
    """A constructed convergence result: FDM o2 and MPS lsmps on Lamb's half block, equal errors,
    the MPS priced by the sweep at `sweep_mps_factor` times the FDM's cost (a slow moment)."""
    cpu = np.stack([BASE, sweep_mps_factor * BASE])
    conv = xr.Dataset({"error": (("scene", "scheme", "spacing"), np.stack([ERROR, ERROR])[None]),
                       **{v: (("scene", "scheme", "spacing"), cpu[None]) for v in speed_error.COSTS.values()}},
                      coords={"scene": ["lamb_half_block"], "scheme": ["FDM o2", "MPS lsmps"], "spacing": H,
                              "solver": ("scheme", ["fdm", "mps"])})
    (tmp_path / "convergence").mkdir(exist_ok=True)
    conv.to_netcdf(tmp_path / "convergence" / "result.nc")
    return speed_error.compute(tmp_path, "smoke")  # no run files in tmp_path: nothing re-timed here


def test_rounds_re_time_the_bracketing_runs_in_turn_and_cancel_the_drift(tmp_path, monkeypatch):
    """The sweep priced the MPS runs at 8x (a slow moment); each of three rounds re-times the four
    runs 1 % is read from (both methods at 6.25 and 3.125 mm, never the 12.5 mm run), in the same
    order, the machine's speed drifting 0.7-1.6x between rounds, one of them the scene's upper half
    (half the loop, which counts twice as in the sweep): every round's ratio is the true 4x (to
    rounding), so the target of 5x is met at every repeat where the sweep's 8x missed it.
    Reference: the constructed costs, not the code under test."""
    ds = _ladder(tmp_path, 8.0)
    jobs = {("lamb_half_block", m, float(h)): Job(s, "lamb_half_block", {"scheme": m, "spacing": float(h)})
            for m, s in (("FDM o2", "fdm"), ("MPS lsmps", "mps")) for h in H}
    calls = []

    def fake_run(solver, scene, config, overrides, half):
        calls.append((solver, config["spacing"]))
        rnd = (len(calls) - 1) // 4
        cost = BASE[list(H).index(config["spacing"])] * DRIFT[rnd] * (TRUE_RATIO if solver == "mps" else 1.0)
        if solver == "mps" and config["spacing"] == H[2]:  # the scene's upper half: half the loop, counted twice
            return xr.Dataset(attrs={"cpu_time_s": cost / 2, "study_key": json.dumps([solver, scene, config, {}, "upper half"])})
        return xr.Dataset(attrs={"cpu_time_s": cost, "study_key": json.dumps([solver, scene, config, {}])})

    monkeypatch.setattr(paired, "solve_run", fake_run)
    monkeypatch.setattr(paired, "cached_run_ok", lambda path: True)
    monkeypatch.setitem(paired.REPEATS, "smoke", len(DRIFT))
    out = paired.paired_ratios(ds, ("lamb_half_block",), jobs, tmp_path, "smoke")
    assert calls == [("fdm", H[1]), ("fdm", H[2]), ("mps", H[1]), ("mps", H[2])] * len(DRIFT)
    assert np.allclose(out.paired_ratio.values, TRUE_RATIO, rtol=1e-12), out.paired_ratio.values
    assert str(out.paired_runs.values[0]) == "FDM o2 at 6.25, 3.125 mm; MPS lsmps at 6.25, 3.125 mm"
    ds = ds.merge(out)
    (row,) = speed_error.target_rows(ds)[1:]
    assert row[2].startswith("4x (4-4 over 3 side-by-side re-timings; the sweep's 8x)") and row[4] == "met at every repeat", row
    assert not speed_error.miss_bounds(ds)


def test_nothing_is_re_timed_that_the_sweep_did_not_run(tmp_path, monkeypatch):
    """Without the sweep's run files in the study folder (or without a job for a run) no run is
    made and the study keeps the sweep's ratio, whose verdict the target rows then state."""
    ds = _ladder(tmp_path, 8.0)
    monkeypatch.setattr(paired, "solve_run", lambda *a: (_ for _ in ()).throw(AssertionError("re-timed")))
    jobs = {("lamb_half_block", m, float(h)): Job("fdm", "lamb_half_block", {"spacing": float(h)})
            for m in ("FDM o2", "MPS lsmps") for h in H}
    assert paired.paired_ratios(ds, ("lamb_half_block",), jobs, tmp_path, "full") is None
    monkeypatch.setattr(paired, "cached_run_ok", lambda path: True)
    assert paired.paired_ratios(ds, ("lamb_half_block",), {}, tmp_path, "full") is None
    (row,) = speed_error.target_rows(ds)[1:]
    assert row[2].startswith("8x (") and "between repeats" in row[2] and row[4] == "missed at every repeat", row


def test_drawn_ladders_keep_the_true_ratio_in_every_round(tmp_path, monkeypatch):
    """24 drawn ladders (seed 7): 3-5 spacings halving from 1-2 cm, both methods' errors of one
    drawn order 1-4 from a drawn coarsest error (so 1 % falls at the coarsest run, between two runs,
    or beyond the finest, extrapolated), the particle runs R = 0.3-8x the FDM's cost at each
    spacing, the sweep's particle costs off by 0.3-3x, each run drawn as the whole scene or its
    upper half (half the loop), 2-5 rounds with the machine's speed drawn 0.5-2x for each round:
    every round's ratio is R (to 1e-9). Coverage: each of the three placements of the
    target is drawn at least twice (asserted). Reference: the drawn R, not the code under test."""
    rng = np.random.default_rng(7)
    placed = {"coarsest": 0, "bracketed": 0, "extrapolated": 0}
    monkeypatch.setattr(paired, "cached_run_ok", lambda path: True)
    for case in range(24):
        n = int(rng.integers(3, 6))
        h = rng.uniform(0.01, 0.02) / 2.0 ** np.arange(n)
        order, e0 = rng.uniform(1, 4), 10 ** rng.uniform(-2.3, 0)
        err = e0 * (h / h[0]) ** order
        placed["coarsest" if err[0] <= 0.01 else "bracketed" if err[-1] <= 0.01 else "extrapolated"] += 1
        ratio, off, rounds = 10 ** rng.uniform(np.log10(0.3), np.log10(8)), 10 ** rng.uniform(-0.5, 0.5), int(rng.integers(2, 6))
        half = {(s, float(x)): bool(rng.integers(2)) for s in ("fdm", "mps") for x in h}
        base = dict(zip(map(float, h), (h[0] / h) ** 3))
        cpu = np.stack([(h[0] / h) ** 3, off * ratio * (h[0] / h) ** 3])
        conv = xr.Dataset({"error": (("scene", "scheme", "spacing"), np.stack([err, err])[None]),
                           **{v: (("scene", "scheme", "spacing"), cpu[None]) for v in speed_error.COSTS.values()}},
                          coords={"scene": ["lamb_half_block"], "scheme": ["FDM o2", "MPS lsmps"], "spacing": h,
                                  "solver": ("scheme", ["fdm", "mps"])})
        folder = tmp_path / str(case)
        (folder / "convergence").mkdir(parents=True)
        conv.to_netcdf(folder / "convergence" / "result.nc")
        ds = speed_error.compute(folder, "smoke")
        jobs = {("lamb_half_block", m, float(x)): Job(s, "lamb_half_block", {"spacing": float(x)})
                for m, s in (("FDM o2", "fdm"), ("MPS lsmps", "mps")) for x in h}
        drift, seen = rng.uniform(0.5, 2.0, rounds), []

        def fake_run(solver, scene, config, overrides, is_half):
            rnd = seen.count((solver, config["spacing"]))  # this run's round: how often it ran before
            seen.append((solver, config["spacing"]))
            cost = base[config["spacing"]] * drift[rnd] * (ratio if solver == "mps" else 1.0)
            if half[(solver, config["spacing"])]:
                return xr.Dataset(attrs={"cpu_time_s": cost / 2, "study_key": json.dumps([solver, scene, config, {}, "upper half"])})
            return xr.Dataset(attrs={"cpu_time_s": cost, "study_key": json.dumps([solver, scene, config, {}])})

        monkeypatch.setattr(paired, "solve_run", fake_run)
        monkeypatch.setitem(paired.REPEATS, "smoke", rounds)
        out = paired.paired_ratios(ds, ("lamb_half_block",), jobs, folder, "smoke")
        assert out is not None and out.sizes["repeat"] == rounds, case
        assert np.allclose(out.paired_ratio.values, ratio, rtol=1e-9), (case, out.paired_ratio.values, ratio)
    assert min(placed.values()) >= 2, placed
