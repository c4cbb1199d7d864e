"""Captions and the headline that state a result are built from the data they describe: a planted
contradicting result changes them (each study's `section`)."""
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from studies.absorbing import section as absorbing_section
from studies.crack import section as crack_section
from studies.speed_error import cost_ratios, target_rows
from studies.speed_error import section as speed_section


def _figure(folder: Path) -> None:
    """A plot.png in folder, for the section to caption."""
    folder.mkdir(exist_ok=True)
    fig = Figure()
    fig.add_subplot().plot([0, 1])
    fig.savefig(folder / "plot.png")


def _speed(costs: dict[str, list[float]]) -> xr.Dataset:
    """A speed_error result on one scene with the given costs to 10/3/1 % per scheme."""
    schemes = list(costs)
    need = np.array([costs[m] for m in schemes], float)[None]
    return xr.Dataset({"time_to_target_s": (("scene", "scheme", "target"), need),
                       "time_to_target_extrapolated": (("scene", "scheme", "target"), np.zeros_like(need, dtype="int8")),
                       "error": (("scene", "scheme", "spacing"), np.full((1, len(schemes), 1), 0.05))},
                      coords={"scene": ["lamb_block"], "scheme": schemes, "target": [0.1, 0.03, 0.01], "spacing": [0.01],
                              "solver": ("scheme", ["fdm" if m.startswith("FDM") else "mps" for m in schemes])})


def test_the_headline_states_the_measured_cost_ratios(tmp_path: Path):
    """The headline (cost to 1 %), a finding and the speed figure's caption (10/3/1 %) give each MPS
    scheme's cost over the cheapest FDM's; changing one measured cost changes all three."""
    _figure(tmp_path / "speed_error")
    for lsmps_cost, ratio in ((100.0, "100x"), (7.0, "7x")):
        findings, sections = [], []
        speed_section(_speed({"FDM o2": [0.5, 1.0, 2.0], "FDM o4": [0.2, 0.5, 1.0], "MPS lsmps": [1.0, 10.0, lsmps_cost]}),
                      findings, sections, tmp_path)
        headline = findings[0]
        assert headline.startswith("Headline:") and f"lamb_block: MPS lsmps {ratio}" in headline, headline
        assert any(f"MPS lsmps 5x/20x/{ratio}" in f for f in findings[1:])
        assert f"MPS lsmps 5x/20x/{ratio}" in sections[0]["images"][0]["caption"]


def test_a_target_no_fdm_reaches_prints_a_dash(tmp_path: Path):
    """A target that no FDM reached (NaN cost for every FDM, as on the smoke mode's coarse
    ladders) gives '-' for it; the other targets keep their ratios (it raised 'All-NaN slice')."""
    ds = _speed({"FDM o2": [0.5, 1.0, np.nan], "FDM o4": [0.2, np.nan, np.nan], "MPS lsmps": [1.0, 10.0, 40.0]})
    assert cost_ratios(ds) == {"lamb_block": {"MPS lsmps": ["5x", "10x", "-"]}}


