"""python -m mpsfdm.warm [fdm|mps ...]: compile the kernels of the common runs into the keyed
numba cache (mpsfdm.shared.jit) with a few steps of each, so that later runs, tests and study
processes load machine code instead of compiling it.

The suite (tests/conftest.py) runs one process per solver side by side before its workers start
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

# (scene, config) per solver: the kinds of run the toolkit and its tests make
RUNS = {
    "fdm": [("uenishi2009", fdm.FDMConfig(order=2)), ("uenishi2009", fdm.FDMConfig(order=4, courant=0.4)),
            ("uenishi2009", fdm.FDMConfig(order=2, dtype="float32")), ("lamb", fdm.FDMConfig(order=2, pml_width=5)),
            ("lamb_block", fdm.FDMConfig(order=2)), ("lamb_block", fdm.FDMConfig(order=4, courant=0.4)),
            ("crack_internal", fdm.FDMConfig(order=2)), ("uenishi2009_3d", fdm.FDMConfig(order=2)),
            ("uenishi2009_3d", fdm.FDMConfig(order=4, courant=0.3))],
    "mps": [("uenishi2009", mps.MPSConfig(scheme=s)) for s in ("paper", "corrected", "tlsph", "lsmps")]
    + [("uenishi2009", mps.MPSConfig(scheme="paper", dtype="float32")), ("uenishi2009", mps.MPSConfig(scheme="lsmps", layout="cell")),
       ("lamb_block", mps.MPSConfig(scheme="paper", spacing=0.05)), ("lamb_block", mps.MPSConfig(scheme="lsmps", spacing=0.05)),
       ("lamb_half", mps.MPSConfig(scheme="paper", spacing=0.05)), ("crack_internal", mps.MPSConfig(scheme="paper")),
       ("uenishi2009_3d", mps.MPSConfig(scheme="paper"))],
}
SOLVERS = {"fdm": fdm, "mps": mps}


def stamp(solver: str) -> Path:
    """The file that says the keyed cache holds `solver`'s warm runs (a kernel edit starts a new
    cache folder, so the stamp goes with it)."""
    return Path(jit.CACHE_DIR) / f"warm-{solver}"


def warm(solver: str) -> float:
    """Run each of RUNS[solver] for STEPS steps, then write its stamp; the seconds it took."""
    start = time.monotonic()
    for name, config in RUNS[solver]:
        scene = load_scene(name)
        dt = SOLVERS[solver].time_step(scene, config)
        short = replace(scene, duration=STEPS * dt, output=replace(scene.output, snapshot_times=()))
        SOLVERS[solver].solve(short, replace(config, dt=dt))
    stamp(solver).parent.mkdir(parents=True, exist_ok=True)
    stamp(solver).touch()
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    for solver in argv if argv else list(RUNS):
        print(f"warm {solver}: {warm(solver):.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
