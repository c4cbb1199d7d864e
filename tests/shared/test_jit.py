"""The numba cache cannot go stale: it is keyed by every kernel source (mpsfdm/shared/jit.py)."""
import ast
import os
import shutil
import subprocess
import sys

import numba
import pytest

import fdm  # noqa: F401  (the kernels are decorated on import)
import mps  # noqa: F401
from mpsfdm.shared import jit

ROOT = jit.ROOT
PACKAGES = ("scene", "fdm", "mps", "mpsfdm", "compare", "studies", "report")


def _numba_files():
    """Project files (outside tests) that decorate a function with numba or with jit.kernel."""
    out = set()
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef):
                    for d in node.decorator_list:
                        src = ast.unparse(d)
                        if "njit" in src or src.startswith("kernel(") or "numba.jit" in src:
                            out.add(path.relative_to(ROOT).as_posix())
    return out


def test_every_kernel_file_keys_the_cache():
    """Every file that defines a numba function is hashed into the cache key, no kernel bypasses
    `jit.kernel` with a raw cache=True, and the directory numba uses is the keyed one."""
    assert _numba_files() <= set(jit.KERNEL_SOURCES), _numba_files() - set(jit.KERNEL_SOURCES)
    for rel in jit.KERNEL_SOURCES:
        text = (ROOT / rel).read_text()
        assert "cache=True" not in text or rel == "mpsfdm/shared/jit.py", rel
    assert numba.config.CACHE_DIR == str(jit.cache_base() / jit.kernel_hash())


def test_kernel_hash_changes_with_any_source_byte(tmp_path):
    """One changed byte in any kernel source changes the key."""
    for rel in jit.KERNEL_SOURCES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    base = jit.kernel_hash(tmp_path)
    assert base == jit.kernel_hash()
    for rel in jit.KERNEL_SOURCES:
        original = (tmp_path / rel).read_bytes()
        (tmp_path / rel).write_bytes(original + b" ")
        assert jit.kernel_hash(tmp_path) != base, rel
        (tmp_path / rel).write_bytes(original)


PROBE = """
import numpy as np
from dataclasses import replace
from fdm import FDMConfig, FDMRun
from scene import Output, Receivers, load_scene
s = load_scene("uenishi2009")
s = replace(s, receivers=Receivers(), output=Output())
run = FDMRun(s, FDMConfig())
assert run.blocked
run.F["sxx"][5:10, 5:10] = 1.0
run.advance(8)
print(repr(float(np.abs(run.S).sum())))
"""


@pytest.mark.long
@pytest.mark.slow
def test_an_edited_inlined_helper_is_compiled_afresh(tmp_path):
    """End to end: a copy of the project runs the blocked stepper (which inlines
    fdm/_kernels.velocity_row_2d) and caches it; the helper is then edited (its order-2 velocity
    update doubled) and the same cache base is used again. The result must change: with numba's
    own per-file cache check, the stale stepper would be loaded and print the old number."""
    for pkg in ("scene", "fdm", "mpsfdm", "mps"):
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in os.environ.items() if k not in ("MPSFDM_CACHE_BASE", "NUMBA_CACHE_DIR")}
    env.update(NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path))

    def probe():
        out = subprocess.run([sys.executable, "-c", PROBE], cwd=tmp_path, env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return float(out.stdout.strip())

    before = probe()
    assert probe() == before  # the cache is reused as it stands
    kernels = tmp_path / "fdm" / "_kernels.py"
    text = kernels.read_text()
    edited = text.replace("vx[k, o + i] += s * (c1 * (sxx[k, o + 1 + i] - sxx[k, o + i]) + c1 *",
                          "vx[k, o + i] += 2.0 * s * (c1 * (sxx[k, o + 1 + i] - sxx[k, o + i]) + c1 *", 1)
    assert edited != text
    kernels.write_text(edited)
    assert probe() != before
    assert len([p for p in (tmp_path / "cache").iterdir() if p.is_dir()]) == 2


def test_cache_is_warm_sees_compiled_kernels(tmp_path):
    """cache_is_warm: False for a missing or empty cache folder, True once numba's index file of a
    compiled kernel is in it (the CLI's "compiling ... first run only" line keys on it)."""
    assert not jit.cache_is_warm(tmp_path / "absent")
    assert not jit.cache_is_warm(tmp_path)
    (tmp_path / "fdm").mkdir()
    (tmp_path / "fdm" / "_kernels.velocity_2d-50.py311.nbi").write_bytes(b"")
    assert jit.cache_is_warm(tmp_path)
