"""The quick report: every study runs on coarse settings and the page has each section and figure."""
import re

import pytest

from report.__main__ import main as report_main
from studies.__main__ import STUDIES
from studies.__main__ import main as study_main


@pytest.mark.slow
def test_quick_report_has_every_section(tmp_path):
    """Runs all five studies in quick mode (in-process; tests/test_sweep.py covers the dask path),
    builds the HTML, and checks that each section and at least one embedded figure per study is
    there, plus the convergence, head-wave, stability and scheme findings."""
    for s in STUDIES:
        assert study_main([s, "--mode", "quick", "--out", str(tmp_path), "--scheduler", "serial"]) == 0
    out = tmp_path / "index.html"
    assert report_main(["--studies", str(tmp_path), "--out", str(out)]) == 0
    html = out.read_text()
    for sid in ("paper", "convergence", "speed", "stability", "variants", "provenance"):
        assert f'id="{sid}"' in html
    assert len(re.findall(r"<img src=\"data:image/png;base64,", html)) >= 6
    assert "MPS converges at order" in html
    assert "shows head wave" in html and "measured limit / documented limit" in html
    assert "Wave focusing at 1.164 s" in html and "rise from the pick" in html and "Lamb&#39;s problem" in html
    assert "tlsph" in html and "corrected" in html


def test_report_refuses_results_of_mixed_modes(tmp_path):
    """Results of the quick and the full mode are never combined into one report."""
    import xarray as xr
    for name, mode in (("paper", "quick"), ("convergence", "full")):
        (tmp_path / name).mkdir()
        xr.Dataset(attrs={"mode": mode}).to_netcdf(tmp_path / name / "result.nc")
    with pytest.raises(SystemExit, match="mix modes"):
        report_main(["--studies", str(tmp_path), "--out", str(tmp_path / "index.html")])
    assert not (tmp_path / "index.html").exists()
