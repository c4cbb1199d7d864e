"""numba compilation with an on-disk cache that cannot go stale.

numba's `cache=True` checks only the source file that defines a function: a kernel that inlines a
helper from another file (the blocked FDM stepper inlines the row kernels of fdm/_kernels.py) keeps
its old machine code after an edit of that helper. Here the cache directory is keyed by a hash of
every file that defines a kernel (KERNEL_SOURCES), so any edit in any of them starts a fresh cache;
tests/shared/test_jit.py checks that every numba file is listed and that an edited inlined helper is seen.
Import this module (kernel files do, through `kernel`) before any kernel is decorated.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import numba as nb

ROOT = Path(__file__).resolve().parents[2]
# every file that defines a numba function, relative to the project root
KERNEL_SOURCES = ("mpsfdm/shared/jit.py", "fdm/_kernels.py", "fdm/_blocked.py", "fdm/_sweeps.py", "fdm/_wavefront.py", "fdm/_edges.py",
                  "fdm/_cracks.py", "mps/_kernels.py",
                  "mps/_stencil.py", "mps/_stencil_3d.py", "mps/_stencil_remedies.py", "mps/_schemes.py", "mps/_edges.py", "mps/_lsmps.py",
                  "mpsfdm/bench.py", "mpsfdm/ceiling.py")


def kernel_hash(root: Path = ROOT, sources: tuple[str, ...] = KERNEL_SOURCES) -> str:
    """sha1 over the names and bytes of the kernel sources (first 12 hex digits)."""
    h = hashlib.sha1()
    for rel in sources:
        h.update(rel.encode() + b"\0" + (Path(root) / rel).read_bytes() + b"\0")
    return h.hexdigest()[:12]


def cache_base() -> Path:
    """Where the keyed caches live: $MPSFDM_CACHE_BASE (set from NUMBA_CACHE_DIR on first import),
    else ~/.cache/mpsfdm/numba."""
    base = os.environ.get("MPSFDM_CACHE_BASE") or os.environ.get("NUMBA_CACHE_DIR")
    return Path(base) if base else Path.home() / ".cache" / "mpsfdm" / "numba"


def _configure() -> Path:
    base = cache_base()
    # remember the base so that a child process (dask worker, subprocess) keys from the same place
    os.environ["MPSFDM_CACHE_BASE"] = str(base)
    path = base / kernel_hash()
    # numba re-reads NUMBA_CACHE_DIR when the environment changes (config.reload_config), so both agree
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    nb.config.CACHE_DIR = str(path)
    return path


CACHE_DIR = _configure()


def cache_is_warm(path: Path | None = None) -> bool:
    """Whether the keyed cache (default: this code's) already holds compiled kernels (numba's .nbi
    index files), so that a run starts without compiling."""
    path = Path(path or CACHE_DIR)
    return path.is_dir() and any(path.rglob("*.nbi"))


def kernel(**options: object) -> Callable:
    """`numba.njit(cache=True, error_model="numpy", **options)` with the keyed cache directory in
    force. The "numpy" error model (x/0 gives inf or nan, as in numpy) drops the zero-division test
    that numba's default puts before every division, which would otherwise keep LLVM from
    vectorising a loop that divides."""
    return nb.njit(cache=True, **{"error_model": "numpy", **options})


@contextmanager
def numba_threads(n: int) -> Iterator[None]:
    """numba's parallel kernels on n threads inside the block, the caller's count restored after:
    numba's count is per calling thread and outlives the call that set it, and a process left on
    more threads than its share of the cores (a test worker after an in-process bench) waits at every
    parallel region's barrier for a core another process holds (a 1 s test took 180 s that way)."""
    before = nb.get_num_threads()
    nb.set_num_threads(n)
    try:
        yield
    finally:
        nb.set_num_threads(before)


def on_threads(fn: Callable) -> Callable:
    """fn run inside numba_threads(threads), `threads` being fn's own argument of that name."""
    signature = inspect.signature(fn)

    @functools.wraps(fn)
    def wrapped(*args: object, **kwargs: object) -> object:
        with numba_threads(signature.bind(*args, **kwargs).arguments["threads"]):
            return fn(*args, **kwargs)
    return wrapped
