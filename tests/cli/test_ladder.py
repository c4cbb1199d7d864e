"""The verify ladder (mpsfdm.ladder): spacings that divide the body, time steps that land on the
snapshot times, and the refusals made before any run."""
import math

import numpy as np
import pytest

import mpsfdm.ladder as ladder
from mpsfdm.ladder import SNAP_SLACK, common_divisor, make_ladder
from mpsfdm.verify import quantities_for
from scene import ConfigError, Wavelet, load_scene


def test_the_coarsest_spacing_divides_every_length():
    """0.19 m x 1 m: every spacing is 0.01 m / k; 1.6 m x 0.6 m: 0.2 m / k. The Lamb scene's 10
    points per wavelength (0.124 m) give 0.2/17 m, the largest such spacing with at least 10."""
    assert common_divisor([1.0, 0.19]) == pytest.approx(0.01)
    assert common_divisor([1.6, 0.6]) == pytest.approx(0.2)
    lad = make_ladder("lamb", load_scene("lamb"), [10, 20, 40])
    assert lad.spacings[0] == pytest.approx(0.2 / 17) and lad.ratio == 2
    assert lad.spacings[2] == pytest.approx(0.2 / 68) and lad.ppw[0] >= 10
    assert load_scene("lamb").shortest_wavelength() / (0.2 / 16) < 10  # the next coarser spacing has too few


def test_the_time_step_lands_on_every_snapshot_time():
    """Snapshots at 0.1 s and 0.25 s with a stable dt of 0.04 s: the largest dt' <= 0.04 s of which
    both are whole multiples is 0.025 s; a scene without snapshot times keeps its dt."""
    sc = load_scene("plane_wave", {"output.snapshot_times": [0.1, 0.25]})
    dt = sc.snapped_step(0.04, SNAP_SLACK)
    assert dt == pytest.approx(0.025)
    assert all(abs(t / dt - round(t / dt)) < 1e-9 for t in (0.1, 0.25))
    assert load_scene("lamb").snapped_step(0.04, SNAP_SLACK) == 0.04
    # a solver's own dt shrinks by 10 % at most: here none lands on both, so 0.04 s stays
    assert sc.snapped_step(0.04, 1.1) == 0.04


def test_a_ladder_that_cannot_fit_in_memory_is_refused_before_any_timing(monkeypatch):
    """The largest runs, one per worker at once, beyond 80 % of the available memory: refused
    naming --ppw, from the sizes alone (the timed stretch is never run); a fourth level asked for
    that does not fit is refused naming --levels."""

    def no_timing(*a):
        raise AssertionError("timed before the memory check")
    monkeypatch.setattr(ladder, "calibrate", no_timing)
    monkeypatch.setattr(ladder, "available_memory", lambda: 2**20)
    with pytest.raises(ConfigError, match="--ppw"):
        ladder.plan("lamb", load_scene("lamb"), ["fdm:o2"], [10, 20, 40], {})
    monkeypatch.setattr(ladder, "available_memory", lambda: 2**40)
    with pytest.raises(ConfigError, match="--levels"):
        ladder.plan("lamb", load_scene("lamb"), ["fdm:o2"], [10, 20, 40], {}, levels=2)


def test_levels_follow_the_budget(monkeypatch):
    """With the budget for three levels but not four, auto keeps three and says why; an explicit
    --levels 4 is refused naming --levels; a budget short of three levels is refused naming --budget."""
    monkeypatch.setattr(ladder, "calibrate", lambda *a: 1e-9)
    sc = load_scene("lamb")
    cost = lambda n: sum(ladder.plan("lamb", sc, ["fdm:o2"], [10, 20, 40], {}, levels=n, budget=1e12).cpu_estimate.values())
    three, four = cost(3), cost(4)
    p = ladder.plan("lamb", sc, ["fdm:o2"], [10, 20, 40], {}, budget=0.5 * (three + four))
    assert len(p.ladder.spacings) == 3 and "budget" in p.note and len(p.jobs) == 3
    assert len(ladder.plan("lamb", sc, ["fdm:o2"], [10, 20, 40], {}, budget=2 * four).ladder.spacings) == 4
    with pytest.raises(ConfigError, match="--levels"):
        ladder.plan("lamb", sc, ["fdm:o2"], [10, 20, 40], {}, levels=4, budget=0.5 * (three + four))
    with pytest.raises(ConfigError, match="--budget"):
        ladder.plan("lamb", sc, ["fdm:o2"], [10, 20, 40], {}, budget=0.5 * three)


