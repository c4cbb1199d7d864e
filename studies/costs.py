"""Where a report's CPU goes: per study, the runs it read (the lists studies.sweep records), their
summed time-loop CPU, the largest of them, the runs it shares with other studies, and the study's
own wall time. `python -m studies.costs build/studies/full` prints the table; the report shows it.

A run's loop CPU is the thread CPU its time loop took on one thread (cpu_time_loop_s,
time.thread_time). A run two studies read is computed once (the run cache under <studies>/runs), so
the table counts it under each study that reads it and once in the total. A run's set-up CPU is the
thread CPU of its job beyond its loop (loading the scene, building the grid or the particles and their
operators, compiling a kernel the cache does not hold yet, unfolding a half), the file's write not
included. Studies that call the
solvers directly (map_calls: the stability study's growth and limit runs, the error budget's parts)
have no run files for those calls: their time is in the study's wall time only.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import xarray as xr

from .registry import NAMES
from .sweep import requests_path
from .text import table


def run_costs(studies: Path) -> dict[str, dict]:
    """{run file name: {cpu, solver, scene, config}} of every run a study's list names."""
    out = {}
    for name in NAMES:
        path = requests_path(studies, name)
        for f in json.loads(path.read_text()) if path.exists() else []:
            if f in out or not (studies / "runs" / f).exists():
                continue
            with xr.open_dataset(studies / "runs" / f) as ds:
                a = ds.attrs
                loop = float(a.get("cpu_time_loop_s", a["cpu_time_s"]))
                out[f] = {"cpu": loop, "setup": float(a.get("job_cpu_s", loop)) - loop, "solver": a["solver"],
                          "scene": json.loads(a["scene"]).get("name", "?"), "config": a["config"]}
    return out


def cost_rows(studies: Path) -> list[list]:
    """Per study: runs read, their loop CPU [s], the runs shared with another study and their CPU,
    the largest run and its CPU, the study's wall time [s], its runs' CPU beyond their loops (scene,
    set-up, compiling, unfolding: job_cpu_s - cpu_time_loop_s) [s]; then the total over distinct runs."""
    costs = run_costs(studies)
    lists = {n: json.loads(requests_path(studies, n).read_text()) for n in NAMES if requests_path(studies, n).exists()}
    readers: dict[str, int] = {}
    for files in lists.values():
        for f in files:
            readers[f] = readers.get(f, 0) + 1
    rows = []
    for name in NAMES:
        result = studies / name / "result.nc"
        wall = float("nan")
        if result.exists():
            with xr.open_dataset(result) as ds:
                wall = float(ds.attrs.get("study_wall_s", float("nan")))
        files = [f for f in lists.get(name, []) if f in costs]
        shared = [f for f in files if readers[f] > 1]
        big = max(files, key=lambda f: costs[f]["cpu"], default=None)
        biggest = (f"{costs[big]['solver']} {costs[big]['scene']} {_short(costs[big]['config'])}" if big else "-")
        rows.append([name, len(files), sum(costs[f]["cpu"] for f in files), len(shared), sum(costs[f]["cpu"] for f in shared),
                     biggest, costs[big]["cpu"] if big else float("nan"), wall, sum(costs[f]["setup"] for f in files)])
    rows.append(["all (each run once)", len(costs), sum(c["cpu"] for c in costs.values()),
                 sum(1 for f in readers if readers[f] > 1 and f in costs), float("nan"), "-", float("nan"),
                 sum(r[-2] for r in rows if r[-2] == r[-2]), sum(c["setup"] for c in costs.values())])
    return rows


HEADER = ["study", "runs read", "loop CPU [s]", "shared runs", "their CPU [s]", "largest run", "its CPU [s]", "study wall [s]",
          "set-up CPU [s]"]


def _short(config_json: str) -> str:
    cfg = json.loads(config_json)
    keep = ("scheme", "layout", "order", "spacing")
    return " ".join(f"{k}={cfg[k]}" for k in keep if k in cfg)


def section(studies: Path, sections: list[dict]) -> None:
    """The report's cost table, when the studies recorded their runs."""
    if not any(requests_path(studies, n).exists() for n in NAMES):
        return
    sections.append(dict(id="costs", title="Where the report's CPU goes", text=__doc__.split("\n\n")[1].replace("\n", " "),
                         tables=[table(HEADER, cost_rows(studies))], images=[]))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    studies = Path(args[0] if args else "build/studies/full")
    rows = table(HEADER, cost_rows(studies))
    print("| " + " | ".join(rows[0]) + " |\n|" + "---|" * len(rows[0]))
    for r in rows[1:]:
        print("| " + " | ".join(r) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
