"""Block sizes come from the machine's caches as read where the code runs (mpsfdm.shared.machine),
never from one machine's constants: the reader on made-up sysfs trees, and the 3D wavefront's
steps per sweep on made-up cache sizes."""
from pathlib import Path

import pytest

import fdm.steppers as steppers
from fdm import FDMConfig, FDMRun
from mpsfdm import ceiling
from mpsfdm.bench import _square_scene
from mpsfdm.shared.machine import Caches, cpu_count_in, parse_size, read_caches


def _sysfs(root: Path, entries: list[tuple[str, str, str, str]]) -> Path:
    """A cache tree as Linux lays it out: index<k>/{level,type,size,shared_cpu_list}."""
    for k, (level, kind, size, shared) in enumerate(entries):
        d = root / f"index{k}"
        d.mkdir(parents=True)
        for name, text in (("level", level), ("type", kind), ("size", size), ("shared_cpu_list", shared)):
            (d / name).write_text(text + "\n")
    return root


def test_the_cache_reader_parses_linux_sysfs(tmp_path):
    """An EPYC-like tree (32K L1d, 512K L2, 8M L3 over 8 CPUs) reads as such, instruction caches
    ignored; a tree without an L3 takes the L2 as the last level; an unreadable tree falls back
    and says so."""
    c = read_caches(_sysfs(tmp_path / "a", [("1", "Data", "32K", "0"), ("1", "Instruction", "64K", "0"),
                                            ("2", "Unified", "512K", "0"), ("3", "Unified", "8192K", "0-7")]))
    assert (c.l1d, c.l2, c.l3, c.l3_shared_by) == (32 << 10, 512 << 10, 8 << 20, 8)
    c = read_caches(_sysfs(tmp_path / "b", [("1", "Data", "48K", "0"), ("2", "Unified", "2048K", "0,1")]))
    assert (c.l3, c.l3_shared_by) == (2 << 20, 2)
    assert read_caches(tmp_path / "missing").source != str(tmp_path / "missing")
    assert parse_size("32768K") == 32 << 20 and cpu_count_in("0-3,8-11") == 8


def test_the_wavefront_block_depth_follows_the_cache():
    """A 200^3 float32 grid's plane of state (9 fields on 204 x 204 nodes, 1.5 MB): an 8 MB L3
    (budget 0.75 of it, 6 MB) holds not even T = 1's 3 (2T - 1) + 5 = 8 planes, so T = 1; a 32 MB
    L3 (24 MB) holds T = 2's 14 planes but not T = 3's 20."""
    plane = 9 * 204 * 204 * 4
    share = steppers.WAVEFRONT_CACHE_SHARE
    assert steppers.wavefront_time_block(plane, share * (8 << 20), 4) == 1
    assert steppers.wavefront_time_block(plane, share * (32 << 20), 4) == 2


@pytest.mark.parametrize(("l3", "expect"), [(1 << 20, 1), (8 << 20, 4)])
def test_the_stepper_reads_the_caches_where_it_runs(monkeypatch, l3, expect):
    """The wavefront stepper of a 40^3 float64 run takes its depth from the caches it reads
    (made up here: 1 MB and 8 MB of L3), not from a constant."""
    monkeypatch.setattr(steppers, "caches", lambda: Caches(32 << 10, 512 << 10, l3, 2, "test"))
    run = FDMRun(_square_scene(40, 3, 0.01), FDMConfig(spacing=0.01, courant=0.3), displacement=False)
    assert run.stepper == "wavefront" and run.time_block == expect


def test_the_2d_tiles_follow_the_l2_cache(monkeypatch):
    """The blocked 2D stepper's tiles hold TILE_L2_MULTIPLE L2 caches of rows: a 400^2 float64
    grid (rows of about 16 KB) is cut into more tiles under a 256 KiB L2 than under a 4 MiB one,
    where the floor of two tiles per thread decides; an explicit tile_bytes overrides the machine."""
    def tiles(l2, **cfg):
        monkeypatch.setattr(steppers, "caches", lambda: Caches(32 << 10, l2, 32 << 20, 2, "test"))
        run = FDMRun(_square_scene(400, 2, 0.01), FDMConfig(spacing=0.01, courant=0.3, **cfg), displacement=False)
        assert run.stepper == "blocked"
        return len(run.tiles) - 1
    small, large = tiles(256 << 10), tiles(4 << 20)
    assert small > large
    assert tiles(4 << 20, tile_bytes=512 << 10) == small


@pytest.mark.parametrize("l3", [1 << 20, 4 << 20])
def test_the_bench_ceiling_box_fits_the_cache_it_reads(monkeypatch, l3):
    """mpsfdm.ceiling.bench_rows_in_cache (the row kernels with every field in cache: what bounds the
    3D wavefront) sizes its box from the L3 it reads: its nine fields fill at most the wavefront's
    share of that cache, a larger cache gets more planes, and the sweep reports a finite rate."""
    monkeypatch.setattr(ceiling.machine, "caches", lambda: Caches(32 << 10, 512 << 10, l3, 2, "test"))
    r = ceiling.bench_rows_in_cache(24, 2, 2, "float64", 2, repeats=1)
    assert r["field_bytes"] <= steppers.WAVEFRONT_CACHE_SHARE * l3 and r["planes"] >= 4
    assert r["planes"] == int(steppers.WAVEFRONT_CACHE_SHARE * l3 // (9 * 28 ** 2 * 8)) - 4
    assert r["mpts_per_s"] > 0 and r["steps"] >= 1
