"""Every study's runs in one sweep: `python -m studies.prefetch --mode full --out build/studies/full`.

A study computes its runs in its own sweep, and the studies run one after another (make), so each
sweep ends with one worker finishing its last run while the others wait, and runs two studies
read are computed by whichever comes first. Here the union of the runs every study's compute
reads (its `runs(mode)`) goes into one sweep, the largest first (studies.progress.schedule), into the
run cache the studies then read; a study's own sweep finds its runs done. Nothing finished is
computed again (the run cache's keys), so after an edit only the runs it touches are computed.
The stability study's growth and limit calls and other direct solver calls are not runs; they stay
in their study.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

from .common import MODES
from .registry import NAMES
from .sweep import Job, run_jobs


def report_runs(mode: str, names: tuple[str, ...] = NAMES) -> list[Job]:
    """The runs of the named studies, each once, in study order."""
    jobs: dict[Job, None] = {}
    for name in names:
        module = importlib.import_module(f"studies.{name}")
        for job in getattr(module, "runs", lambda mode: [])(mode):
            jobs.setdefault(job)
    return list(jobs)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies.prefetch")
    p.add_argument("--mode", choices=MODES, default="full")
    p.add_argument("--out", default="build/studies")
    p.add_argument("--scheduler", default=None,
                   help="dask scheduler address, or 'serial' (default: MPSFDM_SCHEDULER, else a LocalCluster)")
    args = p.parse_args(argv)
    start = time.monotonic()
    jobs = report_runs(args.mode)
    print(f"the report's runs ({args.mode}): {len(jobs)} runs of {len(NAMES)} studies ...", flush=True)
    files = run_jobs(Path(args.out), jobs, args.scheduler)
    # a run that fails is the study's to report (its verdict says what is missing), not a stop here
    print(f"the report's runs: {len(files)} of {len(jobs)} in the run cache after {time.monotonic() - start:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