def test_the_ratios_range_between_repeats_is_stated(tmp_path: Path):
    """Each ratio's range between repeats: the MPS cost priced by its runs' fastest blocks over the
    FDM's by its slowest, and the reverse. MPS 10 s (9-12), cheapest FDM 2 s (1.8-2.5) to 1 %: 5x
    with 3.6-6.67 in the ratio table and the headline, and a finding of how far the ratios move;
    on Lamb's half block the issue's 5x target is judged on that range (met at every repeat, at
    the median only, missed at the median, missed at every repeat)."""
    _figure(tmp_path / "speed_error")
    ds = _speed({"FDM o4": [0.2, 0.5, 2.0], "MPS lsmps": [1.0, 4.0, 10.0]})
    for measure, scale in (("low", {"FDM o4": 0.9, "MPS lsmps": 0.9}), ("high", {"FDM o4": 1.25, "MPS lsmps": 1.2})):
        ds[f"time_to_target_{measure}_s"] = ds.time_to_target_s * xr.DataArray([scale[m] for m in ds.scheme.values],
                                                                                  dims="scheme", coords={"scheme": ds.scheme})
    findings, sections = [], []
    speed_section(ds, findings, sections, tmp_path)
    assert "MPS lsmps 5x (3.6-6.67 between repeats)" in findings[0], findings[0]
    assert ["lamb_block", "MPS lsmps", "5x (3.6-6.67)", "8x (5.76-10.7)", "5x (3.6-6.67)"] in sections[0]["tables"][1]
    assert any("each measured cost ratio (none extrapolated) moves by 85.2% to 85.2%" in f for f in findings)
    # the target on Lamb's half block (at most 5x): judged with the range
    for mps_cost, verdict in ((10.0, "met at the median, not at every repeat"), (20.0, "missed at every repeat"),
                              (7.0, "met at every repeat"), (12.0, "missed at the median, met at the fastest repeats")):
        lamb = ds.copy(deep=True).assign_coords(scene=["lamb_half_block"])
        for var in ("time_to_target_s", "time_to_target_low_s", "time_to_target_high_s"):
            lamb[var].loc[dict(scheme="MPS lsmps", target=0.01)] *= mps_cost / 10.0
        rows = target_rows(lamb)
        assert rows[1][:2] == ["lamb_half_block", "MPS lsmps"] and rows[1][3:] == ["5x", verdict], rows


def test_the_crack_caption_states_the_measured_orders(tmp_path: Path):
    """The cracked-plate figure's caption quotes each method's order from the result; a planted
    order shows up in it (the former fixed caption said 'about second order' for a measured 1.27)."""
    _figure(tmp_path / "crack")
    shape = (1, 2, 2)
    nan = np.full(shape + (1,), np.nan)
    for order in (1.27, 0.57):
        ds = xr.Dataset({"cpu_time_s": (("scene", "scheme", "spacing"), np.ones(shape)),
                         "error_l2": (("scene", "scheme", "spacing"), np.array([[[0.02, 0.01], [0.04, 0.03]]])),
                         "order": (("scene", "scheme"), np.array([[1.0, order]])),
                         **{v: (("scene", "scheme", "spacing", "k"), nan) for v in
                            ("scattered_amplitude_ratio", "scattered_arrival_error", "tip_strain_ratio", "tip_strain_concentration")}},
                        coords={"scene": ["crack_notch"], "scheme": ["FDM o2", "MPS lsmps"], "spacing": [0.01, 0.005]},
                        attrs={"reference_spacing": 0.000625})
        findings, sections = [], []
        crack_section(ds, findings, sections, tmp_path)
        caption = sections[0]["images"][0]["caption"]
        assert f"FDM o2 1.00, MPS lsmps {order:.2f}" in caption, caption


def test_absorbing_verdicts_follow_the_reflections(tmp_path):
    """The absorbing section's finding and caption read the reflections at the MPS default width:
    below every bound they say "met"; a planted 1.5 % P reflection turns the finding into "bound
    missed for P" and appears in the caption."""
    _figure(tmp_path / "absorbing")
    cases = ["P", "S", "Rayleigh"]

    def section(p_reflection):
        R = np.full((2, 3, 2), 0.001)
        R[0, 0, 1] = p_reflection
        ds = xr.Dataset({"reflection": (("scheme", "case", "width"), R), "cpu_time_s": (("scheme", "width"), np.ones((2, 2))),
                         "bound": (("case",), [0.01, 0.01, 0.02])},
                        coords={"scheme": ["MPS paper", "FDM o2"], "case": cases, "width": [10, 41],
                                "solver": ("scheme", ["mps", "fdm"]), "width_wavelengths": ("width", [0.4, 1.75])},
                        attrs={"mps_default_width": 41, "spacing": 0.025})
        findings, sections = [], []
        absorbing_section(ds, findings, sections, tmp_path)
        return findings[0], sections[0]["images"][0]["caption"]

    finding, _ = section(0.005)
    assert "met" in finding and "P 0.50 %" in finding
    finding, caption = section(0.015)
    assert "bound missed for P" in finding and "P 1.50 %" in caption
