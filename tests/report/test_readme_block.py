"""The README's generated block (report.readme) and the study registry the Makefile reads."""
import pytest
from test_matrix import _lamb

from report.readme import BEGIN, END, bench_lines, write_readme_block
from studies.lamb import matrix as lamb_matrix
from studies.registry import NAMES, make_rules


def test_the_block_states_the_results_and_their_stamp(tmp_path):
    """Between the markers the block gives the matrix verdicts and the Lamb misfits of the result
    it is given, stamped with the results' commit; text outside the markers is kept; a README
    without the markers is refused."""
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS paper": [0.32, 0.16, 0.08]})
    ds.attrs["git"] = "abc1234"
    readme = tmp_path / "README.md"
    readme.write_text(f"# top\n{BEGIN}\nold numbers\n{END}\n# bottom\n")
    write_readme_block(readme, {"lamb": ds}, lamb_matrix(ds), ["Headline: planted headline."])
    text = readme.read_text()
    assert text.startswith("# top\n") and text.endswith("# bottom\n") and "old numbers" not in text
    assert "abc1234" in text and "planted headline." in text
    assert "MPS paper: first order: not for accurate surface waves" in text
    assert "MPS paper 32 %" in text and "FDM o2 6 %" in text
    readme.write_text("# no markers\n")
    with pytest.raises(SystemExit, match="markers"):
        write_readme_block(readme, {"lamb": ds}, [], [])


def test_the_makefile_rules_list_every_study_and_its_inputs():
    """Every study listed; a study's result follows the results it reads (paper after claims), and
    speed_error, which times runs of its own side by side (studies.paired), follows every other one."""
    rules = make_rules()
    assert rules.splitlines()[0] == "STUDIES := " + " ".join(NAMES)
    assert "$(RESULTS)/paper/result.nc: $(RESULTS)/claims/result.nc\n" in rules
    (line,) = [r for r in rules.splitlines() if r.startswith("$(RESULTS)/speed_error/result.nc:")]
    assert sorted(line.split()[1:]) == sorted(f"$(RESULTS)/{n}/result.nc" for n in NAMES if n != "speed_error")


def test_the_block_states_the_bench_largest_runs_and_devito_ratios():
    """From make bench's JSON: each case's largest run that fits, with its measured memory, and
    the 3D ratios to Devito as measured, and apart from them the in-cache ceiling of the row
    kernels that bounds those ratios."""
    bench = {"git": "abc1234", "machine": {"cpu_model": "Test CPU", "cpus": 2, "memory_bytes": 24 << 30},
             "scaling": [{"solver": "fdm", "dim": 2, "size": 1.6e8, "run_rss_bytes": 6.5 * 2**30, "largest_that_fits": True},
                         {"solver": "fdm", "dim": 2, "size": 4e7, "run_rss_bytes": 1.6 * 2**30}],
             "targets": [{"figure": "FDM 3D 200^3 order 2 float32 / Devito", "measured": "1.38x (1.34-1.42)"},
                         {"figure": "FDM 3D order 2 float32: its row kernels with the fields in cache / Devito",
                          "measured": "2.78x (2.5-2.9); the wavefront reaches 0.42 of it"}]}
    lines = bench_lines(bench)
    assert lines[0] == ("- Largest runs that fit here (make bench; Test CPU, 2 CPUs, 24 GiB): FDM 2D 1.6e+08 points "
                        "(6.5 GiB).")
    assert lines[1] == ("- 3D FDM against Devito (target 2.5x; make bench at commit abc1234): 200^3 order 2 float32 "
                        "1.38x (1.34-1.42).")
    assert lines[2] == ("- What bounds those ratios: the wavefront's row kernels with every field in cache, against "
                        "Devito: order 2 float32 2.78x (2.5-2.9); the wavefront reaches 0.42 of it.")


def test_a_rewrite_without_a_bench_keeps_the_bench_lines_with_their_commit(tmp_path):
    """The study numbers are rewritten; the bench lines of the old block (which name the make-bench
    commit they came from) stay when no bench file is given, and nothing else of the old block."""
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS paper": [0.32, 0.16, 0.08]})
    readme = tmp_path / "README.md"
    bench = "- 3D FDM against Devito (target 2.5x; make bench at commit abc1234): 200^3 order 2 float32 1.10x."
    readme.write_text(f"{BEGIN}\n- **head waves**: old verdict.\n{bench}\n{END}\n")
    write_readme_block(readme, {"lamb": ds}, lamb_matrix(ds), [])
    text = readme.read_text()
    assert bench in text and "old verdict" not in text


def test_a_bench_without_devito_keeps_the_old_devito_line(tmp_path):
    """A rewrite with a bench that ran without Devito replaces the largest-runs line and keeps the
    old block's Devito line (it names the make-bench commit it came from), in the block's order."""
    ds = _lamb({"FDM o2": [0.06, 0.015, 0.00375], "MPS paper": [0.32, 0.16, 0.08]})
    readme = tmp_path / "README.md"
    devito = "- 3D FDM against Devito (target 2.5x; make bench at commit abc1234): 200^3 order 2 float32 1.10x."
    readme.write_text(f"{BEGIN}\n- Largest runs that fit here (old).\n{devito}\n{END}\n")
    bench = {"git": "def5678", "machine": {"cpu_model": "Test CPU", "cpus": 2, "memory_bytes": 24 << 30},
             "scaling": [{"solver": "fdm", "dim": 2, "size": 1.6e8, "run_rss_bytes": 6.5 * 2**30, "largest_that_fits": True}],
             "targets": []}
    write_readme_block(readme, {"lamb": ds}, lamb_matrix(ds), [], bench)
    text = readme.read_text()
    assert "(old)" not in text and "FDM 2D 1.6e+08 points" in text and devito in text
    assert text.index("Largest runs that fit here") < text.index(devito)
