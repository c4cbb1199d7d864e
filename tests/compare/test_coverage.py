"""Coverage of verify's error band over generated exact cases (tests/helpers/exact_cases.py):
Lamb's line load on free blocks at drawn Poisson's ratios, periods and load positions off the
nodes, with receivers off the nodes, and plane P pulses of drawn widths and materials, each run
through `mpsfdm verify` for FDM o2, FDM o4, MPS paper and lsmps. The truth is the exact solution
(compare.exact), which shares nothing with the solvers or the estimates."""
import pytest
from exact_cases import corpus, coverage, table

from mpsfdm.ladder import DEFAULT_METHODS


@pytest.mark.slow
def test_the_band_holds_the_true_error_on_generated_cases(tmp_path):
    """A small drawn corpus (seed 11: a compact Lamb case, two plane pulses) on the three-level
    ladder 10 / 20 / 40 points per wavelength (verify --levels 3: its three-level asymptotic rule
    and band; the fourth level's path is the full corpus's and tests/cli/test_ladder.py's): every
    (case, method, quantity) pair has its finest level's true error inside the error band, and
    every pair that verify calls asymptotic has its estimate within 2x of the truth (the issue's
    95 % is every pair at this size; measured: 18 of 20 pairs asymptotic, all 20 held). The larger
    drawn set is `make coverage`'s (`test_the_band_holds_on_the_full_corpus`)."""
    pairs = coverage(corpus(11, 1, 2, compact=True), list(DEFAULT_METHODS), tmp_path, budget=150.0, levels=3)
    asym = [p for p in pairs if p.asymptotic]
    assert len(asym) >= 6, table(pairs)
    assert all(p.covered for p in pairs), table(pairs)
    assert all(p.covered for p in asym), table(pairs)
    assert all(p.estimate_within_2x for p in asym), table(pairs)


@pytest.mark.full
def test_the_band_holds_on_the_full_corpus(tmp_path):
    """The larger drawn set (seed 5: five Lamb cases, four plane pulses, a fourth level where 400 s
    of CPU allow it, i.e. for the plane pulses; `make test-full`, about 30 CPU minutes): the band
    holds the true error in at least 95 % of the asymptotic pairs and of all pairs, and the
    estimate lies within 2x of the truth in at least 95 % of the asymptotic ones."""
    pairs = coverage(corpus(5, 5, 4), list(DEFAULT_METHODS), tmp_path, budget=400.0, scheduler=None)
    asym = [p for p in pairs if p.asymptotic]
    share = lambda sel, ok: sum(ok(p) for p in sel) / len(sel)
    assert share(asym, lambda p: p.covered) >= 0.95 and share(pairs, lambda p: p.covered) >= 0.95, table(pairs)
    assert share(asym, lambda p: p.estimate_within_2x) >= 0.95, table(pairs)
