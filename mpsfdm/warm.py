"""python -m mpsfdm.warm [K/N]: compile the kernels of the common runs into the keyed numba cache
(mpsfdm.shared.jit) with a few steps of each, so that later runs, tests and study processes load
machine code instead of compiling it; K/N warms the K-th of N interleaved shares of the list.

The suite (tests/conftest.py) runs one share per core side by side before its workers start
when the cache is cold: each kernel signature is then compiled once instead of once per worker.
The list is of runs, not of signatures: whatever a run compiles (steppers, edges, loads, receivers,
schemes, layouts, precisions) is what a user's run of that kind compiles too.
"""
from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import fdm
import mps
from mpsfdm.shared import jit
from scene import load_scene

STEPS = 3  # time steps per warm run: enough to pass through every kernel of the loop once
SOLVERS = {"fdm": fdm, "mps": mps}

# (solver, scene, config): the kinds of run the toolkit and its tests make, the costliest
# compiles (3D, order 4, lsmps) spread so that interleaved shares take about the same time
RUNS = (
    ("fdm", "uenishi2009_3d", fdm.FDMConfig(order=2)), ("fdm", "uenishi2009_3d", fdm.FDMConfig(order=4, courant=0.3)),
    ("mps", "uenishi2009_3d", mps.MPSConfig(scheme="paper")), ("mps", "uenishi2009", mps.MPSConfig(scheme="lsmps")),
    ("fdm", "uenishi2009", fdm.FDMConfig(order=2)), ("fdm", "uenishi2009", fdm.FDMConfig(order=4, courant=0.4)),
    ("mps", "uenishi2009", mps.MPSConfig(scheme="paper")), ("mps", "uenishi2009", mps.MPSConfig(scheme="corrected")),
    ("fdm", "uenishi2009", fdm.FDMConfig(order=2, dtype="float32")), ("fdm", "lamb", fdm.FDMConfig(order=2, pml_width=5)),
    ("mps", "uenishi2009", mps.MPSConfig(scheme="tlsph")), ("mps", "uenishi2009", mps.MPSConfig(scheme="paper", dtype="float32")),
    ("fdm", "lamb_block", fdm.FDMConfig(order=2)), ("fdm", "lamb_block", fdm.FDMConfig(order=4, courant=0.4)),
    ("mps", "uenishi2009", mps.MPSConfig(scheme="lsmps", layout="cell")),
    ("mps", "lamb_block", mps.MPSConfig(scheme="paper", spacing=0.05)),
    ("fdm", "crack_internal", fdm.FDMConfig(order=2)), ("mps", "lamb_block", mps.MPSConfig(scheme="lsmps", spacing=0.05)),
    ("mps", "lamb_half", mps.MPSConfig(scheme="paper", spacing=0.05)), ("mps", "crack_internal", mps.MPSConfig(scheme="paper")),
)


def share(part: int, parts: int) -> tuple:
    """The part-th (from 1) of `parts` interleaved shares of RUNS."""
    return RUNS[part - 1::parts]


def stamp(part: int, parts: int) -> Path:
    """The file that says the keyed cache holds a share's warm runs (a kernel edit starts a new
    cache folder, so the stamp goes with it)."""
    return Path(jit.CACHE_DIR) / f"warm-{part}-of-{parts}"


def warm(part: int = 1, parts: int = 1) -> float:
    """Run each run of the share for STEPS steps, then write its stamp; the seconds it took."""
    start = time.monotonic()
    for solver, name, config in share(part, parts):
        scene = load_scene(name)
        dt = SOLVERS[solver].time_step(scene, config)
        short = replace(scene, duration=STEPS * dt, output=replace(scene.output, snapshot_times=()))
        SOLVERS[solver].solve(short, replace(config, dt=dt))
    stamp(part, parts).parent.mkdir(parents=True, exist_ok=True)
    stamp(part, parts).touch()
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    part, parts = (int(a) for a in (argv or ["1/1"])[0].split("/"))
    print(f"warm {part}/{parts}: {warm(part, parts):.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
