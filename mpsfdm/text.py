"""The command line's text: `mpsfdm compare`'s table from compare.files.compare_files' dict."""
from __future__ import annotations


def format_text(result: dict) -> str:
    """The comparison as lines of text: the error norms per snapshot, then the trace, strain and
    head-wave measures where the runs have them."""
    lines = [f"{result['a']['solver']} ({result['a']['file']}) against {result['b']['solver']} ({result['b']['file']})",
             f"relative L2 error of u over all snapshots: {result['window_l2']:.4f}",
             "time [s]   L2(ux)   L2(uz)   max|u|   energy"]
    for k, t in enumerate(result["time"]):
        en = result["energy_norm"][k] if "energy_norm" in result else float("nan")
        lines.append(f"{t:8.4f}  {result['l2_ux'][k]:7.4f}  {result['l2_uz'][k]:7.4f}  {result['max_magnitude'][k]:7.4f}"
                     f"  {en:7.4f}")
    if "trace_l2_ux_median" in result:
        lines.append(f"receiver traces: median relative L2 misfit of ux {result['trace_l2_ux_median']:.4f}")
    if "strain_deficit_top_rows" in result:
        lines.append("strain deficit 1 - |eps_a|/|eps_b|, top rows 0..3: "
                     + ", ".join(f"{x:+.3f}" for x in result["strain_deficit_top_rows"])
                     + f"; interior {result['strain_deficit_interior']:+.3f}")
    for key in ("head_wave_a", "head_wave_b"):
        if key in result:
            hw = result[key]
            lines.append(f"head-wave picks ({key[-1]}): mean |pick - theory| = {hw['mean_abs_error_s']:.4f} s, "
                         f"head-wave/direct-P amplitude {hw['amplitude_ratio']:.3f}")
    return "\n".join(lines)
