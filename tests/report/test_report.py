"""The report from the smoke mode's runs (the smallest that fill every section, figure and verdict
cell; the quick mode is `make report REPORT=quick`): the page has each section, figure and cell."""
import base64
import importlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from html.parser import HTMLParser

import matplotlib.pyplot as plt
import pytest
import xarray as xr
from browser import browser_problems, require_browser

from mpsfdm.shared.cf import cf_problems
from report.__main__ import main as report_main
from report.page import render
from report.performance import bench_section
from studies.common import cached_path, plot_functions
from studies.prefetch import report_runs
from studies.registry import NAMES as STUDIES
from studies.sweep import requests_path
from studies.verdicts import LEVELS

# the studies in waves of parallel processes after the prefetch computed their runs: speed_error
# reads the convergence and lamb studies' results
STUDY_WAVES = (("convergence", "lamb", "claims"), ("mps_variants", "layouts", "absorbing", "error_budget", "stability", "crack",
                                         "paper", "pickers", "speed_error"))


def run_studies(out, mode: str = "smoke") -> None:
    """The report's runs in one sweep (`python -m studies.prefetch`, as make report does, here in one
    process: with a dask cluster the test took 4 min 49 s of CPU against 3 min 40 s in one process,
    the same wall time alone, and the suite's cores are shared; tests/studies/test_sweep.py covers
    the dask path), then every
    study of STUDY_WAVES as `python -m studies` processes, as many at a time as there are cores and
    each on one numba thread, each wave after the one before; a failure is reported with the
    study's output."""
    assert sorted(s for w in STUDY_WAVES for s in w) == sorted(STUDIES)
    prefetch = subprocess.run([sys.executable, "-m", "studies.prefetch", "--mode", mode, "--out", str(out), "--scheduler", "serial"],
                              capture_output=True, text=True)
    assert prefetch.returncode == 0, prefetch.stdout[-3000:] + prefetch.stderr[-3000:]
    for wave in STUDY_WAVES:
        pending, running = list(wave), []
        while pending or running:
            while pending and len(running) < (os.cpu_count() or 1):
                s = pending.pop(0)
                running.append((s, subprocess.Popen([sys.executable, "-m", "studies", s, "--mode", mode, "--out", str(out),
                                                     "--scheduler", "serial"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                    env={**os.environ, "NUMBA_NUM_THREADS": "1"})))
            s, proc = running.pop(0)
            log = proc.communicate()[0].decode(errors="replace")
            assert proc.returncode == 0, f"study {s} failed:\n{log[-3000:]}"


@pytest.mark.slow
@pytest.mark.long
def test_smoke_report_has_every_section_figure_and_cell(tmp_path):
    """Runs every study in smoke mode (the report's runs in one sweep, studies.prefetch, then
    the studies as `python -m studies` processes, one per core), checks that the prefetch computed
    every run any study read (a study's `runs` that left one out fails here), builds the HTML, and
    checks that each section is there with every figure its study plots (one per plot* function), that
    every study with verdicts gives a cell per case and method with a verdict in words and a
    level, plus the convergence, head-wave, stability and scheme findings; every result file keeps
    the CF rules (mpsfdm.shared.cf), and the page its structure rules (page_problems) and renders
    in headless Chromium with every image loaded, no network request and nothing wider than the
    window (tests/helpers/browser.py)."""
    run_studies(tmp_path)
    # the prefetch computed every run a study read: none computed by a study's own sweep
    prefetched = {cached_path(tmp_path, j.solver, j.scene, j.config, j.overrides, j.half).name for j in report_runs("smoke")}
    read = {f for s in STUDIES if requests_path(tmp_path, s).exists() for f in json.loads(requests_path(tmp_path, s).read_text())}
    assert read and read <= prefetched, sorted(read - prefetched)
    figures = 0
    for s in STUDIES:
        assert cf_problems(tmp_path / s / "result.nc") == [], s
        mod = importlib.import_module(f"studies.{s}")
        plots = plot_functions(mod)
        assert len(list((tmp_path / s).glob("*.png"))) == len(plots), s
        figures += len(plots)
        if hasattr(mod, "matrix"):
            cells = mod.matrix(xr.load_dataset(tmp_path / s / "result.nc"))
            assert cells and all(c.verdict and c.level in LEVELS for c in cells), s
            assert len({(c.case, c.method) for c in cells}) == len(cells), s
    out = tmp_path / "index.html"
    assert report_main(["--studies", str(tmp_path), "--out", str(out)]) == 0
    html = out.read_text()
    for sid in ("paper", "convergence", "lamb", "crack", "layouts", "speed", "stability", "variants", "absorbing", "provenance"):
        assert f'id="{sid}"' in html
    assert len(re.findall(r"<img src=\"data:image/png;base64,", html)) >= figures
    assert "MPS converges at order" in html
    assert "shows head wave" in html and "measured limit / documented limit" in html
    assert "Wave focusing at 1.164 s" in html and "rise from the pick" in html and "Lamb&#39;s problem" in html
    assert "tlsph" in html and "corrected" in html
    assert page_problems(html) == []
    require_browser()
    assert browser_problems(out, screenshot=tmp_path / "page.png") == []


def test_report_refuses_results_of_mixed_modes(tmp_path):
    """Results of the quick and the full mode are never combined into one report."""
    for name, mode in (("paper", "quick"), ("convergence", "full")):
        (tmp_path / name).mkdir()
        xr.Dataset(attrs={"mode": mode}).to_netcdf(tmp_path / name / "result.nc")
    with pytest.raises(SystemExit, match="mix modes"):
        report_main(["--studies", str(tmp_path), "--out", str(tmp_path / "index.html")])
    assert not (tmp_path / "index.html").exists()


def page_problems(html: str) -> list[str]:
    """Structure rules of the report page: every figure is an embedded PNG (no network request:
    no http(s) or protocol-relative address anywhere) with alt text and a caption; every table row
    has as many cells as its header; section ids are unique."""

    class Page(HTMLParser):
        def __init__(self):
            super().__init__()
            self.problems, self.ids, self.rows, self.figures, self.captions = [], [], [], 0, 0
            self.cells = None

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            for k, v in attrs:
                if v and (v.startswith(("http://", "https://", "//"))):
                    self.problems.append(f"<{tag} {k}={v[:40]}>: an external address")
            if tag == "img":
                src = a.get("src", "")
                if not src.startswith("data:image/png;base64,"):
                    self.problems.append("an image that is not an embedded PNG")
                elif base64.b64decode(src.split(",", 1)[1])[:8] != b"\x89PNG\r\n\x1a\n":
                    self.problems.append("an embedded image that is not a PNG")
                if not a.get("alt", "").strip():
                    self.problems.append("an image without alt text")
            if tag == "figure":
                self.figures += 1
            if tag == "figcaption":
                self.captions += 1
            if tag == "table":
                self.rows.append([])
            if tag == "tr":
                self.cells = 0
            if tag in ("td", "th") and self.cells is not None:
                self.cells += 1
            if "id" in a:
                self.ids.append(a["id"])

        def handle_endtag(self, tag):
            if tag == "tr" and self.rows:
                self.rows[-1].append(self.cells)
                self.cells = None

    p = Page()
    p.feed(html)
    out = list(p.problems)
    out += [f"table {k}: rows of {sorted(set(r))} cells" for k, r in enumerate(p.rows) if len(set(r)) > 1]
    out += ["figures without captions"] * (p.figures != p.captions)
    out += [f"duplicate id {i}" for i in {i for i in p.ids if p.ids.count(i) > 1}]
    return out


def test_page_structure_rules_see_what_they_check():
    """The page rules pass on a rendered page with a table and a captioned figure, and each rule
    fails on a page that breaks it (an external image, a missing alt, a short row)."""


    buf = io.BytesIO()
    plt.figure(figsize=(1, 1)).savefig(buf, format="png")
    png = base64.b64encode(buf.getvalue()).decode()
    section = dict(id="s", title="S", text="t", tables=[[["a", "b"], ["1", "2"]]], images=[{"data": png, "caption": "look"}])
    html = render("t", "quick", ["f"], [section])
    assert page_problems(html) == []
    assert page_problems(html.replace(f"data:image/png;base64,{png}", "https://example.org/x.png"))
    assert page_problems(html.replace('alt="look"', 'alt=""'))
    assert page_problems(html.replace("<td>2</td>", ""))


def test_performance_section_shows_every_target_and_each_miss(tmp_path):
    """The performance section reads make bench's JSON: one table row per target with its measured
    value and whether it is met, the runs with their repeat ranges, and a finding that names every
    missed target (a met one, or a figure measured without a target, is not named)."""

    runs = [{"solver": "fdm", "dim": 3, "order": 2, "stepper": "two-pass", "dtype": "float64", "points": 8000000,
             "mpts_per_s": 85.0, "mpts_per_s_range": [80.0, 85.0], "jit_s": 0.1, "wall_s": 1.0, "steps": 10},
            {"solver": "mps", "dim": 2, "scheme": "paper", "passes": "lattice", "dtype": "float32", "particles": 200704,
             "mparticle_steps_per_s": 40.0, "mparticle_steps_per_s_range": [35.0, 40.0], "jit_s": 0.1}]
    targets = [{"figure": "FDM 3D 200^3 order 2 float64 / Devito", "measured": "1.04x (1.0-1.1)", "target": ">= 2.5x",
                "met": False},
               {"figure": "MPS 2D, best of float32/float64", "measured": "40.0 M", "target": ">= 30 M", "met": True},
               {"figure": "MPS float32 accuracy cost", "measured": "0.7 %", "target": "measured", "met": None}]
    f = tmp_path / "bench.json"
    f.write_text(json.dumps({"machine": {"stream_triad_gb_s": 20.0}, "runs": runs, "targets": targets}))
    findings, sections = [], []
    bench_section(f, findings, sections)
    tables = sections[0]["tables"]
    assert [r[0] for r in tables[0][1:]] == [t["figure"] for t in targets]
    assert [r[3] for r in tables[0][1:]] == ["no", "yes", "-"]
    assert tables[1][2][6] == "35-40"
    assert "1 of 2 targets met" in findings[0] and "FDM 3D 200^3" in findings[0] and "MPS 2D" not in findings[0]
    assert "accuracy" not in findings[0]


def _tiny_page(tmp_path, edit=lambda html, png: html):


    buf = io.BytesIO()
    plt.figure(figsize=(2, 1)).savefig(buf, format="png")
    png = base64.b64encode(buf.getvalue()).decode()
    section = dict(id="s", title="S", text="some text to read", tables=[[["a", "b"], ["1", "2"]]],
                   images=[{"data": png, "caption": "look"}])
    f = tmp_path / "page.html"
    f.write_text(edit(render("t", "quick", ["a finding"], [section]), png))
    return f


def test_browser_check_sees_what_a_reader_would():
    """Headless Chromium (tests/helpers/browser.py) passes a rendered page with a table and a captioned
    figure, and flags each planted fault: an image fetched from the network, an embedded image
    that does not decode, and a line wider than the window (tables scroll in their own box)."""
    require_browser()
    with tempfile.TemporaryDirectory() as d:
        tmp = __import__("pathlib").Path(d)
        assert browser_problems(_tiny_page(tmp)) == []
        net = browser_problems(_tiny_page(tmp, lambda h, png: h.replace(f"data:image/png;base64,{png}",
                                                                        "http://example.invalid/x.png")))
        assert any(p.startswith("network request") for p in net) and any(p.startswith("image does not") for p in net)
        bad = browser_problems(_tiny_page(tmp, lambda h, png: h.replace(png, png[:40] + "AAAA" + png[-40:])))
        assert any(p.startswith("image does not load") for p in bad)
        wide = browser_problems(_tiny_page(tmp, lambda h, png: h.replace("some text to read", "x" * 3000)))
        assert any(p.startswith("content") for p in wide), wide
