"""The report's performance section, from make bench's JSON (mpsfdm.suite)."""
from __future__ import annotations

import json
from pathlib import Path

from studies.text import table as _table

from .page import png_data


def _rate(r: dict) -> tuple[float, list[float] | None]:
    if "mpts_per_s" in r:
        return r["mpts_per_s"], r.get("mpts_per_s_range")
    return r["mparticle_steps_per_s"], r.get("mparticle_steps_per_s_range")


def bench_section(bench_file: Path, findings: list[str], sections: list[dict]) -> None:
    """The performance issue's target table (mpsfdm.suite's res["targets"]), every timed run with
    the range over its repeats, and the cost per step against size."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    res = json.loads(bench_file.read_text())
    targets = res.get("targets", [])
    target_rows = [[t["figure"], t["measured"], t["target"], {True: "yes", False: "no", None: "-"}[t["met"]]]
                   for t in targets]
    rows = []
    for r in (r for r in res["runs"] if not r.get("scaling")):
        rate, rng = _rate(r)
        label = f'{r.get("order", r.get("scheme", ""))} {r.get("stepper", r.get("passes", ""))}'.strip()
        rows.append([r["solver"], r.get("dim", 2), label, r["dtype"], r.get("points", r.get("particles")), rate,
                     "" if rng is None else f"{rng[0]:.4g}-{rng[1]:.4g}", r.get("bandwidth_fraction", float("nan")),
                     r.get("jit_s"), r.get("peak_rss_mb", float("nan"))])
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for solver, n_key in (("fdm", "points"), ("mps", "particles")):
        sc = [r for r in res["runs"] if r.get("scaling") and r["solver"] == solver]
        if sc:
            ax.loglog([r[n_key] for r in sc], [r["wall_s"] / r["steps"] for r in sc], "o-",
                      label=f"{solver.upper()} 2D, float64 (2 threads)")
    ax.loglog([1e3, 1e7], [1e-5, 1e-1], "k:", label="cost proportional to size")
    ax.set_xlabel("grid points / particles")
    ax.set_ylabel("wall time per step [s]")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, which="major", alpha=0.3)
    fig.tight_layout()
    data = png_data(fig, dpi=100)
    plt.close(fig)
    aimed = [t for t in targets if t["met"] is not None]
    missed = [t for t in aimed if not t["met"]]
    findings.append(f"Performance (make bench, 2 threads, STREAM triad {res['machine']['stream_triad_gb_s']:.1f} GB/s): "
                    f"{len(aimed) - len(missed)} of {len(aimed)} targets met"
                    + (": missed " + "; ".join(f"{t['figure']} {t['measured']} (target {t['target']})" for t in missed)
                       if missed else "") + ".")
    sections.append(dict(id="performance", title="Performance (make bench)",
                         text="The performance targets, measured side by side in one make bench run (best of the "
                              "repeats, the range over the repeats in brackets; ratios against Devito take its faster "
                              "setting, default or autotuned, and give worst-against-best and best-against-worst as "
                              "the range). M/s: million grid-point updates (FDM, Devito) or particle-steps (MPS) per "
                              "second; bandwidth fraction: achieved traffic (bytes per point and step stated in "
                              "bench.json) over the STREAM triad bandwidth.",
                         tables=[_table(["figure", "measured", "target", "met"], target_rows),
                                 _table(["solver", "dim", "order/scheme", "dtype", "size", "M/s", "range over repeats",
                                         "bandwidth fraction", "JIT [s]", "peak RSS [MB]"], rows)],
                         images=[{"data": data,
                                  "caption": "Wall time per step against problem size (make bench's scaling runs): "
                                             "points on the dotted line cost the same per point; small problems sit "
                                             "above it, where thread start-up and Python overhead dominate."}]))
