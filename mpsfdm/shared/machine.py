"""What the machine the code runs on offers, read where it runs: cache sizes, core count, memory
and CPU model. Block sizes are derived from these, never from constants of one machine.

Caches are read from Linux's /sys/devices/system/cpu/cpu0/cache/index*/ (level, type, size,
shared_cpu_list), else from os.sysconf's SC_LEVEL*_CACHE_SIZE where the C library has them, else
FALLBACK (a small desktop or cloud core of the 2020s: 32 KiB L1d, 512 KiB L2, 8 MiB L3), and
the result says which source gave it.
"""
from __future__ import annotations

import functools
import os
import platform
from dataclasses import asdict, dataclass
from pathlib import Path

SYS_CACHE = Path("/sys/devices/system/cpu/cpu0/cache")
FALLBACK = {"l1d": 32 << 10, "l2": 512 << 10, "l3": 8 << 20}


@dataclass(frozen=True)
class Caches:
    """Data cache sizes [bytes] seen by one core: l1d and l2 its own (as the machine reports them),
    l3 the last level it shares with `l3_shared_by` logical CPUs; `source` where they were read."""

    l1d: int
    l2: int
    l3: int
    l3_shared_by: int
    source: str

    def as_dict(self) -> dict:
        return asdict(self)


def parse_size(text: str) -> int:
    """'32K', '512K', '32768K', '8M', '1024' -> bytes."""
    text = text.strip().upper()
    scale = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(text[-1:], 1)
    return int(text.rstrip("KMG")) * scale


def cpu_count_in(cpu_list: str) -> int:
    """'0-1' -> 2, '0,2,4' -> 3, '0-3,8-11' -> 8 (the format of shared_cpu_list)."""
    n = 0
    for part in cpu_list.strip().split(","):
        lo, _, hi = part.partition("-")
        n += int(hi or lo) - int(lo) + 1
    return n


def read_caches(root: Path = SYS_CACHE) -> Caches:
    """The caches of cpu0 (see the module docstring for the sources, in order)."""
    found: dict[str, tuple[int, int]] = {}
    try:
        for index in sorted(root.glob("index*")):
            level, kind = (index / "level").read_text().strip(), (index / "type").read_text().strip()
            if kind == "Instruction":
                continue
            key = "l1d" if level == "1" else f"l{level}"
            shared = index / "shared_cpu_list"
            found[key] = (parse_size((index / "size").read_text()),
                          cpu_count_in(shared.read_text()) if shared.exists() else 1)
    except (OSError, ValueError):
        found = {}
    if {"l1d", "l2"} <= found.keys():
        last = found.get("l3", found["l2"])  # a machine without an L3 shares its L2
        return Caches(found["l1d"][0], found["l2"][0], last[0], last[1], str(root))
    sizes = {}
    for key, name in (("l1d", "SC_LEVEL1_DCACHE_SIZE"), ("l2", "SC_LEVEL2_CACHE_SIZE"), ("l3", "SC_LEVEL3_CACHE_SIZE")):
        try:
            value = os.sysconf(name)
        except (ValueError, OSError, AttributeError):
            value = 0
        if value > 0:
            sizes[key] = value
    if {"l1d", "l2"} <= sizes.keys():
        return Caches(sizes["l1d"], sizes["l2"], sizes.get("l3", sizes["l2"]), os.cpu_count() or 1, "os.sysconf")
    return Caches(FALLBACK["l1d"], FALLBACK["l2"], FALLBACK["l3"], os.cpu_count() or 1, "fallback (nothing readable)")


@functools.cache
def caches() -> Caches:
    """read_caches() of this machine, read once per process."""
    return read_caches()


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def total_memory() -> int:
    """Physical memory [bytes]."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def describe() -> dict:
    """The machine as the bench records it."""
    return {"cpu_model": cpu_model(), "cpus": os.cpu_count(), "memory_bytes": total_memory(),
            "caches": caches().as_dict(), "platform": platform.platform()}
