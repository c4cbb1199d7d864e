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


def _cases(scaling: list[dict]) -> dict[str, list[dict]]:
    """The scaling rows per case ("FDM 2D", "MPS 2D lsmps", ...), in size order."""
    out: dict[str, list[dict]] = {}
    for r in scaling:
        out.setdefault(f"{r['solver'].upper()} {r['dim']}D {r.get('scheme', '')}".strip(), []).append(r)
    return out


def scaling_rows(scaling: list[dict]) -> list[list]:
    return [[case, f"{r['size']:.3g}", f"{r['rate_per_s'] / 1e6:.3g}", f"{r['run_rss_bytes'] / 2**20:.0f}",
             f"{r['estimate_bytes'] / 2**20:.0f}", f"{r['estimate_bytes'] / r['run_rss_bytes']:.2f}",
             "largest that fits" if r.get("largest_that_fits") else r.get("stopped", "")]
            for case, rs in _cases(scaling).items() for r in rs]


def _scaling_figure(res: dict) -> list[dict]:
    """The cost per step and the run memory against size, as the section's image; none without a
    scaling table (a bench file written before the table had one): empty axes would say nothing."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scaling = res.get("scaling", [])
    if not scaling:
        return []
    fig, (ax, am) = plt.subplots(1, 2, figsize=(10, 4))
    for i, (case, rs) in enumerate(_cases(scaling).items()):
        size = [r["size"] for r in rs]
        ax.loglog(size, [1e9 / r["rate_per_s"] for r in rs], "o-", color=f"C{i}", label=case)
        am.loglog(size, [r["run_rss_bytes"] / 2**20 for r in rs], "o-", color=f"C{i}", label=f"{case}: measured")
        am.loglog(size, [r["estimate_bytes"] / 2**20 for r in rs], "x:", color=f"C{i}")
    caches = res["machine"].get("caches")
    if caches:  # where one point's state outgrows each cache, for the FDM 2D's 5 float64 fields
        for name in ("l2", "l3"):
            ax.axvline(caches[name] / 40, color="0.6", ls="--", lw=0.8)
            ax.annotate(f"{name.upper()} / 40 B", (caches[name] / 40, ax.get_ylim()[1]), fontsize=7, va="top")
    ax.set_xlabel("grid points / particles")
    ax.set_ylabel("wall time per point (particle) step [ns]")
    ax.legend(fontsize=7)
    am.set_xlabel("grid points / particles")
    am.set_ylabel("run memory [MiB] (x: the work estimate)")
    am.legend(fontsize=6)
    for a in (ax, am):
        a.grid(True, which="major", alpha=0.3)
    fig.tight_layout()
    data = png_data(fig, dpi=100)
    plt.close(fig)
    return [{"data": data,
             "caption": "Left: wall time per point (particle) step against size (float64, the bench's threads), each "
                        "size in a fresh process (dashed: where 40 bytes a point outgrow this machine's L2 and L3). "
                        "Right: each run's memory (rise of peak RSS) and the work guard's estimate (x) against size."}]


def bench_section(bench_file: Path, findings: list[str], sections: list[dict]) -> None:
    """The performance issue's target table (mpsfdm.suite's res["targets"]), every timed run with
    the range over its repeats, and the cost per step against size."""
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
    m = res["machine"]
    caches = m.get("caches", {})
    machine_rows = [[k, v] for k, v in (
        ("CPU", m.get("cpu_model", "-")), ("logical CPUs", m.get("cpus", "-")), ("threads in the bench", m.get("threads", "-")),
        ("memory [GiB]", f"{m['memory_bytes'] / 2**30:.1f}" if "memory_bytes" in m else "-"),
        ("caches (L1d / L2 / L3, shared by)", f"{caches['l1d'] >> 10} KiB / {caches['l2'] >> 10} KiB / {caches['l3'] >> 20} MiB, "
         f"{caches['l3_shared_by']} CPUs (read from {caches['source']})" if caches else "- (not recorded by this bench)"),
        ("STREAM triad [GB/s]", f"{m['stream_triad_gb_s']:.1f}"))]
    machine_rows += [[f"{k} version", v] for k, v in m.get("versions", {}).items()]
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
                                         "bandwidth fraction", "JIT [s]", "peak RSS [MB]"], rows),
                                 _table(["case", "size", "M/s (this machine)", "run memory [MiB]", "estimate [MiB]",
                                         "estimate / memory", "note"], scaling_rows(res.get("scaling", []))),
                                 _table(["machine (absolute rates are this machine's; the targets are ratios)", ""],
                                        machine_rows)],
                         images=_scaling_figure(res)))