def test_each_scene_gets_the_measures_it_supports():
    """The S0 speed only on the long driven strip, head-wave picks on the plate with a line top_1,
    free-face strain where snapshots and a free face exist."""
    names = lambda s: [q.name for q in quantities_for(load_scene(s))]
    assert names("plate_s0") == ["traces", "s0_speed"]
    assert names("uenishi2009") == ["traces", "snapshots", "face_strain", "head_wave_picks"]
    assert names("plane_wave") == ["snapshots"]


def test_the_shortest_wavelength_is_the_slowest_shear_wave_at_the_shortest_period():
    """Lamb's 2 Hz Ricker in E = 1000 Pa, nu = 0.3, rho = 1000 kg/m3: cs / (2.5 f0) with
    cs = sqrt(E / (2 (1 + nu) rho)); the plane Gaussian pulse of width 0.1 m: 2 pi 0.1 / 3."""
    assert load_scene("lamb").shortest_wavelength() == pytest.approx(math.sqrt(1000 / 2.6 / 1000) / 5.0, rel=1e-12)
    assert load_scene("plane_wave").shortest_wavelength() == pytest.approx(2 * math.pi * 0.1 / 3, rel=1e-12)


def test_a_rickers_shortest_period_is_where_its_own_spectrum_falls_to_3_percent():
    """The ladder's wavelength rests on Wavelet.shortest_period: for a Ricker, the period at the
    frequency above the peak where the wavelet's own amplitude spectrum (an FFT of
    Wavelet.evaluate, nothing assumed of its formula) falls to 3.28 % of its peak: (2.5)^2
    exp(1 - 2.5^2) of the analytic spectrum. Dropping the 2.5 f0 corner makes every ladder 2.5x
    coarser than it says; this fails then."""
    for period in (0.2, 0.5, 1.3):
        w = Wavelet("ricker", amplitude=1.0, period=period)
        dt = period / 400
        t = np.arange(int(40 * period / dt)) * dt
        spec = np.abs(np.fft.rfft(w.evaluate(t, 1.0)[0]))
        f = np.fft.rfftfreq(t.size, dt)
        peak = int(np.argmax(spec))
        level = 2.5 ** 2 * np.exp(1 - 2.5 ** 2)
        above = peak + int(np.argmax(spec[peak:] < level * spec[peak]))
        f_c = np.interp(level * spec[peak], spec[above:above - 2:-1], f[above:above - 2:-1])
        assert w.shortest_period(1.0) == pytest.approx(1 / f_c, rel=2e-3)


def test_a_solver_step_lands_on_the_paper_times():
    """Scene.courant_step, the solvers' dt: at Courant 0.4 and h = 0.01 m (the studies' FDM o4,
    whose step put the paper's snapshots dt/2 off their times) it is shortened by 1/26 to land on
    every one; at Courant 0.5, whose steps are already on them, it is courant h / cp exactly."""
    sc = load_scene("uenishi2009")
    plain = lambda c: c * 0.01 / sc.fastest_cp()
    dt = sc.courant_step(0.4, 0.01)
    assert all(abs(t / dt - round(t / dt)) < 1e-6 for t in sc.output.snapshot_times)
    assert dt == pytest.approx(plain(0.4) * 25 / 26, rel=1e-9)
    assert sc.courant_step(0.5, 0.01) == plain(0.5)
